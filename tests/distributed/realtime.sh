#!/usr/bin/env bash
# Real-time mode (docs/realtime.md), a 3 s Example 9 at 1 kHz on the wall clock.
#   stall soft: the controller is stopped (SIGSTOP) for 150 ms in mid-run. Its steps are late, so the
#     clock charges overruns to it; the run goes on, catches up, and its time series is still
#     byte-identical to hil-sim's (soft overruns delay the chain, they never skip a step).
#   stall hard: the same with --overrun controller=hard: the run aborts naming the controller (at the
#     stall, or before it if the controller overran on its own: on two loaded cores it may).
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
    policy=$arg
    start launcher "$HIL_BIN/hil-run" "$WORK/rt.toml" --out "$WORK/run" --no-figures --quiet \
      --mode realtime --overrun "controller=$policy"
    launcher=$LAST_PID
    stop_controller_for 150 "$launcher"
    wait_exit "$launcher" 60
    if [ "$policy" = soft ]; then
      [ "$EXIT_STATUS" -eq 0 ] || fail "hil-run exit $EXIT_STATUS: $(tail -n 20 "$WORK/launcher.out")"
      check_realtime_metrics
      cmp "$WORK/run/timeseries.csv" "$WORK/sim/timeseries.csv" ||
        fail "a soft-overrun real-time run differs from hil-sim"
      overruns=$(jqr "$m" .realtime.overruns.controller)
      # 150 ms stalled at 1 ms per step: about 150 late ticks charged to the controller.
      [ "$overruns" -ge 100 ] || fail "controller overruns $overruns, expected >= 100 after a 150 ms stall"
      jq -e '.realtime.state_to_delta_ns.count > 1000 and .realtime.compute_ns.controller.count == 3000' \
        "$m" >/dev/null || fail "timing: $(jq -c .realtime "$m")"
      grep -q "overrun: controller had not finished step" "$WORK/run/clock.log" ||
        fail "the clock did not log the controller's overrun"
      pass "soft: controller stalled 150 ms, $overruns overruns charged to it, run identical to hil-sim;" \
        "tick jitter p99 $(jqr "$m" .realtime.tick_jitter_ns.p99) ns, total overruns $(jqr "$m" .realtime.overruns.total)"
    else
      [ "$EXIT_STATUS" -eq 1 ] || fail "hil-run exit $EXIT_STATUS, expected 1"
      grep -q "controller overran step [0-9]* (overrun policy hard)" "$WORK/launcher.out" ||
        fail "hil-run does not name the controller's hard overrun: $(tail -n 20 "$WORK/launcher.out")"
      jq -e '.complete == false' "$m" >/dev/null || fail "metrics.json says complete"
      check_no_orphans "$m"
      pass "hard: the run aborted: $(grep -o 'controller overran step [0-9]* (overrun policy hard)' "$WORK/launcher.out" | head -1)"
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
