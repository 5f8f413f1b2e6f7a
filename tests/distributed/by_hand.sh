#!/usr/bin/env bash
# The four processes started by hand, without the launcher, on a fresh domain: hil-clock (required:
# plant, actuator, controller), hil-plant, hil-actuator, hil-controller; all exit 0. Then hil-run
# --external plant with a hand-started hil-plant (adopting the run's configuration): exit 0 and the
# same time series as hil-sim.
source "$(dirname "$0")/lib.sh"
short_scenario "$WORK/short.toml" 3
run_sim "$WORK/short.toml" "$WORK/sim"

# 1. By hand.
lease_domain $$
domain=$DOMAIN
mkdir -p "$WORK/hand"
common=(--domain "$domain" --log-level info)
start plant "$HIL_BIN/hil-plant" "${common[@]}" --log-file "$WORK/hand/plant.log"
plant=$LAST_PID
start actuator "$HIL_BIN/hil-actuator" "${common[@]}" --log-file "$WORK/hand/actuator.log"
actuator=$LAST_PID
start controller "$HIL_BIN/hil-controller" "${common[@]}" --scenario "$WORK/short.toml" \
  --log-file "$WORK/hand/controller.log"
controller=$LAST_PID
t0=$(now_ns)
start clock "$HIL_BIN/hil-clock" --scenario "$WORK/short.toml" "${common[@]}" \
  --required plant,actuator,controller --log-file "$WORK/hand/clock.log"
clock=$LAST_PID
wait_exit "$clock" 60
[ "$EXIT_STATUS" -eq 0 ] || fail "hil-clock exit $EXIT_STATUS: $(tail -n 5 "$WORK/clock.out")"
log "by hand: clock done in $(ms_since "$t0") ms: $(grep -o 'run complete.*' "$WORK/hand/clock.log")"
for name in plant actuator controller; do
  wait_exit "${!name}" 10
  [ "$EXIT_STATUS" -eq 0 ] || fail "hil-$name exit $EXIT_STATUS: $(tail -n 5 "$WORK/$name.out")"
done

# 2. hil-run --external plant, the plant started by hand when the launcher says so.
start launcher "$HIL_BIN/hil-run" "$WORK/short.toml" --out "$WORK/ext" --external plant \
  --no-figures --quiet --wait-timeout-s 20
launcher=$LAST_PID
wait_until 20 grep -q -- "hil-plant --scenario" "$WORK/launcher.out" ||
  fail "hil-run did not print the command for the external plant: $(cat "$WORK/launcher.out")"
grep -A1 "is external" "$WORK/launcher.out" >&2
ext_domain=$(grep -o -- "hil-plant --scenario .*" "$WORK/launcher.out" | grep -o -- "--domain [0-9]*" | cut -d' ' -f2)
[ -n "$ext_domain" ] || fail "no --domain in the printed command"
start ext_plant "$HIL_BIN/hil-plant" --domain "$ext_domain" --log-file "$WORK/ext_plant.log"
ext_plant=$LAST_PID
wait_exit "$launcher" 90
[ "$EXIT_STATUS" -eq 0 ] || fail "hil-run --external plant: exit $EXIT_STATUS: $(tail -n 30 "$WORK/launcher.out")"
wait_exit "$ext_plant" 10
[ "$EXIT_STATUS" -eq 0 ] || fail "hand-started hil-plant exit $EXIT_STATUS"
jq -e '.processes.plant.external == true and .processes.plant.pid > 0 and .complete == true' \
  "$WORK/ext/metrics.json" >/dev/null || fail "metrics.json: $(jq -c .processes.plant "$WORK/ext/metrics.json")"
cmp "$WORK/sim/timeseries.csv" "$WORK/ext/timeseries.csv" || fail "--external plant: time series differs from hil-sim's"
check_no_orphans "$WORK/ext/metrics.json"
check_no_shm_leftovers
pass "four processes by hand; hil-run --external plant with a hand-started plant"
