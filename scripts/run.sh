#!/usr/bin/env bash
# Builds the project and runs the default scenario: the README's main command.
#   bash scripts/run.sh [SCENARIO] [hil-sim options...]
# Installs the Debian packages it needs (as root, idempotent), builds the release preset, runs the
# paper's Example 9 (or SCENARIO) and prints its metrics; the run folder is runs/<scenario name>.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh
cmake --preset release > /dev/null
cmake --build --preset release -j "$(nproc 2>/dev/null || echo 2)"

scenario=${1:-scenarios/example9-deadzone.toml}
shift || true
exec ./build/bin/hil-sim "$scenario" "$@"
