#!/usr/bin/env bash
# Emulates `docker compose -f docker/compose.yaml up --abort-on-container-exit --exit-code-from clock`
# without Docker: one network namespace per service, joined by a Linux bridge, with the compose
# file's subnet and fixed addresses, each running exactly that service's command as
# `docker-compose config` prints it (executables from HIL_BIN, docker/hil-linger, fastdds from
# fastdds-tools; the run folder /runs/... is redirected to a temporary directory). What it does not
# emulate: the image itself (its packages), the engine's PID/IPC/mount namespaces, init.
#   HIL_BIN=build/bin HIL_SOURCE_DIR=. bash tests/docker/emulate_compose.sh
# Runs inside `unshare -n -m` (a private network and mount namespace): nothing is added to the
# host's network. Exit: the clock service's status (0: the run completed), 77 when a tool is missing.
set -euo pipefail
src=${HIL_SOURCE_DIR:?HIL_SOURCE_DIR: the source tree}
bin=${HIL_BIN:?HIL_BIN: the directory with hil-run and the nodes}
src=$(cd "$src" && pwd)
bin=$(cd "$bin" && pwd)

# A missing prerequisite skips (exit 77) on a developer's machine; under CI (CI=true, where
# scripts/install-deps.sh installed everything) it is a failure: a skip there would hide a test.
skip() {
  if [ "${CI:-}" = true ]; then echo "FAIL (CI=true, no skip): $*"; exit 1; fi
  echo "SKIP: $*"; exit 77
}
if [ -z "${HIL_EMULATE_INNER:-}" ]; then
  for tool in docker-compose fastdds jq unshare ip; do
    command -v "$tool" > /dev/null || skip "$tool not found"
  done
  for exe in hil-run hil-clock hil-plant hil-actuator hil-controller hil-sim; do
    [ -x "$bin/$exe" ] || skip "$bin/$exe not built"
  done
  if [ "$(id -u)" -ne 0 ] || ! unshare -n -m true 2> /dev/null; then
    skip "needs root and unshare -n -m (network namespaces)"
  fi
  exec env HIL_EMULATE_INNER=1 HIL_SOURCE_DIR="$src" HIL_BIN="$bin" \
    unshare -n -m --propagation private bash "$0" "$@"
fi

work=$(mktemp -d /tmp/hil-compose-emulation.XXXXXX)
pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill -TERM -- "-$pid" 2> /dev/null || true; done
  sleep 0.5
  for pid in "${pids[@]}"; do kill -KILL -- "-$pid" 2> /dev/null || true; done
  wait 2> /dev/null || true
  [ -n "${HIL_KEEP_EMULATION:-}" ] || rm -rf "$work"
}
trap cleanup EXIT

# The normalized compose file, with its defaults (no HIL_* from the environment).
env -u HIL_SCENARIO docker-compose -f "$src/docker/compose.yaml" config |
  python3 -c 'import json,sys,yaml; json.dump(yaml.safe_load(sys.stdin), sys.stdout)' > "$work/config.json"
network=$(jq -r '.networks | keys[0]' "$work/config.json")
subnet=$(jq -r ".networks[\"$network\"].ipam.config[0].subnet" "$work/config.json")
prefix=${subnet#*/}

# ip netns in this private mount namespace only.
mkdir -p /run/netns
mount -t tmpfs tmpfs /run/netns
ip link set lo up
ip link add hilbr0 type bridge
ip link set hilbr0 up

mkdir -p "$work/runs" "$work/logs"
export PATH="$bin:$src/docker:$PATH"
export HIL_LINGER_S=${HIL_LINGER_S:-60}
declare -A pid_of
start_service() {
  local name=$1 addr i=0
  addr=$(jq -r ".services[\"$name\"].networks[\"$network\"].ipv4_address" "$work/config.json")
  ip netns add "hil-$name"
  ip link add "v-$name" type veth peer name eth0 netns "hil-$name"
  ip link set "v-$name" master hilbr0 up
  ip -n "hil-$name" link set lo up
  ip -n "hil-$name" addr add "$addr/$prefix" dev eth0
  ip -n "hil-$name" link set eth0 up
  local -a argv=()
  while IFS= read -r arg; do
    argv[i]=${arg//\/runs\//$work/runs/}
    i=$((i + 1))
  done < <(jq -r ".services[\"$name\"].command[]" "$work/config.json")
  echo "emulate: $name ($addr): ${argv[*]}"
  # Each service in a process group of its own (setsid), stopped as a group: `fastdds discovery`
  # is a Python wrapper around fast-discovery-server, which outlived a TERM sent to the wrapper
  # alone (left running after the test, seen).
  (cd "$src" && exec setsid ip netns exec "hil-$name" "${argv[@]}") > "$work/logs/$name.log" 2>&1 &
  pid_of[$name]=$!
  pids+=($!)
}

# depends_on order: discovery, clock, then the nodes.
start_service discovery
sleep 0.5
start_service clock
for node in plant actuator controller; do start_service "$node"; done

# --abort-on-container-exit --exit-code-from clock: the first service to exit stops the others.
status=0
first=""
while [ -z "$first" ]; do
  for name in "${!pid_of[@]}"; do
    if ! kill -0 "${pid_of[$name]}" 2> /dev/null; then first=$name; break; fi
  done
  [ -n "$first" ] || sleep 0.2
done
wait "${pid_of[$first]}" || status=$?
echo "emulate: first service to exit: $first (status $status)"
if [ "$first" != clock ]; then
  kill -TERM -- "-${pid_of[clock]}" 2> /dev/null || true
  status=0
  wait "${pid_of[clock]}" || status=$?
  echo "emulate: clock stopped by the abort: status $status"
fi
for name in discovery plant actuator controller; do
  # fast-discovery-server deletes its participant on SIGINT (its Ctrl-C); SIGTERM kills it outright
  # and leaves its shared-memory segment in /dev/shm (seen).
  signal=TERM
  [ "$name" = discovery ] && signal=INT
  kill -"$signal" -- "-${pid_of[$name]}" 2> /dev/null || true
  node_status=0
  wait "${pid_of[$name]}" || node_status=$?
  echo "emulate: $name stopped, status $node_status"
  if [ "$name" != discovery ] && [ "$node_status" -ne 0 ]; then
    echo "FAIL: $name exited $node_status"; status=1
  fi
done
# A service's group may outlive its first process by a moment (fast-discovery-server takes about a
# second to leave after TERM): wait for every group to be gone (bounded), then kill what is left.
for name in "${!pid_of[@]}"; do
  for _ in $(seq 50); do kill -0 -- "-${pid_of[$name]}" 2> /dev/null || break; sleep 0.1; done
  kill -KILL -- "-${pid_of[$name]}" 2> /dev/null || true
done
pids=()

scenario=$(jq -r '.services.clock.command[1]' "$work/config.json")
run_dir=$(find "$work/runs" -mindepth 1 -maxdepth 1 -type d | head -1)
if [ "$status" -ne 0 ] || [ -z "$run_dir" ] || [ ! -f "$run_dir/metrics.json" ]; then
  echo "FAIL: clock status $status; logs:"
  tail -n 15 "$work"/logs/*.log
  [ -n "$run_dir" ] && tail -n 15 "$run_dir"/*.log 2> /dev/null
  exit "$((status == 0 ? 1 : status))"
fi
complete=$(jq -r '.complete' "$run_dir/metrics.json")
steps=$(jq -r '.steps' "$run_dir/metrics.json")
echo "emulate: run folder $(basename "$run_dir"): complete $complete, $steps steps," \
  "end_reason $(jq -r '.end_reason' "$run_dir/metrics.json")"
[ "$complete" = true ] || { echo "FAIL: the run did not complete"; exit 1; }
# Each node ran on its own address as a client of the server (its log names the transport).
for node in plant actuator controller; do
  addr=$(jq -r ".services[\"$node\"].networks[\"$network\"].ipv4_address" "$work/config.json")
  grep -q "UDPv4 on $addr, discovery-server client of" "$work/logs/$node.log" ||
    { echo "FAIL: $node's log does not show the discovery-server transport on $addr"; exit 1; }
done
# hil-sim is a prerequisite (checked above): the byte comparison always runs.
(cd "$src" && "$bin/hil-sim" "$scenario" --out "$work/sim" --no-figures > /dev/null 2>&1) ||
  { echo "FAIL: hil-sim $scenario failed"; exit 1; }
if cmp "$work/sim/timeseries.csv" "$run_dir/timeseries.csv"; then
  echo "emulate: timeseries.csv equals hil-sim's byte for byte"
else
  echo "FAIL: timeseries.csv differs from hil-sim's"; exit 1
fi
echo "PASS: docker/compose.yaml topology ran $(basename "$run_dir") across five namespaces"
