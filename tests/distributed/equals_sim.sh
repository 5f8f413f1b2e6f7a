#!/usr/bin/env bash
# A distributed run of SCENARIO through hil-run (4 processes + the recorder) writes the same
# timeseries.csv as hil-sim, byte for byte, and the same tracking metrics; every process exits 0.
#   equals_sim.sh SCENARIO [--twice] [--shm] [--window W]
#     --twice:    a second distributed run, identical to the first
#     --shm:      every process also on Fast DDS's shared-memory transport (opt-in, docs/transports.md)
#     --window W: the clock's lockstep grant window (docs/lockstep.md); the clock must log it
source "$(dirname "$0")/lib.sh"
scenario=$1
shift
twice=0
shm=()
window=()
while [ $# -gt 0 ]; do
  case $1 in
    --twice) twice=1 ;;
    --shm) shm=(--shm) ;;
    --window) window=(--window "$2"); shift ;;
    *) fail "unknown option $1" ;;
  esac
  shift
done

run_sim "$scenario" "$WORK/sim"

distributed_run() {  # distributed_run OUT
  local out=$1 t0 status
  t0=$(now_ns)
  "$HIL_BIN/hil-run" "$scenario" --out "$out" --no-figures --quiet "${shm[@]}" "${window[@]}" >"$out.out" 2>&1
  status=$?
  log "hil-run $(basename "$scenario"): exit $status in $(ms_since "$t0") ms," \
    "$(jqr "$out/metrics.json" .steps_per_s) steps/s, startup $(jqr "$out/metrics.json" .startup_s) s"
  [ "$status" -eq 0 ] || fail "hil-run exit $status: $(tail -n 30 "$out.out")"
  jq -e '.complete == true and .end_reason == "completed" and .mode == "distributed"' \
    "$out/metrics.json" >/dev/null || fail "metrics.json: not a completed distributed run"
  jq -e '[.processes[] | .exit_status] | all(. == 0)' "$out/metrics.json" >/dev/null ||
    fail "a process did not exit 0: $(jq -c '.processes | map_values(.exit)' "$out/metrics.json")"
  jq -e '.processes | keys == ["actuator","clock","controller","plant","recorder"]' \
    "$out/metrics.json" >/dev/null || fail "metrics.json processes: $(jq -c '.processes | keys' "$out/metrics.json")"
  cmp "$WORK/sim/timeseries.csv" "$out/timeseries.csv" ||
    fail "timeseries.csv differs from hil-sim's ($(rows "$out/timeseries.csv") rows vs $(rows "$WORK/sim/timeseries.csv"))"
  cmp "$WORK/sim/scenario.toml" "$out/scenario.toml" || fail "scenario.toml differs from hil-sim's"
  # The metrics computed from the rows are the in-process ones; timing keys are loose sanity bounds.
  local key
  for key in steps tracking_rms_deg tracking_max_deg u_rms_deg u_max_abs delta_max_abs \
    delta_rate_max_degps delta_total_variation_deg zeta_max zeta_final guard_steps dead_band_fraction \
    backlash_hold_fraction saturated_fraction rate_limited_fraction; do
    [ "$(jq -c ".$key" "$WORK/sim/metrics.json")" = "$(jq -c ".$key" "$out/metrics.json")" ] ||
      fail "metrics.json $key: hil-sim $(jq -c ".$key" "$WORK/sim/metrics.json"), hil-run $(jq -c ".$key" "$out/metrics.json")"
  done
  jq -e '(.tracking_rms_deg | . > 0 and . < 5) and .steps_per_s > 50 and .startup_s > 0 and
         .startup_s < 10 and .wall_time_s > 0 and .real_time_factor > 0 and
         ([.processes[] | .max_rss_kb] | all(. > 1000 and . < 500000))' "$out/metrics.json" >/dev/null ||
    fail "metrics out of sanity bounds: $(jq -c '{tracking_rms_deg, steps_per_s, startup_s, wall_time_s}' "$out/metrics.json")"
  for f in clock plant actuator controller recorder hil-run; do
    [ -s "$out/$f.log" ] || fail "no log $out/$f.log"
  done
  # The transport each node says it created (the first line of its log).
  local want="transport 'loopback': UDPv4 on 127.0.0.1"
  [ ${#shm[@]} -gt 0 ] && want="transport 'loopback': shared memory + UDPv4 on 127.0.0.1"
  for f in clock plant actuator controller; do
    grep -qF "$want" "$out/$f.log" || fail "$f did not use $want: $(head -n 1 "$out/$f.log")"
  done
  local w=${window[1]:-4}
  grep -q "lockstep grant window: $w step(s)" "$out/clock.log" ||
    fail "the clock did not run with grant window $w: $(grep 'grant window' "$out/clock.log")"
  check_no_orphans "$out/metrics.json"
}

distributed_run "$WORK/run1"
if [ "$twice" -eq 1 ]; then
  distributed_run "$WORK/run2"
  cmp "$WORK/run1/timeseries.csv" "$WORK/run2/timeseries.csv" || fail "two distributed runs differ"
fi
check_no_shm_leftovers
pass "$(basename "$scenario"): distributed == in-process$([ "$twice" -eq 1 ] && echo ', twice')$([ ${#shm[@]} -gt 0 ] && echo ', over shared memory')$([ ${#window[@]} -gt 0 ] && echo ", grant window ${window[1]}")"
