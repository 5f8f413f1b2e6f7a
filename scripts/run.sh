#!/usr/bin/env bash
# Builds the project and runs the default scenario: the README's main command.
#   bash scripts/run.sh [SCENARIO] [hil-run options...]
# Installs the Debian packages it needs (as root, idempotent), builds the release preset, runs the
# paper's Example 9 (or SCENARIO) distributed: hil-run starts hil-clock, hil-plant, hil-actuator and
# hil-controller as separate processes over Fast DDS (loopback profile: shared memory and UDP on
# 127.0.0.1 only, no multicast), records the run and prints its metrics; the run folder is
# runs/<scenario name>. The in-process reference of the same run: build/bin/hil-sim SCENARIO.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh
cmake --preset release > /dev/null
cmake --build --preset release -j "$(nproc 2>/dev/null || echo 2)"

scenario=${1:-scenarios/example9-deadzone.toml}
shift || true
exec ./build/bin/hil-run "$scenario" "$@"
