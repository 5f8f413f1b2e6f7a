#!/usr/bin/env bash
# The smallest participant kind, hil-actuator-passthrough (delta = u, written on the participant
# framework in 40 lines: docs/architecture.md "Adding a participant"), in place of hil-actuator:
# `hil-run --external actuator` plus the pass-through started here. Checks: the run completes,
# every process exits 0, timeseries.csv equals hil-sim's of the same scenario (Example 9 with an
# ideal actuator, [actuator] chain = []) byte for byte, and the pass-through sends the neutral
# safe state at the end.
source "$HIL_SOURCE_DIR/tests/distributed/lib.sh"

derived_scenario "$WORK/ideal.toml" "$SCENARIOS/example9-deadzone.toml" \
  "name = \"ideal-actuator\"" "[run]" "duration_s = 5.0" "eval_start_s = 1.0" "eval_end_s = 5.0" \
  "[actuator]" "chain = []"
run_sim "$WORK/ideal.toml" "$WORK/sim"
steps=$(rows "$WORK/sim/timeseries.csv")
[ "$steps" -gt 0 ] || fail "hil-sim wrote no rows"

lease_domain $$
domain=$DOMAIN
run="$WORK/run"
log "domain $domain, $steps steps"
start launcher "$HIL_BIN/hil-run" "$WORK/ideal.toml" --out "$run" --external actuator \
  --domain "$domain" --no-figures --quiet --wait-timeout-s 30
launcher=$LAST_PID
wait_until 30 grep -q -- "the actuator is external" "$WORK/launcher.out" ||
  fail "hil-run did not announce the external actuator: $(tail -n 20 "$WORK/launcher.out")"
start actuator "$HIL_BIN/hil-actuator-passthrough" --domain "$domain" --scenario "$run/scenario.toml" \
  --log-file "$WORK/passthrough.log"
actuator=$LAST_PID

wait_exit "$launcher" 120
[ "$EXIT_STATUS" -eq 0 ] || fail "hil-run exit $EXIT_STATUS: $(tail -n 30 "$WORK/launcher.out"; tail -n 20 "$WORK/actuator.out")"
wait_exit "$actuator" 15
[ "$EXIT_STATUS" -eq 0 ] || fail "hil-actuator-passthrough exit $EXIT_STATUS: $(tail -n 20 "$WORK/actuator.out")"
jq -e '.complete == true and .end_reason == "completed" and .processes.actuator.external == true' \
  "$run/metrics.json" >/dev/null || fail "metrics.json: $(jq -c '{complete, end_reason, actuator: .processes.actuator}' "$run/metrics.json")"
cmp "$WORK/sim/timeseries.csv" "$run/timeseries.csv" ||
  fail "timeseries.csv differs from hil-sim's ($(rows "$run/timeseries.csv") rows vs $steps)"
grep -q "safe state: delta 0 deg (neutral) sent as step $steps" "$WORK/passthrough.log" ||
  fail "no neutral safe state as step $steps: $(grep -i safe "$WORK/passthrough.log")"

check_no_orphans "$run/metrics.json"
check_no_shm_leftovers
pass "hil-actuator-passthrough in place of hil-actuator == hil-sim with chain = [] ($steps steps)"
