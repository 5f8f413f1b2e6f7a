#!/usr/bin/env python3
"""Lints docker/Dockerfile without a Docker engine (hadolint is not packaged in Debian 12).

  lint_dockerfile.py SOURCE_DIR [BIN_DIR]

Checks: every FROM is debian:bookworm (COPY --from only names a stage of this file); no parser
directive (`# syntax=` would pull a BuildKit frontend image); no ADD (URLs, archives); no curl, wget,
git clone, pip, npm or other downloader; every apt-get install is `-y --no-install-recommends` and
names packages only (no version pins, .deb files, URLs); the build stage runs
scripts/install-deps.sh; every runtime package exists in this machine's apt cache (Debian 12); and,
given BIN_DIR with the built executables, every shared library they link belongs to a runtime
package or to its dependencies (ldd + dpkg -S + apt-cache depends --recurse).
Exit 0 pass, 1 fail (every problem listed).
"""
import os
import re
import shlex
import shutil
import subprocess
import sys

BASE = "debian:bookworm"
DOWNLOADERS = re.compile(r"\b(curl|wget|aria2c|git\s+clone|pip3?|npm|gem|go\s+get|cargo\s+install)\b")
PACKAGE = re.compile(r"^[a-z0-9][a-z0-9+.-]+$")
BUILD_TARGETS = ("hil-run", "hil-clock", "hil-plant", "hil-actuator", "hil-controller")

errors = []


def error(message):
    errors.append(message)


def instructions(path):
    """(line number, keyword, arguments) with continuation lines joined, comments dropped."""
    result, current, start = [], "", 0
    for number, raw in enumerate(open(path), 1):
        line = raw.rstrip("\n")
        if not current and (not line.strip() or line.lstrip().startswith("#")):
            if number == 1 and re.match(r"#\s*\w+\s*=", line):
                error(f"line 1: parser directive {line!r} (a syntax= frontend is pulled from a "
                      "registry)")
            continue
        if current and line.lstrip().startswith("#"):
            continue
        if not current:
            start = number
        if line.endswith("\\"):
            current += line[:-1] + " "
            continue
        current += line
        keyword, _, args = current.strip().partition(" ")
        result.append((start, keyword.upper(), args.strip()))
        current = ""
    return result


def apt_installs(run_args):
    """Package lists of every `apt-get install` in a RUN line."""
    installs = []
    for part in re.split(r"&&|;|\|\|", run_args):
        words = shlex.split(part)
        words = [w for w in words if not re.match(r"^[A-Z_]+=", w)]  # env assignments
        if len(words) >= 2 and words[0] in ("apt-get", "apt") and "install" in words:
            options = [w for w in words[words.index("install") + 1:] if w.startswith("-")]
            names = [w for w in words[words.index("install") + 1:] if not w.startswith("-")]
            installs.append((words[0], options, names))
    return installs


def main():
    if len(sys.argv) < 2:
        print(__doc__)
        return 2
    source_dir = sys.argv[1]
    bin_dir = sys.argv[2] if len(sys.argv) > 2 else None
    dockerfile = os.path.join(source_dir, "docker", "Dockerfile")
    steps = instructions(dockerfile)

    stages, stage = [], None
    runtime_packages = []
    stage_runs = {}
    for line, keyword, args in steps:
        where = f"Dockerfile:{line}"
        if keyword == "FROM":
            words = args.split()
            image = [w for w in words if not w.startswith("--")][0]
            if image != BASE:
                error(f"{where}: FROM {image}, every stage must be FROM {BASE}")
            stage = words[-1] if len(words) >= 3 and words[-2].upper() == "AS" else str(len(stages))
            stages.append(stage)
            stage_runs[stage] = []
        elif keyword == "ADD":
            error(f"{where}: ADD (may fetch URLs or unpack archives); use COPY")
        elif keyword == "COPY":
            match = re.search(r"--from=(\S+)", args)
            if match and match.group(1) not in stages:
                error(f"{where}: COPY --from={match.group(1)} is not an earlier stage (an image "
                      "would be pulled)")
        elif keyword == "RUN":
            stage_runs.setdefault(stage, []).append(args)
            if DOWNLOADERS.search(args):
                error(f"{where}: downloads with {DOWNLOADERS.search(args).group(0)!r}; only Debian "
                      "packages may be fetched")
            for tool, options, names in apt_installs(args):
                if tool != "apt-get":
                    error(f"{where}: use apt-get (apt has no stable CLI)")
                if "-y" not in options and "--yes" not in options:
                    error(f"{where}: apt-get install without -y")
                if "--no-install-recommends" not in options:
                    error(f"{where}: apt-get install without --no-install-recommends")
                for name in names:
                    if not PACKAGE.match(name):
                        error(f"{where}: apt-get install {name!r} is not a plain package name")
                if stage == stages[-1]:
                    runtime_packages.extend(names)
        elif keyword not in ("ENV", "WORKDIR", "CMD", "ENTRYPOINT", "LABEL", "ARG", "USER",
                             "EXPOSE", "VOLUME", "STOPSIGNAL", "SHELL", "HEALTHCHECK"):
            error(f"{where}: unexpected instruction {keyword}")

    if len(stages) < 2:
        error(f"expected a multi-stage build (build + runtime), got stages {stages}")
    elif not any("scripts/install-deps.sh" in run for run in stage_runs.get(stages[0], [])):
        error(f"the build stage {stages[0]} must install with scripts/install-deps.sh")
    build_runs = " ".join(stage_runs.get(stages[0], [])) if stages else ""
    for target in BUILD_TARGETS:
        if not re.search(rf"(?<![\w-]){re.escape(target)}(?![\w-])", build_runs):
            error(f"the build stage does not build {target}")
    if not runtime_packages:
        error("the runtime stage installs no packages")

    # The runtime package names exist (this machine is Debian 12 with its apt cache).
    apt_cache = shutil.which("apt-cache")
    if apt_cache and runtime_packages:
        for name in runtime_packages:
            out = subprocess.run([apt_cache, "policy", name], capture_output=True, text=True,
                                 timeout=60).stdout
            if "Candidate:" not in out or "Candidate: (none)" in out:
                error(f"runtime package {name} is not known to apt-cache here")

    # Every shared library of the executables is provided by the runtime packages' closure.
    if bin_dir and apt_cache and shutil.which("dpkg") and runtime_packages:
        closure_out = subprocess.run(
            [apt_cache, "depends", "--recurse", "--no-recommends", "--no-suggests",
             "--no-conflicts", "--no-breaks", "--no-replaces", "--no-enhances",
             *runtime_packages], capture_output=True, text=True, timeout=120).stdout
        closure = {line.strip() for line in closure_out.splitlines() if not line.startswith(" ")}
        closure |= {line.split(":", 1)[1].strip().strip("<>").split(":")[0]
                    for line in closure_out.splitlines() if "Depends:" in line}
        links = {}  # library path -> executables linking it
        for exe in BUILD_TARGETS:
            path = os.path.join(bin_dir, exe)
            if not os.access(path, os.X_OK):
                continue
            ldd = subprocess.run(["ldd", path], capture_output=True, text=True, timeout=30).stdout
            for lib in re.findall(r"=>\s+(/\S+)", ldd):
                links.setdefault(lib, []).append(exe)
        # One dpkg -S for every path and its resolved target (Debian 12 is merged-/usr: the
        # package lists /lib/..., ldd may print /usr/lib/...).
        paths = sorted({p for lib in links for p in (lib, os.path.realpath(lib))})
        owners = {}
        if paths:
            out = subprocess.run(["dpkg", "-S", *paths], capture_output=True, text=True,
                                 timeout=60).stdout
            for line in out.splitlines():
                package, _, file = line.partition(": ")
                owners[file.strip()] = package.split(":")[0].strip()
        checked = len(links)
        for lib, exes in sorted(links.items()):
            owner = owners.get(lib) or owners.get(os.path.realpath(lib))
            if owner is None:
                error(f"{exes[0]}: {lib} belongs to no Debian package (built locally?)")
            elif owner not in closure:
                error(f"{', '.join(exes)}: links {lib} from package {owner}, which the runtime "
                      "stage does not install")
        print(f"checked {checked} shared libraries linked by the executables in {bin_dir}")

    for message in errors:
        print(f"FAIL: {message}")
    if errors:
        return 1
    print(f"PASS: docker/Dockerfile ({len(stages)} stages {stages}, runtime packages "
          f"{' '.join(runtime_packages)})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
