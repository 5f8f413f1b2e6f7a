#!/usr/bin/env bash
# hil-rig-adapter-template, the template plant rig (tools/rig-adapter), against the testbench.
#   realtime: a 3 s Example 9 in real time, `hil-run --mode realtime --free-running plant --external
#     plant`, the adapter started by hand on the domain hil-run prints. hil-run exits 0 with a
#     complete run folder; the controller used the rig's latest state at (almost) every step; the
#     rig reported MODE_FREE_RUNNING; the loop tracks (RMS <= 10 deg); the adapter applies the
#     actuator's safe-state command and exits 0 by itself after the stop; nothing is left running,
#     nothing left in /dev/shm.
#   no_clock: the adapter alone on an empty domain with --config-timeout-s 1 exits 1, naming
#     hil/run/config and the domain.
#   lockstep: a lockstep run with --external plant: the adapter refuses it (exit 2, status ERROR
#     with the reason), and the run fails naming the refusal.
source "$(dirname "$0")/../distributed/lib.sh"
ADAPTER="$HIL_BIN/hil-rig-adapter-template"
[ -x "$ADAPTER" ] || fail "$ADAPTER not built"

# The --domain of the command hil-run prints for the external plant (it picks a free domain).
printed_domain() {
  wait_until 20 grep -q -- "hil-plant --scenario" "$WORK/launcher.out" ||
    fail "hil-run did not print the command for the external plant: $(cat "$WORK/launcher.out")"
  grep -o -- "hil-plant --scenario .*" "$WORK/launcher.out" | grep -o -- "--domain [0-9]*" | cut -d' ' -f2
}

case ${1:-} in
  realtime)
    short_scenario "$WORK/rt.toml" 3
    start launcher "$HIL_BIN/hil-run" "$WORK/rt.toml" --mode realtime --free-running plant \
      --external plant --out "$WORK/run" --no-figures --quiet
    launcher=$LAST_PID
    domain=$(printed_domain)
    [ -n "$domain" ] || fail "no --domain in the printed command: $(cat "$WORK/launcher.out")"
    start adapter "$ADAPTER" --domain "$domain"
    adapter=$LAST_PID
    wait_exit "$launcher" 60
    launcher_status=$EXIT_STATUS
    wait_exit "$adapter" 10  # it ends by itself on TICK_STOP (after at most ~0.5 s of acks)
    adapter_status=$EXIT_STATUS
    [ "$launcher_status" -eq 0 ] ||
      fail "hil-run exit $launcher_status: $(tail -n 20 "$WORK/launcher.out"); adapter: $(tail -n 10 "$WORK/adapter.out")"
    [ "$adapter_status" -eq 0 ] ||
      fail "the adapter exit $adapter_status, expected 0: $(tail -n 10 "$WORK/adapter.out")"
    m="$WORK/run/metrics.json"
    jq -e '.complete == true and .steps == 3000 and .clock_mode == "realtime" and
           .realtime.free_running == ["plant"] and .realtime.input_age_ns.controller.count >= 2900 and
           (.realtime.rig_missed_periods | has("plant")) and (.realtime.overruns | has("plant") | not) and
           .processes.plant.external == true' "$m" >/dev/null ||
      fail "metrics.json: complete $(jqr "$m" .complete), steps $(jqr "$m" .steps), realtime $(jq -c .realtime "$m"), plant $(jq -c .processes.plant "$m")"
    plant_pid=$(jqr "$m" .processes.plant.pid)
    [ "$plant_pid" = "$adapter" ] || fail "metrics.json names plant pid $plant_pid, the adapter was $adapter"
    rms=$(jqr "$m" .tracking_rms_deg)
    awk -v a="$rms" 'BEGIN{exit !(a <= 10.0)}' || fail "tracking RMS $rms deg: the loop does not track"
    grep -q "finished at period" "$WORK/adapter.out" ||
      fail "the adapter did not report its finish: $(tail -n 10 "$WORK/adapter.out")"
    # The actuator's last sample (status bit 16, its safe command) reached the rig and was applied.
    grep -q "the actuator's safe-state command" "$WORK/adapter.out" ||
      fail "the adapter did not apply the actuator's safe-state command: $(tail -n 5 "$WORK/adapter.out")"
    check_no_orphans "$m"
    alive "$adapter" && fail "the adapter is still running"
    check_no_shm_leftovers
    pass "template rig: hil-run exit 0, adapter exit 0; controller input age" \
      "count $(jqr "$m" .realtime.input_age_ns.controller.count)" \
      "p50 $(jqr "$m" .realtime.input_age_ns.controller.p50) ns p99 $(jqr "$m" .realtime.input_age_ns.controller.p99) ns;" \
      "rig missed periods $(jqr "$m" .realtime.rig_missed_periods.plant); tracking RMS $rms deg;" \
      "adapter: $(grep -o 'finished at period.*' "$WORK/adapter.out")"
    ;;
  no_clock)
    domain=$("$HIL_TEST_BIN/hil-shm-check" free-domain $$)
    t0=$(now_ns)
    start adapter "$ADAPTER" --domain "$domain" --config-timeout-s 1
    wait_exit "$LAST_PID" 15
    took=$(ms_since "$t0")
    [ "$EXIT_STATUS" -eq 1 ] || fail "exit $EXIT_STATUS, expected 1: $(tail -n 5 "$WORK/adapter.out")"
    grep -q "no run configuration on hil/run/config within 1 s on domain $domain" "$WORK/adapter.out" ||
      fail "the message does not name hil/run/config and domain $domain: $(tail -n 5 "$WORK/adapter.out")"
    [ "$took" -ge 1000 ] && [ "$took" -lt 10000 ] || fail "it took $took ms (timeout 1 s)"
    check_no_shm_leftovers
    pass "no clock: exit 1 after $took ms: $(grep -o 'no run configuration.*' "$WORK/adapter.out")"
    ;;
  lockstep)
    short_scenario "$WORK/short.toml" 3
    start launcher "$HIL_BIN/hil-run" "$WORK/short.toml" --external plant --out "$WORK/run" \
      --no-figures --quiet --wait-timeout-s 10
    launcher=$LAST_PID
    domain=$(printed_domain)
    [ -n "$domain" ] || fail "no --domain in the printed command"
    start adapter "$ADAPTER" --domain "$domain"
    wait_exit "$LAST_PID" 20
    [ "$EXIT_STATUS" -eq 2 ] || fail "the adapter exit $EXIT_STATUS, expected 2: $(tail -n 5 "$WORK/adapter.out")"
    grep -q "refusing run [0-9]*: it is in lockstep mode" "$WORK/adapter.out" ||
      fail "the adapter does not say why: $(tail -n 5 "$WORK/adapter.out")"
    wait_exit "$launcher" 40
    [ "$EXIT_STATUS" -eq 1 ] || fail "hil-run exit $EXIT_STATUS, expected 1: $(tail -n 10 "$WORK/launcher.out")"
    grep -q "plant reported an error: refusing run" "$WORK/launcher.out" ||
      fail "hil-run's error does not name the refusal: $(tail -n 10 "$WORK/launcher.out")"
    check_no_orphans "$WORK/run/metrics.json"
    check_no_shm_leftovers
    pass "lockstep run refused: adapter exit 2, hil-run exit 1: $(grep -o 'refusing run.*' "$WORK/adapter.out" | head -n 1)"
    ;;
  *) fail "unknown case '${1:-}' (realtime, no_clock, lockstep)" ;;
esac
