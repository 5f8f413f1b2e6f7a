#!/usr/bin/env bash
# Pause and resume: SIGUSR1 to hil-run (forwarded to hil-clock) stops the ticks, the time series stops
# growing while paused; SIGUSR2 resumes; the run completes, every process exits 0, and the result is
# still hil-sim's bit for bit (a pause changes nothing but wall time).
source "$(dirname "$0")/lib.sh"
short_scenario "$WORK/short.toml" 6.0
run_sim "$WORK/short.toml" "$WORK/sim"
# Paced at 2x real time, so the run lasts long enough (3 s) to pause it mid-way.
start launcher "$HIL_BIN/hil-run" "$WORK/short.toml" --out "$WORK/run" --no-figures --rtf 2
launcher=$LAST_PID
wait_until 60 rows_at_least "$WORK/run/timeseries.csv" 1000 || fail "no progress: $(tail -n 20 "$WORK/launcher.out")"
kill -USR1 "$launcher"
paused_logged() { grep -q "paused at step" "$WORK/run/clock.log"; }
wait_until 5 paused_logged || fail "the clock did not log a pause: $(tail -n 5 "$WORK/run/clock.log")"
# The step in flight when the pause came completes; after that nothing moves. Two samples of the
# row count 0.5 s apart (at 2x real time that is 1000 steps if it were running).
wait_until 5 bash -c "a=\$(wc -l < '$WORK/run/timeseries.csv'); sleep 0.1; [ \"\$a\" -eq \"\$(wc -l < '$WORK/run/timeseries.csv')\" ]" ||
  fail "the time series keeps growing after the pause"
r1=$(rows "$WORK/run/timeseries.csv")
sleep 0.5  # a measurement interval, not a wait for a condition
r2=$(rows "$WORK/run/timeseries.csv")
[ "$r1" -eq "$r2" ] || fail "paused run advanced from $r1 to $r2 rows in 0.5 s"
[ "$r1" -lt 6000 ] || fail "the run finished before the pause took effect"
log "paused at $r1 rows, still $r2 rows 0.5 s later"
kill -USR2 "$launcher"
wait_exit "$launcher" 60
[ "$EXIT_STATUS" -eq 0 ] || fail "hil-run exit $EXIT_STATUS after resume: $(tail -n 20 "$WORK/launcher.out")"
grep -q "resumed at step" "$WORK/run/clock.log" || fail "the clock did not log the resume"
cmp "$WORK/sim/timeseries.csv" "$WORK/run/timeseries.csv" || fail "paused run differs from hil-sim's"
check_no_orphans "$WORK/run/metrics.json"
check_no_shm_leftovers
pass "paused at $r1 rows, resumed, completed identical to hil-sim"
