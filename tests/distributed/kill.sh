#!/usr/bin/env bash
# SIGKILL of one process (clock, plant, actuator or controller) at a random-ish step of Example 9:
# the run ends within 1 s of the kill with an error naming the dead participant, every other
# process exits non-zero, no orphan, no /dev/shm leftovers, and timeseries.csv holds every step
# completed before the kill (a byte prefix of hil-sim's).
source "$(dirname "$0")/lib.sh"
#   kill.sh VICTIM [secure]   secure: the run with DDS Security (a throw-away keystore)
victim=$1
secure=()
[ "${2:-}" = secure ] && secure=(--security "$WORK/no-keystore")
scenario="$SCENARIOS/example9-deadzone.toml"
run_sim "$scenario" "$WORK/sim"
start launcher "$HIL_BIN/hil-run" "$scenario" --out "$WORK/run" --no-figures --quiet "${secure[@]}"
launcher=$LAST_PID
at=$((1000 + RANDOM % 4000))
wait_until 90 rows_at_least "$WORK/run/timeseries.csv" "$at" ||
  fail "the run did not reach step $at: $(tail -n 20 "$WORK/launcher.out")"
pid=$(pgrep -f -- "hil-$victim --scenario $WORK/run/scenario.toml")
[ -n "$pid" ] || fail "no hil-$victim process"
kill_ns=$(now_ns)
kill -KILL "$pid"
wait_exit "$launcher" 30
launcher_ms=$(ms_since "$kill_ns")
[ "$EXIT_STATUS" -eq 1 ] || fail "hil-run exit $EXIT_STATUS, expected 1"
m="$WORK/run/metrics.json"
last_exit_ns=$(jq "[.processes[] | select(.exit_unix_ns != null) | .exit_unix_ns] | max" "$m")
end_ms=$(( (last_exit_ns - kill_ns) / 1000000 ))
log "killed $victim (pid $pid) at row >= $at: every process gone after $end_ms ms, hil-run exited after $launcher_ms ms;" \
  "$(rows "$WORK/run/timeseries.csv") rows; end_reason: $(jqr "$m" .end_reason)"
# The issue's bound: the run ends within 1 s of the kill. Typical runs end 0.44-0.49 s after it; the
# slowest seen, 0.82 s, is hil-run's escalation (SIGTERM 0.3 s after the death, SIGKILL 0.5 s later
# for a survivor stuck writing to the dead process's shared-memory port). HIL_KILL_LIMIT_MS overrides.
limit=${HIL_KILL_LIMIT_MS:-1000}
[ "$end_ms" -le "$limit" ] || fail "the run ended $end_ms ms after the kill (limit $limit ms)"
grep -q "$victim killed by SIGKILL" "$WORK/launcher.out" || fail "hil-run's error does not name $victim: $(tail -n 30 "$WORK/launcher.out")"
jq -e --arg v "$victim" '.complete == false and (.end_reason | contains($v + " killed by SIGKILL")) and
   .processes[$v].exit == "killed by SIGKILL" and
   ([.processes | to_entries[] | select(.key != $v) | .value.exit_status] | all(. != 0))' "$m" >/dev/null ||
  fail "metrics.json: $(jq -c '{end_reason, complete, exits: (.processes | map_values(.exit))}' "$m")"
# hil-run names the victim (above) before the clock can: it sees the exit at once, and stops the
# others 0.3 s later, before the clock's 500 ms heartbeat limit; so the clock's own message is not
# checked (it may be "interrupted by signal 15").
check_no_orphans "$m"
check_no_shm_leftovers
check_partial_series "$WORK/run" "$WORK/sim"
pass "kill -9 $victim: run over in $end_ms ms, hil-run exit 1 after $launcher_ms ms"
