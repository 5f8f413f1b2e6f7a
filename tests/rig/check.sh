#!/usr/bin/env bash
# hil-rig-check (tools/rig-check, docs/rig-check.md) against known participants. Each case runs the
# checker on a participant whose conformance is known and asserts the result of every item from
# its JSON report, not only the exit status. Real processes over real Fast DDS; the script re-runs
# itself inside a private network namespace (tests/distributed/lib.sh); every wait is bounded.
#   template_realtime  the template rig adapter (hil-rig-adapter-template), real time, free-running:
#                      exit 0, items 1-10 PASS (item 8, the actuator frozen for 200 ms, included;
#                      SKIP only for the two load-related reasons it gives).
#   plant_lockstep     hil-plant in the barrier, lockstep: exit 0; 1-5, 7, 9, 10 PASS; 6 and 8 SKIP
#                      (no periods of its own, not a free-running plant).
#   plant_realtime     hil-plant --free-running (a simulated rig), real time: exit 0, 1-10 PASS.
#   plant_frozen       hil-plant --free-running --mock-freeze-at-s 1, heartbeat alive, no state from
#                      1 s on: exit 1; the report fails item 6 (rate: the consumers' silence watchdog
#                      failed the run, naming the plant) and 10 (run); 1-5 (what it did do) PASS.
#   by_hand            no command: the checker prints the domain, the test starts hil-controller on
#                      it by hand: exit 0, 1-5, 7, 10 PASS, 6, 8, 9 SKIP; its exit seen by pid.
#   bad_usage          an unknown role, --free-running without --mode realtime, nothing after --, a
#                      command that does not exist: exit 2 with a message each, nothing started.
source "$(dirname "$0")/../distributed/lib.sh"
CHECK="$HIL_BIN/hil-rig-check"
[ -x "$CHECK" ] || fail "$CHECK not built"
report="$WORK/report.json"

result_of() { jq -r --arg k "$1" '.items[] | select(.key == $k) | .result' "$report"; }
reason_of() { jq -r --arg k "$1" '.items[] | select(.key == $k) | .reason' "$report"; }
# expect RESULT KEY...: each item has that result (the report's reason otherwise).
expect() {
  local want=$1 key got
  shift
  for key in "$@"; do
    got=$(result_of "$key")
    [ "$got" = "$want" ] || fail "item $key: $got, expected $want: $(reason_of "$key")"
  done
}
# expect_reason KEY REGEX: the item's reason says it.
expect_reason() {
  reason_of "$1" | grep -Eq -- "$2" || fail "item $1 does not say '$2': $(reason_of "$1")"
}
# check ARGS...: runs the checker (bounded), sets STATUS; its report is $report.
check() {
  start checker "$CHECK" "$@"
  wait_exit "$LAST_PID" 100
  STATUS=$EXIT_STATUS
  [ "$STATUS" -ne 124 ] || fail "hil-rig-check did not exit within 100 s: $(tail -n 20 "$WORK/checker.out")"
}
# Nothing of the run is left: no process naming the work folder, no Fast DDS file in /dev/shm.
check_clean() {
  local left
  left=$(pgrep -f "$WORK/" | grep -v "^$$\$" || true)
  [ -z "$left" ] || fail "processes left: $(for p in $left; do tr '\0' ' ' </proc/$p/cmdline; echo; done)"
  check_no_shm_leftovers
}
# The stale-input item of a free-running plant: PASS; SKIP only if this observer lost the rig's
# samples during the freeze, or the loop was too far behind the clock (machine load) for a freeze.
expect_stale_input() {
  case $(result_of stale_input) in
    PASS) expect_reason stale_input "stopped for [0-9.]+ ms \\(-?[0-9]+ periods behind the clock then\\): [1-9][0-9]* new steps published during it" ;;
    SKIP) expect_reason stale_input "not judged, this observer lost|the loop never kept up with the clock" ;;
    *) fail "item stale_input: $(result_of stale_input): $(reason_of stale_input)" ;;
  esac
}
summary() { jq -r '.items[] | "\(.number) \(.key) \(.result)"' "$report" | tr '\n' ';'; }

case ${1:-} in
  template_realtime)
    check plant --mode realtime --free-running --out "$WORK/check" --json "$report" -- \
      "$HIL_BIN/hil-rig-adapter-template"
    [ "$STATUS" -eq 0 ] || fail "exit $STATUS, expected 0: $(cat "$WORK/checker.out")"
    jq -e '.verdict == "PASS" and .role == "plant" and .free_running == true and
           (.items | length) == 10' "$report" >/dev/null || fail "report: $(jq -c . "$report")"
    expect PASS discovery heartbeat qos stamps ranges rate stop safe_state run
    expect_stale_input
    expect_reason discovery "^plant pid [0-9]+ on host .* \(a process of the command it started\)"
    expect_reason heartbeat "MODE_FREE_RUNNING"
    expect_reason stamps "steps strictly increasing"
    expect_reason stop "^FINISHED .*exit 0"
    expect_reason safe_state "safe-state sample \(status 16\) was published"
    grep -q "^verdict: PASS" "$WORK/checker.out" || fail "no verdict line: $(tail -n 3 "$WORK/checker.out")"
    check_clean
    pass "template adapter: $(summary) rate: $(reason_of rate | cut -d: -f1)"
    ;;
  plant_lockstep)
    check plant --out "$WORK/check" --json "$report" -- "$HIL_BIN/hil-plant"
    [ "$STATUS" -eq 0 ] || fail "exit $STATUS, expected 0: $(cat "$WORK/checker.out")"
    expect PASS discovery heartbeat qos stamps ranges stop safe_state run
    expect SKIP rate stale_input
    expect_reason heartbeat "MODE_LOCKSTEP"
    expect_reason stamps "hil/plant/state: [0-9]+ of 3000 steps seen, each once, in order"
    expect_reason stamps "consumers' rejected_samples: controller 0, recorder 0"
    check_clean
    pass "hil-plant in lockstep: $(summary)"
    ;;
  plant_realtime)
    check plant --mode realtime --free-running --out "$WORK/check" --json "$report" -- \
      "$HIL_BIN/hil-plant"
    [ "$STATUS" -eq 0 ] || fail "exit $STATUS, expected 0: $(cat "$WORK/checker.out")"
    expect PASS discovery heartbeat qos stamps ranges rate stop safe_state run
    expect_stale_input
    expect_reason heartbeat "MODE_FREE_RUNNING"
    check_clean
    pass "hil-plant free-running: $(summary) stale input: $(reason_of stale_input | cut -c1-120)"
    ;;
  plant_frozen)
    check plant --mode realtime --free-running --out "$WORK/check" --json "$report" -- \
      "$HIL_BIN/hil-plant" --mock-freeze-at-s 1
    [ "$STATUS" -eq 1 ] || fail "exit $STATUS, expected 1: $(cat "$WORK/checker.out")"
    grep -q "mock rig: frozen from period" "$WORK/check/participant.out" ||
      fail "the plant did not freeze: $(tail -n 5 "$WORK/check/participant.out")"
    jq -e '.verdict == "FAIL" and (.failed | index("rate")) != null and
           (.failed | index("run")) != null' "$report" >/dev/null ||
      fail "the report does not fail rate and run: $(jq -c .failed "$report")"
    expect FAIL rate run
    expect PASS discovery heartbeat qos stamps ranges
    expect_reason rate "no new hil/plant/state sample from the plant for [0-9]+ ms"
    expect_reason run "^the run failed: "
    grep -Eq "^verdict: FAIL .*failed: .*rate" "$WORK/checker.out" ||
      fail "the verdict line does not name rate: $(grep verdict "$WORK/checker.out")"
    check_clean
    pass "frozen rig: $(grep '^verdict' "$WORK/checker.out"); rate: $(reason_of rate | cut -c1-160)"
    ;;
  by_hand)
    start checker "$CHECK" controller --out "$WORK/check" --json "$report" --wait-timeout-s 20
    checker=$LAST_PID
    said() { grep -q "start the controller under test on domain [0-9]*" "$WORK/checker.out"; }
    wait_until 20 said || fail "the checker did not print the domain: $(cat "$WORK/checker.out")"
    domain=$(grep -o "under test on domain [0-9]*" "$WORK/checker.out" | grep -o "[0-9]*$")
    start controller "$HIL_BIN/hil-controller" --domain "$domain"
    controller=$LAST_PID
    wait_exit "$checker" 100
    [ "$EXIT_STATUS" -eq 0 ] || fail "exit $EXIT_STATUS, expected 0: $(cat "$WORK/checker.out")"
    wait_exit "$controller" 10
    [ "$EXIT_STATUS" -eq 0 ] || fail "the controller exit $EXIT_STATUS"
    expect PASS discovery heartbeat qos stamps ranges stop run
    expect SKIP rate stale_input safe_state
    expect_reason discovery "^controller pid $controller on host .* \(alive on this host\)"
    expect_reason stamps "hil/actuator/command: [0-9]+ of 3000 steps seen, each once, in order"
    jq -e '.command == null' "$report" >/dev/null || fail "the report names a command"
    check_clean
    pass "controller started by hand on domain $domain: $(summary)"
    ;;
  bad_usage)
    usage() {  # usage PATTERN ARGS...: exit 2 with PATTERN in the output
      local pattern=$1
      shift
      start usage "$CHECK" "$@"
      wait_exit "$LAST_PID" 10
      [ "$EXIT_STATUS" -eq 2 ] || fail "hil-rig-check $*: exit $EXIT_STATUS, expected 2: $(cat "$WORK/usage.out")"
      grep -Eq -- "$pattern" "$WORK/usage.out" ||
        fail "hil-rig-check $*: the message does not say '$pattern': $(cat "$WORK/usage.out")"
    }
    usage "unknown role 'pilot': the role is plant, actuator or controller" pilot --out "$WORK/c1"
    usage "--free-running needs --mode realtime" plant --free-running --out "$WORK/c2"
    usage "nothing after '--'" plant --out "$WORK/c3" --
    usage "'no-such-rig-command': not found or not executable \(looked in PATH\)" plant \
      --out "$WORK/c4" -- no-such-rig-command
    usage "role is required" --out "$WORK/c5"
    for c in c1 c2 c3 c4 c5; do [ ! -e "$WORK/$c" ] || fail "$c: an output folder was made"; done
    check_clean
    pass "bad usage: exit 2 with a message, nothing started ($(head -n 1 "$WORK/usage.out"))"
    ;;
  *) fail "unknown case '${1:-}' (template_realtime, plant_lockstep, plant_realtime, plant_frozen, by_hand, bad_usage)" ;;
esac
