#!/usr/bin/env bash
# A configuration mismatch: hil-run --external controller, and a hand-started hil-controller with a
# scenario that differs in controller.dsc.k1: the controller exits 2 naming the key, the run fails
# naming it.
source "$(dirname "$0")/lib.sh"
derived_scenario "$WORK/k1.toml" "$SCENARIOS/example9-deadzone.toml" "[controller.dsc]" "k1 = 3.0"
start launcher "$HIL_BIN/hil-run" "$SCENARIOS/example9-deadzone.toml" --out "$WORK/run" \
  --external controller --wait-timeout-s 20 --no-figures
launcher=$LAST_PID
wait_until 20 grep -q -- "hil-controller --scenario" "$WORK/launcher.out" ||
  fail "no command printed for the external controller"
domain=$(grep -o -- "hil-controller --scenario .*" "$WORK/launcher.out" | grep -o -- "--domain [0-9]*" | cut -d' ' -f2)
start controller "$HIL_BIN/hil-controller" --scenario "$WORK/k1.toml" --domain "$domain" \
  --log-file "$WORK/controller.log"
controller=$LAST_PID
wait_exit "$controller" 30
[ "$EXIT_STATUS" -eq 2 ] || fail "hil-controller exit $EXIT_STATUS, expected 2: $(tail -n 5 "$WORK/controller.out")"
grep -q "controller.dsc.k1" "$WORK/controller.log" || fail "the controller's log does not name controller.dsc.k1"
log "controller: $(grep -o 'refusing.*' "$WORK/controller.log" | head -n 1)"
wait_exit "$launcher" 30
[ "$EXIT_STATUS" -ne 0 ] && [ "$EXIT_STATUS" -ne 124 ] || fail "hil-run exit $EXIT_STATUS"
grep "the run failed" "$WORK/launcher.out" | grep -q "controller.dsc.k1" ||
  fail "hil-run's error does not name controller.dsc.k1: $(tail -n 20 "$WORK/launcher.out")"
log "hil-run: $(jqr "$WORK/run/metrics.json" .end_reason)"
check_no_orphans "$WORK/run/metrics.json"
check_no_shm_leftovers
pass "config mismatch: controller exit 2, hil-run exit $EXIT_STATUS, both name controller.dsc.k1"
