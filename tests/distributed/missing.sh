#!/usr/bin/env bash
# A required participant that never appears (--external plant, nobody starts it): the wait is
# bounded by --wait-timeout-s, the error names "plant", the exit status is not 0.
source "$(dirname "$0")/lib.sh"
t0=$(now_ns)
start launcher "$HIL_BIN/hil-run" "$SCENARIOS/example9-deadzone.toml" --out "$WORK/run" --external plant \
  --wait-timeout-s 2 --no-figures
launcher=$LAST_PID
wait_exit "$launcher" 30
elapsed=$(ms_since "$t0")
log "hil-run exit $EXIT_STATUS after $elapsed ms"
[ "$EXIT_STATUS" -ne 0 ] && [ "$EXIT_STATUS" -ne 124 ] || fail "hil-run exit $EXIT_STATUS"
[ "$elapsed" -lt 12000 ] || fail "took $elapsed ms with --wait-timeout-s 2"
grep -q "waiting for.*plant" "$WORK/launcher.out" || fail "hil-run did not say it waits for the plant"
# The plant is the one missing; the actuator and the controller are only waiting for it, and the
# error says so (before, they were listed as STARTING as if they were broken too).
grep "the run failed" "$WORK/launcher.out" | grep -Eq "waiting for plant \(not seen on domain [0-9]+: is it started, with this --domain" ||
  fail "the error does not name plant as the one not seen: $(grep 'the run failed' "$WORK/launcher.out")"
grep "the run failed" "$WORK/launcher.out" | grep -q "only waiting for their peers: actuator, controller" ||
  fail "the error does not say the actuator and controller were only waiting: $(grep 'the run failed' "$WORK/launcher.out")"
jq -e '(.end_reason | contains("plant")) and .complete == false and .steps == 0' "$WORK/run/metrics.json" >/dev/null ||
  fail "metrics.json: $(jq -c '{end_reason, steps}' "$WORK/run/metrics.json")"
check_no_orphans "$WORK/run/metrics.json"
check_no_shm_leftovers
pass "missing plant: exit $EXIT_STATUS after $elapsed ms: $(jqr "$WORK/run/metrics.json" .end_reason)"
