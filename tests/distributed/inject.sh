#!/usr/bin/env bash
# Bad samples from a stray writer (hil-inject) into a running lockstep run paced at rtf 0.5: a
# non-finite PlantState, one of another run, one of another step. The controller's log names the
# topic and the writer for each; the run still completes and its time series still equals hil-sim's
# (the rejected samples were not used).
source "$(dirname "$0")/lib.sh"
short_scenario "$WORK/short.toml" 2
run_sim "$WORK/short.toml" "$WORK/sim"
lease_domain $$
domain=$DOMAIN
start launcher "$HIL_BIN/hil-run" "$WORK/short.toml" --out "$WORK/run" --domain "$domain" --rtf 0.5 \
  --no-figures --quiet
launcher=$LAST_PID
wait_until 30 rows_at_least "$WORK/run/timeseries.csv" 20 || fail "no progress: $(tail -n 20 "$WORK/launcher.out")"
start inject "$HIL_TEST_BIN/hil-inject" --domain "$domain" --at 500:nan --at 700:run --at 900:step --timeout-s 20
inject=$LAST_PID
wait_exit "$inject" 30
[ "$EXIT_STATUS" -eq 0 ] || fail "hil-inject exit $EXIT_STATUS: $(cat "$WORK/inject.out")"
guid=$(sed -n 's/^writer //p' "$WORK/inject.out")
[ -n "$guid" ] || fail "hil-inject printed no writer GUID"
wait_exit "$launcher" 60
[ "$EXIT_STATUS" -eq 0 ] || fail "hil-run exit $EXIT_STATUS: $(tail -n 30 "$WORK/launcher.out")"
rejected=$(grep -c "rejected hil/plant/state sample from writer $guid" "$WORK/run/controller.log")
grep "sample from writer $guid" "$WORK/run/controller.log" | sed 's/^/    controller: /' >&2
grep "sample from writer $guid" "$WORK/run/recorder.log" | sed 's/^/    recorder: /' >&2
[ "$rejected" -eq 3 ] || fail "the controller's log names writer $guid on hil/plant/state $rejected times, expected 3"
[ "$(grep -c "sample from writer $guid" "$WORK/run/recorder.log")" -eq 3 ] || fail "the recorder did not reject all 3"
jq -e '.processes.controller.rejected_samples >= 3 and .processes.recorder.rejected_samples >= 3' "$WORK/run/metrics.json" >/dev/null ||
  fail "rejected_samples: $(jq -c '.processes | map_values(.rejected_samples)' "$WORK/run/metrics.json")"
cmp "$WORK/sim/timeseries.csv" "$WORK/run/timeseries.csv" || fail "the time series differs from hil-sim's: a rejected sample was used"
check_no_orphans "$WORK/run/metrics.json"
check_no_shm_leftovers
pass "3 bad samples rejected by controller and recorder, run == hil-sim"
