#!/usr/bin/env bash
# Builds the project and passes its tests: the README's test command, also what .ci/run calls.
#   bash scripts/test.sh [ctest arguments...]
# Installs the Debian packages it needs (as root, idempotent), builds the release preset outside any
# namespace, then runs ctest inside a private network namespace (unshare -n, only `lo` up), so no test
# can send anything off this machine even by mistake.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh
jobs=$(nproc 2>/dev/null || echo 2)
cmake --preset release
cmake --build --preset release -j "$jobs"

# Fast DDS leaves /dev/shm files when a process is killed; count them before and after.
shm_before=$(ls /dev/shm 2>/dev/null | grep -cE '^(fastrtps_|sem\.fastrtps_|fast_datasharing_)' || true)

status=0
unshare -n -- bash -c '
  set -e
  ip link set lo up
  if ip -o link show | grep -v " lo:" | grep -q "state UP"; then
    echo "test.sh: an interface other than lo is up inside the namespace" >&2; exit 1
  fi
  ctest --preset release -j 2 "$@"
' ctest-in-namespace "$@" || status=$?

shm_after=$(ls /dev/shm 2>/dev/null | grep -cE '^(fastrtps_|sem\.fastrtps_|fast_datasharing_)' || true)
if [ "$shm_after" -gt "$shm_before" ]; then
  echo "test.sh: the tests left $((shm_after - shm_before)) Fast DDS files in /dev/shm" >&2
fi
exit "$status"
