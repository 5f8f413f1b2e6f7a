#!/usr/bin/env bash
# Real-time benchmark (issue 5): Example 9 for 60 s at 1 kHz (metrics window [1 s, end]) with `hil-run --mode realtime`, in two
# configurations of the clock's ticker: plain (sleep to each deadline) and SCHED_FIFO + spin.
# Reports overruns, tick jitter and state-to-delta latency (p50 / p99 / max), and, as the reference
# measured in the same run on the same machine, the lateness of a bare periodic thread
# (hil-bench-timer) with the same ticker settings; the ratio jitter p99 / reference p99 says how much
# the clock adds to the machine's floor. Right before and right after each run, the same-run floor
# of its overruns: hil-bench-chain, a bare chain of three processes doing three hops over Fast DDS
# at 1 kHz with the run's participant factory, transport and per-step QoS, its head ticking with
# the same settings; the ratio run overruns / floor overruns (the mean of the two floors) is the
# issue's figure (target <= 1.5). Runs inside `unshare -n` (loopback only).
#   bash bench/realtime/run.sh [DURATION_S]        (default 60; results: docs/benchmarks.md)
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
bin="$here/build/bin"
duration=${1:-60}
out=$(mktemp -d "${TMPDIR:-/tmp}/hil-rt-bench.XXXXXX")
trap 'rm -rf "$out"' EXIT
[ -x "$bin/hil-run" ] && [ -x "$bin/hil-bench-timer" ] && [ -x "$bin/hil-bench-chain" ] || {
  echo "build first: cmake --preset release && cmake --build --preset release" >&2
  exit 2
}
echo "real-time benchmark: ${duration} s of Example 9 at 1 kHz; $(nproc) cores; load $(cut -d' ' -f1-3 /proc/loadavg); $(date -u '+%Y-%m-%d %H:%M UTC')"
floor() {  # floor LABEL [ticker args...]: hil-bench-chain's JSON line, with the load at its start
  local label=$1
  shift
  local load json
  load=$(cut -d' ' -f1-3 /proc/loadavg)
  json=$(unshare -n bash -c 'ip link set lo up; exec "$@"' bash "$bin/hil-bench-chain" \
    --duration-s "$duration" "$@" --log-level warn 2>"$out/$label.err") || {
    echo "$label: hil-bench-chain failed: $(tail -n 5 "$out/$label.err")" >&2
    return 1
  }
  jq -c --arg load "$load" '. + {load: $load}' <<<"$json"
}
run() {  # run LABEL [hil-run / ticker args...]
  local label=$1
  shift
  local ticker=("$@")
  local ref before after load
  # Called as `run ... || status=1`, where set -e does not apply: every step checks its own status.
  ref=$("$bin/hil-bench-timer" --duration-s "$duration" "${ticker[@]}") || return 1
  # The floor right before and right after the run: the machine is shared, and two floors that
  # disagree say its load changed meanwhile (the ratio is then only as good as that agreement).
  before=$(floor "$label.floor-before" "${ticker[@]}") || return 1
  load=$(cut -d' ' -f1-3 /proc/loadavg)
  unshare -n bash -c 'ip link set lo up; exec "$@"' bash "$bin/hil-run" \
    "$here/scenarios/example9-deadzone.toml" --mode realtime "${ticker[@]}" \
    --set "run.duration_s=$duration" --set "run.eval_start_s=1" --set "run.eval_end_s=$duration" \
    --out "$out/$label" --no-figures --quiet >"$out/$label.out" 2>&1 || {
    echo "$label: hil-run failed (exit $?):" >&2
    grep -E 'error|end  ' "$out/$label.out" | head -n 5 >&2
    tail -n 5 "$out/$label.out" >&2
    jq -r '"  floor before \(.overruns) overruns of \(.judged) steps (\(.never_back) never back), load \(.load)"' \
      <<<"$before" >&2
    return 1
  }
  after=$(floor "$label.floor-after" "${ticker[@]}") || return 1
  jq -r --arg cfg "$label" --argjson ref "$ref" --argjson before "$before" --argjson after "$after" \
    --arg load "$load" '
    .realtime as $r |
    def us(x): (x / 1000 | floor | tostring);
    def ratio(a; b): if b > 0 then (a / b * 100 | floor) / 100 | tostring
                     elif a == 0 then "n/a (both 0)" else "inf (floor 0)" end;
    def floorline(name; f):
      "  \(name) \(f.overruns) overruns of \(f.judged) steps (\(f.never_back) never back), load \(f.load);" +
      " round trip p50 \(us(f.round_trip_ns.p50)) us  p99 \(us(f.round_trip_ns.p99)) us" +
      "  max \(us(f.round_trip_ns.max)) us; its tick jitter p99 \(us(f.tick_jitter_ns.p99)) us\n";
    (($before.overruns + $after.overruns) / 2) as $floor |
    "\($cfg) (load \($load) at its start): \(.steps) steps, \($r.overruns.total) overruns (" +
      ([$r.overruns | to_entries[] | select(.key != "total") | "\(.key) \(.value)"] | join(", ")) + ")\n" +
    "  tick jitter      p50 \(us($r.tick_jitter_ns.p50)) us  p99 \(us($r.tick_jitter_ns.p99)) us  max \(us($r.tick_jitter_ns.max)) us\n" +
    "  reference timer  p50 \(us($ref.p50)) us  p99 \(us($ref.p99)) us  max \(us($ref.max)) us" +
      "   (jitter p99 / reference p99 = \(if $ref.p99 > 0 then ($r.tick_jitter_ns.p99 / $ref.p99 * 100 | floor) / 100 else "n/a" end))\n" +
    "  state-to-delta   p50 \(us($r.state_to_delta_ns.p50)) us  p99 \(us($r.state_to_delta_ns.p99)) us  max \(us($r.state_to_delta_ns.max)) us\n" +
    "  tracking RMS \(.tracking_rms_deg) deg; wall \(.wall_time_s) s\n" +
    floorline("floor before"; $before) + floorline("floor after "; $after) +
    "  overruns: run \($r.overruns.total), floor \($floor) (mean of before and after), run / floor = " +
      ratio($r.overruns.total; $floor) + " (target <= 1.5; against before " +
      ratio($r.overruns.total; $before.overruns) + ", after " + ratio($r.overruns.total; $after.overruns) + ")"' \
    "$out/$label/metrics.json"
}
# A failed configuration (on a loaded machine a heartbeat can be missed) does not skip the next.
status=0
run plain || status=1
run fifo-spin --rt-priority 50 --spin-us 200 || status=1
exit $status
