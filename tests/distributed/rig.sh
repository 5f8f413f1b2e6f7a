#!/usr/bin/env bash
# Rig mode a lab can trust (docs/rig-integration.md): each case is a defect found by starting the
# plant by hand as the stand-in for a rig, and each failed before its fix.
#   ready_late     a free-running plant whose READY comes 400 ms after its endpoints matched (fault
#                  hook HIL_FAULT_READY_DELAY_MS): the clock waits for it, and a late READY can no
#                  longer overwrite RUNNING (the rig froze for the whole run, ending "completed").
#   rig_dies       the free-running plant kills itself at 1.5 s (--mock-die-at-s): the run fails
#                  within a bounded time naming the plant; the actuator sends its safe state.
#   rig_freezes    the plant stops publishing at 1.5 s, heartbeat alive (--mock-freeze-at-s): the
#                  controller's silence watchdog fails the run naming the plant.
#   stale_soft     an 800 ms hiccup of the rig against a 300 ms limit: the run completes, the stale
#                  steps are counted and the summary warns.
#   stale_hard     the same hiccup, --stale controller=hard, no silence limit: the first stale step
#                  aborts the run naming the controller and the policy, after the hiccup began.
#   two_plants     two hand-started plants: refused (before tick 0, or as soon as the second one
#                  shows), naming both pids (and the first one's GUID prefix).
#   second_writer  a valid PlantState of the run from a second writer (hil-inject --now) into a
#                  paused lockstep run: it is not the run's plant, so the controller refuses the
#                  sample (foreign_writer) and the run completes identical to hil-sim.
#   late_external  --wait-timeout-s 20 and the external plant started after 11 s: the run
#                  completes (the actuator and controller gave up after their own 10 s before).
#   wrong_domain   the external plant on another domain: the failure names the domain to check and
#                  says the actuator and controller were only waiting for their peers.
#   safe_neutral   a free-running plant at the end of a completed run receives and holds the
#                  actuator's neutral safe command (safe_state.hold_last = false).
source "$(dirname "$0")/lib.sh"
case_name=$1
lease_domain $$
domain=$DOMAIN
out="$WORK/launcher.out"
m="$WORK/run/metrics.json"
short_scenario "$WORK/rt.toml" 3

realtime_run() {  # realtime_run [hil-run args]: a real-time run with an external free-running plant
  start launcher "$HIL_BIN/hil-run" "$WORK/rt.toml" --out "$WORK/run" --no-figures --domain "$domain" \
    --mode realtime --free-running plant --external plant "$@"
  launcher=$LAST_PID
}
plant_by_hand() {  # plant_by_hand NAME [hil-plant args]: the rig, started as a lab would
  local name=$1
  shift
  start "$name" "$HIL_BIN/hil-plant" --domain "$domain" --scenario "$WORK/rt.toml" "$@"
}
expect_failure_naming() {  # expect_failure_naming PATTERN: hil-run exit 1, the pattern in its output
  wait_exit "$launcher" 60
  [ "$EXIT_STATUS" -eq 1 ] || fail "hil-run exit $EXIT_STATUS, expected 1: $(tail -n 20 "$out")"
  grep -Eq "$1" "$out" || fail "hil-run's output does not say '$1': $(grep -E 'end |error' "$out" | head -5)"
  jq -e '.complete == false' "$m" >/dev/null || fail "metrics.json says complete"
}

case $case_name in
  ready_late)
    realtime_run
    HIL_FAULT_READY_DELAY_MS=400 plant_by_hand plant
    plant=$LAST_PID
    wait_exit "$launcher" 60
    [ "$EXIT_STATUS" -eq 0 ] || fail "hil-run exit $EXIT_STATUS: $(tail -n 20 "$out")"
    grep -q "fault hook HIL_FAULT_READY_DELAY_MS: READY 400 ms late" "$WORK/plant.out" ||
      fail "the fault hook did not act: $(tail -n 5 "$WORK/plant.out")"
    wait_exit "$plant" 30
    [ "$EXIT_STATUS" -eq 0 ] || fail "the plant exited $EXIT_STATUS"
    # A frozen rig publishes a handful of states and then nothing: gamma stays where it was. A
    # running one moves gamma at nearly every step (however loaded the machine, it publishes).
    distinct=$(tail -n +2 "$WORK/run/timeseries.csv" | cut -d, -f3 | sort -u | wc -l)
    [ "$distinct" -ge 300 ] || fail "gamma took $distinct distinct values in 3000 steps: the rig froze"
    stale=$(jqr "$m" .realtime.stale_inputs.controller.stale)
    pass "READY 400 ms late: the run waited for it; gamma took $distinct distinct values; $stale stale steps"
    ;;
  rig_dies)
    realtime_run
    plant_by_hand plant --mock-die-at-s 1.5
    expect_failure_naming "plant \(free-running rig\) lost: no heartbeat|no new hil/plant/state sample from the plant"
    rows=$(rows "$WORK/run/timeseries.csv")
    [ "$rows" -lt 3000 ] || fail "$rows rows: the run went on to the end"
    grep -q "safe state: delta 0 deg (neutral) sent as step" "$WORK/run/actuator.log" ||
      fail "the actuator sent no neutral safe state (the default): $(grep -i safe "$WORK/run/actuator.log")"
    check_no_orphans "$m"
    pass "rig killed at 1.5 s: $(grep -Eo 'failed: [^;]*' "$out" | head -1); $rows rows; safe state sent"
    ;;
  rig_freezes)
    realtime_run
    plant_by_hand plant --mock-freeze-at-s 1.5
    expect_failure_naming "controller reported an error: no new hil/plant/state sample from the plant for [0-9]+ ms"
    grep -q "mock rig: frozen from period" "$WORK/plant.out" || fail "the plant did not freeze"
    check_no_orphans "$m"
    pass "rig frozen at 1.5 s: $(grep -Eo 'no new hil/plant/state sample from the plant for [0-9]+ ms' "$out" | head -1)"
    ;;
  stale_soft)
    # An 800 ms hiccup of the rig (nothing published, heartbeat alive) against a 300-period (300 ms)
    # limit: about 500 stale steps. Natural delays do not make that: on this machine loaded by two
    # test suites at once the oldest state the controller used was 164 ms. The silence limit is
    # lifted (this case is about stale steps, rig_freezes about silence).
    derived_scenario "$WORK/rt2.toml" "$WORK/rt.toml" "[watchdog]" "state_max_age_periods = 300" "rig_silence_s = 3600"
    start launcher "$HIL_BIN/hil-run" "$WORK/rt2.toml" --out "$WORK/run" --no-figures --domain "$domain" \
      --mode realtime --free-running plant --external plant
    launcher=$LAST_PID
    start plant "$HIL_BIN/hil-plant" --domain "$domain" --scenario "$WORK/rt2.toml" \
      --mock-stall-at-s 1 --mock-stall-ms 800
    wait_exit "$launcher" 60
    [ "$EXIT_STATUS" -eq 0 ] || fail "hil-run exit $EXIT_STATUS: $(tail -n 20 "$out")"
    grep -q "mock rig: stalled from period" "$WORK/plant.out" || fail "the plant did not stall"
    stale=$(jqr "$m" .realtime.stale_inputs.controller.stale)
    jq -e '.realtime.stale_inputs.controller.stale >= 300 and
           .realtime.stale_inputs.controller.max_age_ns == 300000000' "$m" >/dev/null ||
      fail "stale inputs after an 800 ms stall with a 300 ms limit: $(jq -c .realtime.stale_inputs "$m")"
    grep -q "^WARNING: controller used a stale input at" "$out" || fail "no warning in the summary: $(tail -n 12 "$out")"
    grep -q "stale at controller" "$out" || fail "the summary's loop health has no stale line"
    jq -e '[.warnings[] | select(test("controller used a stale input"))] | length == 1' "$m" >/dev/null ||
      fail "metrics.json warnings: $(jq -c .warnings "$m")"
    pass "800 ms stall: completed with $stale stale steps (limit 300 ms), warned: $(grep '^WARNING: controller' "$out")"
    ;;
  stale_hard)
    # The same hiccup with --stale controller=hard: the first step on a sample older than 300 ms
    # aborts the run, after the stall began (rig time 1 s), never before.
    derived_scenario "$WORK/rt2.toml" "$WORK/rt.toml" "[watchdog]" "state_max_age_periods = 300" "rig_silence_s = 3600"
    start launcher "$HIL_BIN/hil-run" "$WORK/rt2.toml" --out "$WORK/run" --no-figures --domain "$domain" \
      --mode realtime --free-running plant --external plant --stale controller=hard
    launcher=$LAST_PID
    start plant "$HIL_BIN/hil-plant" --domain "$domain" --scenario "$WORK/rt2.toml" \
      --mock-stall-at-s 1 --mock-stall-ms 800
    expect_failure_naming "controller used a stale input at [0-9]+ step\(s\) \(older than 300000 us; stale policy hard\)"
    grep -q "mock rig: stalled from period" "$WORK/plant.out" || fail "the plant did not stall"
    rows=$(rows "$WORK/run/timeseries.csv")
    [ "$rows" -ge 1000 ] || fail "aborted at $rows rows: before the stall began (rig time 1 s)"
    pass "$(grep -Eo 'controller used a stale input at [0-9]+ step\(s\)[^;]*' "$out" | head -1), after $rows rows"
    ;;
  two_plants)
    start launcher "$HIL_BIN/hil-run" "$WORK/rt.toml" --out "$WORK/run" --no-figures --domain "$domain" \
      --external plant
    launcher=$LAST_PID
    plant_by_hand plant
    first=$LAST_PID
    plant_by_hand plant2
    second=$LAST_PID
    expect_failure_naming "two participants named plant in this run: pid [0-9]+ on [^ ]+ \(participant [0-9a-f.]+\) and pid [0-9]+ on"
    said=$(grep -Eo "two participants named plant in this run: pid [0-9]+ on [^ ]+ \(participant [0-9a-f.]+\) and pid [0-9]+" "$out" | head -1)
    for pid in "$first" "$second"; do
      grep -q "pid $pid " <<<"$said " || fail "'$said' does not name pid $pid"
    done
    # Both are started at once: the clock refuses as soon as it sees the second one's status,
    # usually before tick 0; if the second is slower than the run's start, the run is aborted
    # mid-way. Either way it never completes.
    pass "refused after $(rows "$WORK/run/timeseries.csv") steps: $said"
    ;;
  second_writer)
    short_scenario "$WORK/long.toml" 6
    run_sim "$WORK/long.toml" "$WORK/sim"
    start launcher "$HIL_BIN/hil-run" "$WORK/long.toml" --out "$WORK/run" --no-figures --domain "$domain" --rtf 2
    launcher=$LAST_PID
    wait_until 60 rows_at_least "$WORK/run/timeseries.csv" 500 || fail "no progress: $(tail -n 20 "$out")"
    kill -USR1 "$launcher"
    paused_logged() { grep -q "paused at step" "$WORK/run/clock.log"; }
    wait_until 10 paused_logged || fail "the clock did not pause"
    step=$(grep -o "paused at step [0-9]*" "$WORK/run/clock.log" | grep -o "[0-9]*$")
    # The controller waits for state step+1 (it has the plant's already): a second, valid one,
    # from a participant that is not the run's plant (hil-inject, participant "inject").
    start inject "$HIL_TEST_BIN/hil-inject" --domain "$domain" --now $((step + 1)) --timeout-s 20
    inject=$LAST_PID
    wait_exit "$inject" 30
    [ "$EXIT_STATUS" -eq 0 ] || fail "hil-inject exit $EXIT_STATUS: $(cat "$WORK/inject.out")"
    guid=$(sed -n 's/^writer //p' "$WORK/inject.out")
    # hil-inject waited for its sample's acknowledgement: the controller has it.
    refused() { grep -q "rejected hil/plant/state sample from writer $guid: not a writer of this run's plant" "$WORK/run/controller.log"; }
    wait_until 10 refused || fail "the controller did not refuse writer $guid: $(grep rejected "$WORK/run/controller.log" | head -3)"
    kill -USR2 "$launcher"
    wait_exit "$launcher" 60
    [ "$EXIT_STATUS" -eq 0 ] || fail "hil-run exit $EXIT_STATUS: $(tail -n 20 "$out")"
    cmp "$WORK/sim/timeseries.csv" "$WORK/run/timeseries.csv" || fail "the second writer's sample was used"
    jq -e '.processes.controller.rejected_by_reason.foreign_writer >= 1' "$m" >/dev/null ||
      fail "the controller's foreign_writer count: $(jq -c '.processes.controller' "$m")"
    pass "paused at step $step; the second writer $guid was never used: the run completed identical to hil-sim"
    ;;
  late_external)
    short_scenario "$WORK/short.toml" 2
    start launcher "$HIL_BIN/hil-run" "$WORK/short.toml" --out "$WORK/run" --no-figures --domain "$domain" \
      --external plant --wait-timeout-s 20
    launcher=$LAST_PID
    started_ns=$(now_ns)
    # The fault itself: the lab starts its rig 11 s late, past the nodes' old fixed 10 s.
    sleep 11
    alive "$launcher" || fail "hil-run gave up before 11 s: $(tail -n 20 "$out")"
    start plant "$HIL_BIN/hil-plant" --domain "$domain" --scenario "$WORK/short.toml"
    wait_exit "$launcher" 60
    [ "$EXIT_STATUS" -eq 0 ] || fail "hil-run exit $EXIT_STATUS with the plant started at 11 s of 20: $(tail -n 20 "$out")"
    grep -q "only waiting for their peers: actuator (waiting for" "$out" ||
      fail "the waiting line does not say the actuator only waits: $(grep 'waiting for' "$out" | head -2)"
    pass "plant started 11 s late within --wait-timeout-s 20: completed after $(ms_since "$started_ns") ms"
    ;;
  wrong_domain)
    start launcher "$HIL_BIN/hil-run" "$WORK/rt.toml" --out "$WORK/run" --no-figures --domain "$domain" \
      --external plant --wait-timeout-s 3
    launcher=$LAST_PID
    start plant "$HIL_BIN/hil-plant" --domain $((domain + 1)) --scenario "$WORK/rt.toml" --config-timeout-s 5
    plant=$LAST_PID
    expect_failure_naming "plant \(not seen on domain $domain: is it started, with this --domain"
    grep -Eq "only waiting for their peers: actuator, controller" "$out" ||
      fail "the failure does not say the actuator only waited for the plant: $(grep -E 'failed' "$out" | head -2)"
    wait_exit "$plant" 30
    [ "$EXIT_STATUS" -eq 1 ] || fail "the plant on the wrong domain exited $EXIT_STATUS"
    grep -q "no run configuration on hil/run/config within 5 s (is hil-clock running on domain $((domain + 1))?)" "$WORK/plant.out" ||
      fail "the plant's own error does not name its domain: $(tail -n 2 "$WORK/plant.out")"
    pass "$(grep -Eo 'plant \(not seen on domain [0-9]+: [^)]*\)' "$out" | head -1)"
    ;;
  safe_neutral)
    derived_scenario "$WORK/rt2.toml" "$WORK/rt.toml" "[safe_state]" "hold_last = false" "neutral_deg = 3.5"
    start launcher "$HIL_BIN/hil-run" "$WORK/rt2.toml" --out "$WORK/run" --no-figures --domain "$domain" \
      --mode realtime --free-running plant --external plant
    launcher=$LAST_PID
    start plant "$HIL_BIN/hil-plant" --domain "$domain" --scenario "$WORK/rt2.toml"
    plant=$LAST_PID
    wait_exit "$launcher" 60
    [ "$EXIT_STATUS" -eq 0 ] || fail "hil-run exit $EXIT_STATUS: $(tail -n 20 "$out")"
    wait_exit "$plant" 30
    grep -q "safe state: delta 3.5 deg (neutral) sent as step" "$WORK/run/actuator.log" ||
      fail "the actuator's log: $(grep -i safe "$WORK/run/actuator.log")"
    grep -q "actuator safe state: delta 3.5 deg" "$WORK/plant.out" ||
      fail "the free-running plant did not receive the safe state: $(tail -n 5 "$WORK/plant.out")"
    jq -e '.processes.recorder.rejected_samples == 0 and .processes.plant.rejected_samples == 0' "$m" >/dev/null ||
      fail "the safe sample was counted as rejected: $(jq -c '.processes | map_values(.rejected_samples)' "$m")"
    pass "the plant rig received the neutral safe state (3.5 deg) at the end; nothing counted as rejected"
    ;;
  *)
    fail "unknown case $case_name"
    ;;
esac
