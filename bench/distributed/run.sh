#!/usr/bin/env bash
# Distributed lockstep benchmark (docs/benchmarks.md, section "Distributed lockstep"). Not a test.
# In one run, inside a private network namespace:
#   1. hil-latency --role both: one-way latency over shared memory and over UDP only (the reference)
#   2. hil-run on a 100 s Example 9 (100 000 steps: clock, plant, actuator, controller + recorder),
#      over UDP-only loopback (the default) with grant window 4 and 1, and over shared memory (--shm):
#      steps/s, step period, wake-ups per step (voluntary context switches), startup time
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

# udp: the default (UDP only, grant window 4); udp-w1: the clock on every step's path (--window 1,
# the protocol before the grant window); shm: the opt-in shared-memory transport, window 4.
runs=(udp udp-w1 shm)
for path in "${runs[@]}"; do
  extra=()
  [ "$path" = shm ] && extra=(--shm)
  [ "$path" = udp-w1 ] && extra=(--window 1)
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
lat() { local f=$1; [ "$f" = shm ] || f=udp; jq -r ".one_way_us.$2" "$out/latency-$f.json"; }
label() {
  case $1 in
    udp) echo 'UDP only (the default), window 4' ;;
    udp-w1) echo 'UDP only, window 1 (--window 1)' ;;
    shm) echo 'shared memory + UDP (--shm), window 4' ;;
  esac
}
# Voluntary context switches (wake-ups) per step, summed over the five processes (wait4 ru_nvcsw;
# the recorder's count is hil-run's whole process).
wakeups() { jq -r '([.processes[] | .voluntary_switches] | add) / .steps' "$out/run-$1/metrics.json"; }
metric() { jq -r "$2" "$out/run-$1/metrics.json"; }
{
  echo "Measured $(date -u +%Y-%m-%dT%H:%MZ) on $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg);"
  echo "$(uname -r); command: \`bench/distributed/run.sh --duration $duration --samples $samples\`."
  echo
  echo "| path | one-way latency p50 / p90 / p99 [µs] | steps/s | step period [µs] | period / one-way p50 | wake-ups per step | startup to step 0 [s] |"
  echo "|---|---|---|---|---|---|---|"
  for path in "${runs[@]}"; do
    p50=$(lat "$path" median)
    rate=$(metric "$path" .steps_per_s)
    period=$(awk "BEGIN{printf \"%.1f\", 1e6 / $rate}")
    ratio=$(awk "BEGIN{printf \"%.1f\", 1e6 / $rate / $p50}")
    printf '| %s | %.1f / %.1f / %.1f | %.0f | %s | %s | %.1f | %.3f |\n' "$(label "$path")" \
      "$p50" "$(lat "$path" p90)" "$(lat "$path" p99)" "$rate" "$period" "$ratio" "$(wakeups "$path")" \
      "$(metric "$path" .startup_s)"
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
  rate=$(metric udp .steps_per_s)
  p50=$(lat udp median)
  ratio=$(awk "BEGIN{printf \"%.1f\", 1e6 / $rate / $p50}")
  startup=$(metric udp .startup_s)
  rss=$(jq '[.processes[] | .max_rss_kb] | max / 1024' "$out/run-udp/metrics.json")
  verdict() { [ "$1" = 1 ] && echo met || echo "**not met**"; }
  echo "Targets (the default run: UDP only, window 4):"
  echo "- >= 5000 steps/s: $(printf '%.0f' "$rate") — $(verdict "$(awk "BEGIN{print ($rate >= 5000)}")")"
  echo "- step period <= 4x one-way p50: ${ratio}x — $(verdict "$(awk "BEGIN{print ($ratio <= 4)}")")"
  echo "- startup to step 0 <= 1.5 s: $(printf '%.3f' "$startup") s — $(verdict "$(awk "BEGIN{print ($startup <= 1.5)}")")"
  echo "- <= 40 MB resident per process: max $(printf '%.1f' "$rss") MB — $(verdict "$(awk "BEGIN{print ($rss <= 40)}")")"
} | tee "$out/results.md"
