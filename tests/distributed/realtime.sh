#!/usr/bin/env bash
# Real-time mode (docs/realtime.md), a 3 s Example 9 at 1 kHz on the wall clock.
#   stall soft: the controller is stopped (SIGSTOP) for 300 ms from step 1000. Its steps are late, so
#     the clock charges a streak of consecutive overruns to it (logged); the run goes on, catches up,
#     and its time series is still byte-identical to hil-sim's (soft overruns never skip a step).
#   stall hard: the same with --overrun controller=hard:100: the run aborts naming the controller,
#     at or after step 1000 (100 consecutive overruns: the stall, not a scheduling hiccup).
#   rig NAME: NAME runs free (--free-running): the run completes, its consumers record the age of
#     the latest sample they used, the rig reports MODE_FREE_RUNNING, and the loop still tracks
#     (RMS <= 10 deg; latest-sample coupling is not bit-identical to lockstep).
source "$(dirname "$0")/lib.sh"
case_name=$1
arg=${2:-}
short_scenario "$WORK/rt.toml" 3
run_sim "$WORK/rt.toml" "$WORK/sim"
m="$WORK/run/metrics.json"

# The common checks of a real-time run folder: the clock ticked every step, jitter is measured.
check_realtime_metrics() {
  jq -e '.clock_mode == "realtime" and .realtime.tick_jitter_ns.count == 3000 and
         .realtime.tick_jitter_ns.max >= .realtime.tick_jitter_ns.p99 and
         .realtime.tick_jitter_ns.p99 >= .realtime.tick_jitter_ns.p50 and
         ([.realtime.tick_jitter_ns.histogram[]] | add) == 3000' "$m" >/dev/null ||
    fail "metrics.json realtime: $(jq -c .realtime "$m")"
}

run_ended_or_at_row() { exited "$1" || rows_at_least "$WORK/run/timeseries.csv" "$2"; }

stop_controller_for() {  # stop_controller_for MS LAUNCHER: SIGSTOP the controller at row 1000, SIGCONT after MS
  wait_until 30 run_ended_or_at_row "$2" 1000 ||
    fail "the run did not reach step 1000: $(tail -n 20 "$WORK/launcher.out")"
  exited "$2" && return 0  # a hard overrun ended it already (checked below)
  local pid
  pid=$(pgrep -f -- "hil-controller --scenario $WORK/run/scenario.toml")
  [ -n "$pid" ] || fail "no hil-controller process"
  kill -STOP "$pid"
  sleep "$(awk "BEGIN{print $1 / 1000}")"  # the fault itself: a 150 ms stall, not a wait
  kill -CONT "$pid"
}

case $case_name in
  stall)
    # The injected stall, and nothing else, must cause what is checked: a 300 ms SIGSTOP of the
    # controller from step 1000 is about 300 consecutive ticks the controller holds the chain. A
    # scheduling hiccup of the loaded machine makes a few consecutive overruns, not 100: the soft
    # case checks the clock's log of a streak of >= 100 charged to the controller that began at or
    # after step 1000; the hard case uses hard:100 and checks it aborted at or after step 1000.
    policy=$arg
    overrun=$([ "$policy" = soft ] && echo soft || echo hard:100)
    start launcher "$HIL_BIN/hil-run" "$WORK/rt.toml" --out "$WORK/run" --no-figures --quiet \
      --mode realtime --overrun "controller=$overrun"
    launcher=$LAST_PID
    stop_controller_for 300 "$launcher"
    wait_exit "$launcher" 60
    if [ "$policy" = soft ]; then
      [ "$EXIT_STATUS" -eq 0 ] || fail "hil-run exit $EXIT_STATUS: $(tail -n 20 "$WORK/launcher.out")"
      check_realtime_metrics
      cmp "$WORK/run/timeseries.csv" "$WORK/sim/timeseries.csv" ||
        fail "a soft-overrun real-time run differs from hil-sim"
      streak=$(grep -Eo "overrun streak: controller held the chain for [0-9]+ consecutive ticks \([0-9]+\.\.[0-9]+\)" \
        "$WORK/run/clock.log" | awk '{gsub(/[()]/, "", $NF); split($NF, t, "\\.\\."); if ($8 >= 100 && t[1] >= 1000) print}' | head -1)
      [ -n "$streak" ] ||
        fail "no streak of >= 100 controller overruns from step 1000 on: $(grep 'overrun streak' "$WORK/run/clock.log" | head -5)"
      jq -e '.realtime.overruns.controller >= 100 and .realtime.state_to_delta_ns.count > 1000 and
             .realtime.compute_ns.controller.count == 3000' "$m" >/dev/null ||
        fail "timing: $(jq -c .realtime "$m")"
      pass "soft: controller stopped 300 ms at step 1000: $streak; run identical to hil-sim;" \
        "total overruns $(jqr "$m" .realtime.overruns.total)"
    else
      [ "$EXIT_STATUS" -eq 1 ] || fail "hil-run exit $EXIT_STATUS, expected 1: $(tail -n 20 "$WORK/launcher.out")"
      said=$(grep -Eo "controller overran step [0-9]+ \(overrun policy hard:100, 100 consecutive overruns\)" "$WORK/launcher.out" | head -1)
      [ -n "$said" ] || fail "hil-run does not name the controller's hard:100 overrun: $(tail -n 20 "$WORK/launcher.out")"
      step=$(grep -Eo "[0-9]+" <<<"$said" | head -1)
      [ "$step" -ge 1000 ] || fail "aborted at step $step, before the stall at step 1000: natural jitter made 100 consecutive overruns"
      jq -e '.complete == false' "$m" >/dev/null || fail "metrics.json says complete"
      check_no_orphans "$m"
      pass "hard:100: the run aborted at step $step, after the 300 ms stall from step 1000: $said"
    fi
    ;;
  rig)
    rig=$arg
    start launcher "$HIL_BIN/hil-run" "$WORK/rt.toml" --out "$WORK/run" --no-figures --quiet \
      --mode realtime --free-running "$rig"
    launcher=$LAST_PID
    wait_exit "$launcher" 60
    [ "$EXIT_STATUS" -eq 0 ] || fail "hil-run exit $EXIT_STATUS: $(tail -n 20 "$WORK/launcher.out")"
    check_realtime_metrics
    case $rig in plant) consumer=controller ;; actuator) consumer=plant ;; controller) consumer=actuator ;; esac
    jq -e --arg c "$consumer" --arg r "$rig" '.realtime.input_age_ns[$c].count >= 2900 and
        (.realtime.rig_missed_periods | has($r)) and (.realtime.overruns | has($r) | not) and
        .realtime.free_running == [$r]' "$m" >/dev/null ||
      fail "metrics.json realtime: $(jq -c .realtime "$m")"
    rms=$(jqr "$m" .tracking_rms_deg)
    sim_rms=$(jqr "$WORK/sim/metrics.json" .tracking_rms_deg)
    # Latest-sample coupling changes the numbers (a free-running controller's runs measured 1.25 to
    # 5.2 deg against 1.23 in lockstep, docs/realtime.md): the bound only says the loop still tracks.
    awk -v a="$rms" 'BEGIN{exit !(a <= 10.0)}' ||
      fail "tracking RMS $rms deg with a free-running $rig (lockstep $sim_rms deg): the loop does not track"
    pass "free-running $rig: $consumer's input age p50 $(jqr "$m" ".realtime.input_age_ns.$consumer.p50") ns," \
      "p99 $(jqr "$m" ".realtime.input_age_ns.$consumer.p99") ns; tracking RMS $rms deg (lockstep $sim_rms)"
    ;;
  *) fail "unknown case $case_name" ;;
esac
