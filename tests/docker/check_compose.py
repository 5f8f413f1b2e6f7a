#!/usr/bin/env python3
"""Checks docker/compose.yaml without a Docker engine.

  check_compose.py SOURCE_DIR            structure: docker-compose config -q, then the normalized
                                         config (docker-compose config) checked service by service
  check_compose.py SOURCE_DIR --flags BIN  every option a service passes is one its executable
                                         (BIN/hil-*, fastdds) accepts, per its --help

Exit 0 pass, 1 fail (every problem listed), 77 skip: docker-compose (Debian package docker-compose)
or, for --flags, the executables are not there.
"""
import ipaddress
import re
import os
import shutil
import subprocess
import sys

SKIP = 77


def skip(message):
    """A missing prerequisite skips on a developer's machine; under CI (CI=true, where
    scripts/install-deps.sh installed everything) it is a failure: a skip there hides a test."""
    if os.environ.get("CI") == "true":
        print(f"FAIL (CI=true, no skip): {message}")
        sys.exit(1)
    print(f"SKIP: {message}")
    sys.exit(SKIP)
EXPECTED_SERVICES = {"discovery", "clock", "plant", "actuator", "controller"}
NODES = {"plant": "hil-plant", "actuator": "hil-actuator", "controller": "hil-controller"}
LINGER = "hil-linger"

errors = []


def error(message):
    errors.append(message)


def option_values(command, name):
    """Values of every `name VALUE` pair in an argv list."""
    return [command[i + 1] for i, arg in enumerate(command[:-1]) if arg == name]


def single(command, name, service):
    values = option_values(command, name)
    if len(values) != 1:
        error(f"{service}: expected exactly one '{name} VALUE' in its command, got {values}")
        return None
    return values[0]


def compose_config(compose_file):
    compose = shutil.which("docker-compose")
    if compose is None:
        skip("docker-compose not installed (Debian package docker-compose)")
    env = {k: v for k, v in os.environ.items() if not k.startswith("HIL_")}  # the defaults
    quiet = subprocess.run([compose, "-f", compose_file, "config", "-q"], env=env,
                           capture_output=True, text=True, timeout=60)
    if quiet.returncode != 0:
        print(f"FAIL: docker-compose config -q exit {quiet.returncode}:\n{quiet.stderr}")
        sys.exit(1)
    full = subprocess.run([compose, "-f", compose_file, "config"], env=env,
                          capture_output=True, text=True, timeout=60, check=True)
    import yaml  # python3-yaml: a dependency of docker-compose
    return yaml.safe_load(full.stdout)


def check_structure(source_dir, config):
    services = config.get("services", {})
    if set(services) != EXPECTED_SERVICES:
        error(f"services are {sorted(services)}, expected {sorted(EXPECTED_SERVICES)}")

    networks = config.get("networks", {})
    if len(networks) != 1:
        error(f"expected one user-defined network, got {sorted(networks)}")
        return
    net_name, net = next(iter(networks.items()))
    if net.get("driver") != "bridge":
        error(f"network {net_name}: driver {net.get('driver')}, expected bridge")
    if net.get("external"):
        error(f"network {net_name}: must be defined here, not external")
    ipam_configs = (net.get("ipam") or {}).get("config") or []
    if len(ipam_configs) != 1 or "subnet" not in ipam_configs[0]:
        error(f"network {net_name}: expected one ipam config with a subnet, got {ipam_configs}")
        return
    subnet = ipaddress.ip_network(ipam_configs[0]["subnet"])
    gateway = ipaddress.ip_address(ipam_configs[0].get("gateway", str(subnet.network_address + 1)))

    # Addresses: fixed, unique, inside the subnet, not its network, broadcast or gateway address.
    address = {}
    for name, svc in services.items():
        if "network_mode" in svc:
            error(f"{name}: network_mode {svc['network_mode']} (every service on {net_name})")
        svc_nets = svc.get("networks") or {}
        if set(svc_nets) != {net_name}:
            error(f"{name}: networks {sorted(svc_nets)}, expected only {net_name}")
            continue
        addr = (svc_nets[net_name] or {}).get("ipv4_address")
        if addr is None:
            error(f"{name}: no fixed ipv4_address on {net_name}")
            continue
        ip = ipaddress.ip_address(addr)
        if ip not in subnet or ip in (subnet.network_address, subnet.broadcast_address, gateway):
            error(f"{name}: ipv4_address {ip} is not a host address of {subnet} (gateway {gateway})")
        address[name] = str(ip)
        if svc.get("restart") != "no":
            error(f"{name}: restart {svc.get('restart')!r}, expected \"no\"")
        if svc.get("ipc") not in ("private", "none"):
            error(f"{name}: ipc {svc.get('ipc')!r}, expected private (no shared memory between "
                  "containers)")
        if svc.get("privileged") or svc.get("pid") == "host":
            error(f"{name}: privileged / host pid namespace not wanted")
        command = svc.get("command")
        if not isinstance(command, list):
            error(f"{name}: command must be an exec-form list, got {command!r}")
    if len(set(address.values())) != len(address):
        error(f"ipv4 addresses are not unique: {address}")

    # One image, built from the repository root with docker/Dockerfile.
    images = {svc.get("image") for svc in services.values()}
    if len(images) != 1 or None in images:
        error(f"every service should run the one image, got {images}")
    for name, svc in services.items():
        build = svc.get("build") or {}
        context = os.path.realpath(build.get("context", ""))
        if context != os.path.realpath(source_dir) or build.get("dockerfile") != "docker/Dockerfile":
            error(f"{name}: build {build}, expected context = repository root, "
                  "dockerfile docker/Dockerfile")

    if not EXPECTED_SERVICES <= set(services) or not EXPECTED_SERVICES <= set(address):
        return

    # The discovery server: `fastdds discovery -i 0 -l <its address> -p PORT`.
    ds_cmd = services["discovery"]["command"]
    if ds_cmd[:2] != ["fastdds", "discovery"]:
        error(f"discovery: command {ds_cmd}, expected fastdds discovery ...")
    if option_values(ds_cmd, "-i") != ["0"]:
        error("discovery: expected -i 0 (the clients use server id 0's GUID prefix)")
    ds_listen = single(ds_cmd, "-l", "discovery")
    ds_port = single(ds_cmd, "-p", "discovery")
    if ds_listen is not None and ds_listen != address["discovery"]:
        error(f"discovery: listens on {ds_listen}, its address is {address['discovery']}")
    server = f"{address['discovery']}:{ds_port}"

    # Every DDS participant: a discovery-server client of that server, on its own address.
    domains = set()
    for name in ("clock", *NODES):
        cmd = services[name]["command"]
        if single(cmd, "--transport", name) != "discovery-server":
            error(f"{name}: --transport must be discovery-server")
        got_server = single(cmd, "--discovery-server", name)
        if got_server is not None and got_server != server:
            error(f"{name}: --discovery-server {got_server}, the server is at {server}")
        interface = single(cmd, "--interface", name)
        if interface is not None and interface != address[name]:
            error(f"{name}: --interface {interface}, its address is {address[name]}")
        domains.add(single(cmd, "--domain", name))
        for banned in ("--peer", "--no-shm"):
            if banned in cmd:
                error(f"{name}: {banned} does not belong to the discovery-server profile")
        deps = services[name].get("depends_on") or {}
        if "discovery" not in deps:
            error(f"{name}: must depend on discovery")
    if len(domains) != 1 or None in domains:
        error(f"every participant must use one --domain, got {domains}")

    # The clock service: hil-run, the three nodes external, its run folder on a bind mount.
    clock = services["clock"]["command"]
    if clock[0] != "hil-run":
        error(f"clock: command starts with {clock[0]}, expected hil-run")
    if sorted(option_values(clock, "--external")) != sorted(NODES):
        error(f"clock: --external {option_values(clock, '--external')}, expected {sorted(NODES)}")
    out = single(clock, "--out", "clock")
    mounts = []
    for volume in services["clock"].get("volumes") or []:
        if isinstance(volume, str):
            parts = volume.split(":")
            mounts.append(("bind" if parts[0].startswith("/") else "volume", parts[0], parts[1]))
        else:
            mounts.append((volume.get("type"), volume.get("source"), volume.get("target")))
    if out is not None and not any(kind == "bind" and (out + "/").startswith(target.rstrip("/") + "/")
                                   for kind, _, target in mounts):
        error(f"clock: run folder {out} is not inside a bind-mounted directory ({mounts})")
    for kind, source, _ in mounts:
        if kind == "bind" and not os.path.realpath(source).startswith(
                os.path.realpath(os.path.join(source_dir, "runs")) + os.sep):
            error(f"clock: bind mount {source} is not under the repository's runs/")

    # The nodes: run through hil-linger (so the clock service exits first), after the clock.
    for name, exe in NODES.items():
        cmd = services[name]["command"]
        if cmd[:2] != [LINGER, exe]:
            error(f"{name}: command {cmd[:2]}, expected [{LINGER}, {exe}]")
        if "clock" not in (services[name].get("depends_on") or {}):
            error(f"{name}: must depend on clock (the clock publishes the run's configuration)")
        if "--scenario" in cmd:
            error(f"{name}: --scenario: a node container takes the run's scenario from RunConfig")

    # Files the image needs.
    linger = os.path.join(source_dir, "docker", LINGER)
    if not os.access(linger, os.X_OK):
        error(f"docker/{LINGER} missing or not executable")
    ignore = os.path.join(source_dir, ".dockerignore")
    if not os.path.exists(ignore):
        error(".dockerignore missing at the build context (repository root)")
    else:
        patterns = {line.strip().rstrip("/") for line in open(ignore) if line.strip()}
        for needed in (".git", "build*", "runs"):
            if needed not in patterns:
                error(f".dockerignore does not exclude {needed}")


def check_flags(config, bin_dir):
    """Every --option a service passes must appear in its executable's --help."""
    services = config.get("services", {})
    help_cache = {}

    def help_text(exe):
        if exe not in help_cache:
            if exe == "fastdds":
                path = shutil.which("fastdds")
                argv = [path, "discovery", "-h"] if path else None
            else:
                path = os.path.join(bin_dir, exe)
                argv = [path, "--help"] if os.access(path, os.X_OK) else None
            if argv is None:
                skip(f"{exe} not found (build the project; fastdds: package fastdds-tools)")
            result = subprocess.run(argv, capture_output=True, text=True, timeout=30)
            help_cache[exe] = result.stdout + result.stderr
        return help_cache[exe]

    for name, svc in sorted(services.items()):
        cmd = list(svc.get("command") or [])
        if cmd and cmd[0] == LINGER:
            cmd = cmd[1:]
        if not cmd:
            continue
        exe = cmd[0]
        text = help_text(exe)
        for arg in cmd[1:]:
            if arg.startswith("-") and not arg.lstrip("-").isdigit():
                flag = arg.split("=")[0]
                if not re.search(r"(?<![\w-])" + re.escape(flag) + r"(?![\w-])", text):
                    error(f"{name}: {exe} does not accept {flag} (not in its --help): "
                          "docker compose up would fail")


def main():
    if len(sys.argv) < 2:
        print(__doc__)
        return 2
    source_dir = os.path.realpath(sys.argv[1])
    config = compose_config(os.path.join(source_dir, "docker", "compose.yaml"))
    if len(sys.argv) >= 4 and sys.argv[2] == "--flags":
        check_flags(config, sys.argv[3])
        what = "options accepted by the executables"
    else:
        check_structure(source_dir, config)
        what = "structure"
    for message in errors:
        print(f"FAIL: {message}")
    if errors:
        return 1
    print(f"PASS: docker/compose.yaml {what} ({len(config['services'])} services)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
