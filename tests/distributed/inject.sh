#!/usr/bin/env bash
# Bad samples from a stray writer (hil-inject) into a running lockstep run paced at rtf 0.5: a
# non-finite PlantState, one of another run, one of another step. The writer is not the run's plant,
# so all three are refused as foreign_writer: the controller's and the recorder's logs name the topic
# and the writer once, the counts say 3; the run still completes and its time series still equals
# hil-sim's (the rejected samples were not used).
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
# hil-inject is not the run's plant: each of its samples is refused for its writer before any other
# check (docs/topics.md, "Who may write what"), logged in full once per reader and counted.
for who in controller recorder; do
  grep "sample from writer $guid" "$WORK/run/$who.log" | sed "s/^/    $who: /" >&2
  grep -q "rejected hil/plant/state sample from writer $guid: not a writer of this run's plant" "$WORK/run/$who.log" ||
    fail "the $who's log does not name writer $guid as foreign"
  [ "$(grep -c "sample from writer $guid" "$WORK/run/$who.log")" -eq 1 ] ||
    fail "the $who logged writer $guid more than once (the rest belongs in the once-a-second summary)"
done
jq -e '.processes.controller.rejected_by_reason.foreign_writer >= 3 and .processes.recorder.rejected_by_reason.foreign_writer >= 3 and .processes.controller.foreign_writers >= 1' "$WORK/run/metrics.json" >/dev/null ||
  fail "rejected: $(jq -c '.processes | map_values({rejected_samples, rejected_by_reason, foreign_writers})' "$WORK/run/metrics.json")"
cmp "$WORK/sim/timeseries.csv" "$WORK/run/timeseries.csv" || fail "the time series differs from hil-sim's: a rejected sample was used"
check_no_orphans "$WORK/run/metrics.json"
check_no_shm_leftovers
pass "3 samples of a foreign writer rejected by controller and recorder, run == hil-sim"
