#!/usr/bin/env bash
# Runs the integration tests N times back to back while stress-ng keeps both cores busy, and reports
# every failure with its log: the check that no test fails by chance on a loaded machine.
#   bash scripts/stress-tests.sh N [ctest -R regex]
# Builds first (like scripts/test.sh); runs inside a private network namespace; prints one line per
# round and a closing "N passed, M failed" over all test runs. Exit 0 only if nothing failed.
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=${1:?usage: stress-tests.sh N [regex]}
regex=${2:-}
bash scripts/install-deps.sh
command -v stress-ng >/dev/null || apt-get install -y -qq --no-install-recommends stress-ng
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc 2>/dev/null || echo 2)"
out=$(mktemp -d "${TMPDIR:-/tmp}/hil-stress.XXXXXX")
echo "stress-tests: $rounds round(s) under stress-ng --cpu 2, logs in $out"
passed=0
failed=0
for round in $(seq 1 "$rounds"); do
  # The load: both cores busy for as long as the round lasts (stopped below), bounded by --timeout.
  stress-ng --cpu 2 --timeout 3600s --quiet &
  load=$!
  args=(--preset release -L integration -j 2 --output-on-failure)
  [ -n "$regex" ] && args+=(-R "$regex")
  set +e
  unshare -n -- bash -c 'ip link set lo up && ctest "$@"' ctest "${args[@]}" >"$out/round$round.log" 2>&1
  set -e
  kill "$load" 2>/dev/null || true
  wait "$load" 2>/dev/null || true
  p=$(grep -Eo '[0-9]+% tests passed, [0-9]+ tests failed out of [0-9]+' "$out/round$round.log" | tail -1)
  total=$(grep -Eo 'out of [0-9]+' <<<"$p" | grep -Eo '[0-9]+' || echo 0)
  f=$(grep -Eo '[0-9]+ tests failed' <<<"$p" | grep -Eo '^[0-9]+' || echo "$total")
  passed=$((passed + total - f))
  failed=$((failed + f))
  echo "round $round: ${p:-no ctest summary (see $out/round$round.log)}"
  grep -E '^\s+[0-9]+ - .* \(Failed|Timeout|Not Run\)' "$out/round$round.log" | sed 's/^/  failed: /' || true
done
echo "stress-tests: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
