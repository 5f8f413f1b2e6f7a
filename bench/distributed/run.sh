#!/usr/bin/env bash
# Distributed lockstep benchmark (docs/benchmarks.md, section "Distributed lockstep"). Not a test.
# In one run, inside a private network namespace:
#   1. hil-latency --role both: one-way latency over shared memory and over UDP only (the reference)
#   2. hil-run on a 100 s Example 9 (100 000 steps: clock, plant, actuator, controller + recorder),
#      over shared memory (--shm) and over UDP-only loopback (the default): steps/s, step period, startup time
#      to step 0, peak resident memory per process (wait4 ru_maxrss, in metrics.json)
#   3. Cyclone's ddsperf ping/pong if it is installed
# and prints a markdown table (also written to OUT/results.md) with the step period as a multiple of
# the one-way latency and the issue's targets.
#
#   bench/distributed/run.sh [--build DIR] [--out DIR] [--duration S] [--samples N]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
build="$root/build"
out=""
duration=100
samples=20000
while [ $# -gt 0 ]; do
  case $1 in
    --build) build=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --duration) duration=$2; shift 2 ;;
    --samples) samples=$2; shift 2 ;;
    *) echo "usage: $0 [--build DIR] [--out DIR] [--duration S] [--samples N]" >&2; exit 2 ;;
  esac
done
out=${out:-$build/bench-distributed}
bin="$build/bin"

# A private network namespace (only lo), unless already in one.
if ip -o link show 2>/dev/null | grep -qv ': lo:'; then
  [ -n "${HIL_BENCH_NETNS:-}" ] && { echo "not in a private network namespace" >&2; exit 1; }
  export HIL_BENCH_NETNS=1
  exec unshare -n bash -c 'ip link set lo up && exec bash "$@"' bash "$0" --build "$build" --out "$out" \
    --duration "$duration" --samples "$samples"
fi
ip link set lo up 2>/dev/null || true
for tool in hil-latency hil-run hil-clock hil-plant hil-actuator hil-controller; do
  [ -x "$bin/$tool" ] || { echo "$bin/$tool missing: build first (cmake --build build)" >&2; exit 1; }
done
command -v jq >/dev/null || { echo "jq is needed" >&2; exit 1; }
rm -rf "$out"
mkdir -p "$out"
domain=$((1 + ($$ % 200)))

echo "== one-way latency (hil-latency --role both, $samples samples)" >&2
"$bin/hil-latency" --role both --samples "$samples" --domain "$domain" --log-level warn \
  --shm --json "$out/latency-shm.json" >&2
"$bin/hil-latency" --role both --samples "$samples" --domain "$domain" --log-level warn --no-shm \
  --json "$out/latency-udp.json" >&2

# The benchmark scenario: Example 9 for $duration s (metrics window unchanged).
cat >"$out/example9-long.toml" <<TOML
base = "$root/scenarios/example9-deadzone.toml"
name = "example9-long"
[run]
duration_s = $duration
TOML

runs=(shm udp)
for path in "${runs[@]}"; do
  extra=()
  [ "$path" = shm ] && extra=(--shm)
  echo "== lockstep: hil-run example9-long ($duration s) over $path" >&2
  "$bin/hil-run" "$out/example9-long.toml" --out "$out/run-$path" --no-figures --quiet "${extra[@]}" \
    >"$out/run-$path.out" 2>&1 || { echo "hil-run over $path failed:" >&2; tail -n 30 "$out/run-$path.out" >&2; exit 1; }
  tail -n 8 "$out/run-$path.out" >&2
done

ddsperf_line="not installed (\`ddsperf\` from cyclonedds-tools is not on this machine): no Cyclone reference in this run"
if command -v ddsperf >/dev/null; then
  echo "== ddsperf ping/pong (Cyclone DDS, UDP)" >&2
  ddsperf -D 5 pong >/dev/null 2>&1 &
  pong=$!
  ddsperf -D 5 ping >"$out/ddsperf.txt" 2>&1 || true
  kill "$pong" 2>/dev/null || true
  wait "$pong" 2>/dev/null || true
  ddsperf_line="see $out/ddsperf.txt (half the round trip is the one-way latency)"
fi

# The table.
lat() { jq -r ".one_way_us.$2" "$out/latency-$1.json"; }
metric() { jq -r "$2" "$out/run-$1/metrics.json"; }
{
  echo "Measured $(date -u +%Y-%m-%dT%H:%MZ) on $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg);"
  echo "$(uname -r); command: \`bench/distributed/run.sh --duration $duration --samples $samples\`."
  echo
  echo "| path | one-way latency p50 / p90 / p99 [µs] | steps/s | step period [µs] | period / one-way p50 | startup to step 0 [s] |"
  echo "|---|---|---|---|---|---|"
  for path in "${runs[@]}"; do
    p50=$(lat "$path" median)
    rate=$(metric "$path" .steps_per_s)
    period=$(awk "BEGIN{printf \"%.1f\", 1e6 / $rate}")
    ratio=$(awk "BEGIN{printf \"%.1f\", 1e6 / $rate / $p50}")
    printf '| %s | %.1f / %.1f / %.1f | %.0f | %s | %s | %.3f |\n' "$([ "$path" = shm ] && echo 'shared memory + UDP' || echo 'UDP only (the default)')" \
      "$p50" "$(lat "$path" p90)" "$(lat "$path" p99)" "$rate" "$period" "$ratio" "$(metric "$path" .startup_s)"
  done
  echo
  echo "Peak resident memory per process (wait4 ru_maxrss; the recorder is hil-run itself) [MB]:"
  echo
  echo "| path | clock | plant | actuator | controller | recorder (hil-run) |"
  echo "|---|---|---|---|---|---|"
  for path in "${runs[@]}"; do
    printf '| %s |' "$path"
    for p in clock plant actuator controller recorder; do
      printf ' %.1f |' "$(awk "BEGIN{print $(metric "$path" ".processes.$p.max_rss_kb") / 1024}")"
    done
    echo
  done
  echo
  echo "Cyclone ddsperf: $ddsperf_line."
  echo
  rate=$(metric shm .steps_per_s)
  p50=$(lat shm median)
  ratio=$(awk "BEGIN{printf \"%.1f\", 1e6 / $rate / $p50}")
  startup=$(metric shm .startup_s)
  rss=$(jq '[.processes[] | .max_rss_kb] | max / 1024' "$out/run-shm/metrics.json")
  verdict() { [ "$1" = 1 ] && echo met || echo "**not met**"; }
  echo "Targets (shared memory run):"
  echo "- >= 5000 steps/s: $(printf '%.0f' "$rate") — $(verdict "$(awk "BEGIN{print ($rate >= 5000)}")")"
  echo "- step period <= 5x one-way latency: ${ratio}x — $(verdict "$(awk "BEGIN{print ($ratio <= 5)}")")"
  echo "- startup to step 0 <= 1.5 s: $(printf '%.3f' "$startup") s — $(verdict "$(awk "BEGIN{print ($startup <= 1.5)}")")"
  echo "- <= 40 MB resident per process: max $(printf '%.1f' "$rss") MB — $(verdict "$(awk "BEGIN{print ($rss <= 40)}")")"
} | tee "$out/results.md"
