#!/usr/bin/env bash
# A configuration mismatch across vendors: hil-run --external plant, and hil-plant-cyclone started
# with a scenario whose initial pitch differs (initial.theta_deg). The Cyclone plant refuses the run
# (exit 2, its log names the key) and its ERROR status, written by Cyclone, reaches the Fast DDS
# clock: hil-run fails naming the key too.
source "$HIL_SOURCE_DIR/tests/distributed/lib.sh"
derived_scenario "$WORK/theta.toml" "$SCENARIOS/example9-deadzone.toml" "[initial]" "theta_deg = 1.0"
lease_domain $$
domain=$DOMAIN
start launcher "$HIL_BIN/hil-run" "$SCENARIOS/example9-deadzone.toml" --out "$WORK/run" \
  --external plant --domain "$domain" --wait-timeout-s 20 --no-figures
launcher=$LAST_PID
wait_until 20 grep -q -- "the plant is external" "$WORK/launcher.out" ||
  fail "hil-run did not announce the external plant: $(tail -n 20 "$WORK/launcher.out")"
start plant "$HIL_BIN/hil-plant-cyclone" --scenario "$WORK/theta.toml" --domain "$domain" \
  --log-file "$WORK/plant.log"
plant=$LAST_PID
wait_exit "$plant" 30
[ "$EXIT_STATUS" -eq 2 ] || fail "hil-plant-cyclone exit $EXIT_STATUS, expected 2: $(tail -n 5 "$WORK/plant.out")"
grep -q "initial.theta_deg" "$WORK/plant.log" || fail "the plant's log does not name initial.theta_deg"
log "plant: $(grep -o 'refusing.*' "$WORK/plant.log" | head -n 1)"
wait_exit "$launcher" 40
[ "$EXIT_STATUS" -ne 0 ] && [ "$EXIT_STATUS" -ne 124 ] || fail "hil-run exit $EXIT_STATUS"
grep "the run failed" "$WORK/launcher.out" | grep -q "initial.theta_deg" ||
  fail "hil-run's error does not name initial.theta_deg: $(tail -n 20 "$WORK/launcher.out")"
log "hil-run: $(jqr "$WORK/run/metrics.json" .end_reason)"
check_no_orphans "$WORK/run/metrics.json"
check_no_shm_leftovers
pass "config mismatch: hil-plant-cyclone exit 2, hil-run exit $EXIT_STATUS, both name initial.theta_deg"
