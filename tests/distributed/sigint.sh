#!/usr/bin/env bash
# SIGINT to hil-run mid-run: SIGTERM forwarded to every process, a clean stop, the partial run
# folder kept with metrics.json complete = false and end_reason "interrupted", exit 130.
source "$(dirname "$0")/lib.sh"
scenario="$SCENARIOS/example9-deadzone.toml"
run_sim "$scenario" "$WORK/sim"
start launcher "$HIL_BIN/hil-run" "$scenario" --out "$WORK/run" --no-figures
launcher=$LAST_PID
wait_until 90 rows_at_least "$WORK/run/timeseries.csv" 1500 || fail "no progress: $(tail -n 20 "$WORK/launcher.out")"
t0=$(now_ns)
kill -INT "$launcher"
wait_exit "$launcher" 20
log "SIGINT: hil-run exited $EXIT_STATUS after $(ms_since "$t0") ms"
[ "$EXIT_STATUS" -eq 130 ] || fail "hil-run exit $EXIT_STATUS, expected 130: $(tail -n 20 "$WORK/launcher.out")"
m="$WORK/run/metrics.json"
jq -e '.complete == false and .end_reason == "interrupted"' "$m" >/dev/null ||
  fail "metrics.json: $(jq -c '{complete, end_reason}' "$m")"
jq -e '[.processes[] | .exit_status] | all(. != null and . != 137)' "$m" >/dev/null ||
  fail "a process had to be killed: $(jq -c '.processes | map_values(.exit)' "$m")"
for f in scenario.toml timeseries.csv metrics.json clock.log plant.log actuator.log controller.log recorder.log; do
  [ -s "$WORK/run/$f" ] || fail "partial run folder lacks $f"
done
check_no_orphans "$m"
check_no_shm_leftovers
check_partial_series "$WORK/run" "$WORK/sim"
pass "SIGINT: exit 130, $(rows "$WORK/run/timeseries.csv") rows kept, complete=false"
