#!/usr/bin/env bash
# The plant on Cyclone DDS in a Fast DDS run: `hil-run --external plant` (clock, actuator,
# controller and the recorder on Fast DDS 2.9) plus hil-plant-cyclone (Cyclone DDS 0.10, C API)
# started here. Checks:
#   1. the run completes, every process exits 0, and timeseries.csv equals hil-sim's byte for byte;
#   2. hil-plant-cyclone and hil-cyclone-echo bind UDP sockets on 127.0.0.1 only (ss -uapn);
#   3. another vendor reads the project's topics: hil-cyclone-echo (Cyclone) decodes every
#      participant's status (names, pids, states, increasing heartbeats) and the controller's
#      diagnostics (steps strictly increasing, and sampled u_rad / gamma_d_rad equal to the
#      recorded time series as text).
#   plant_equals_sim.sh [SCENARIO]   (default: Example 9)
source "$HIL_SOURCE_DIR/tests/distributed/lib.sh"
scenario=${1:-$SCENARIOS/example9-deadzone.toml}

run_sim "$scenario" "$WORK/sim"
steps=$(rows "$WORK/sim/timeseries.csv")
[ "$steps" -gt 0 ] || fail "hil-sim wrote no rows"

lease_domain $$
domain=$DOMAIN
run="$WORK/run"
log "domain $domain, $steps steps"

start echo "$HIL_BIN/hil-cyclone-echo" --domain "$domain" --status-out "$WORK/echo-status.csv" \
  --diagnostics-out "$WORK/echo-diagnostics.csv" --every 997 --summary "$WORK/echo.json" \
  --timeout-s 200
echo_pid=$LAST_PID
t0=$(now_ns)
start launcher "$HIL_BIN/hil-run" "$scenario" --out "$run" --external plant --domain "$domain" \
  --no-figures --quiet --wait-timeout-s 30
launcher=$LAST_PID
wait_until 30 grep -q -- "the plant is external" "$WORK/launcher.out" ||
  fail "hil-run did not announce the external plant: $(tail -n 20 "$WORK/launcher.out")"
start plant "$HIL_BIN/hil-plant-cyclone" --domain "$domain" --scenario "$run/scenario.toml" \
  --log-file "$run/plant.log"
plant=$LAST_PID

# 2. Sockets, once the plant is READY (every endpoint exists and matched).
wait_until 30 grep -q "\] ready" "$run/plant.log" ||
  fail "hil-plant-cyclone did not get READY: $(tail -n 20 "$WORK/plant.out")"
ss -uapn >"$WORK/ss.txt"
for pid in "$plant" "$echo_pid"; do
  grep -q "pid=$pid," "$WORK/ss.txt" || fail "no UDP socket of pid $pid in ss -uapn: $(cat "$WORK/ss.txt")"
done
bad=$(grep -E "pid=($plant|$echo_pid)," "$WORK/ss.txt" | awk '{print $4}' | grep -v '^127\.0\.0\.1:' || true)
[ -z "$bad" ] || fail "a Cyclone socket is not on 127.0.0.1: $bad ($(cat "$WORK/ss.txt"))"
log "Cyclone sockets: $(grep -E "pid=($plant|$echo_pid)," "$WORK/ss.txt" | awk '{print $4}' | tr '\n' ' ')"

# 1. The run.
wait_exit "$launcher" 200
launcher_status=$EXIT_STATUS
log "hil-run --external plant: exit $launcher_status in $(ms_since "$t0") ms," \
  "$(jqr "$run/metrics.json" .steps_per_s 2>/dev/null) steps/s"
[ "$launcher_status" -eq 0 ] || fail "hil-run exit $launcher_status: $(tail -n 30 "$WORK/launcher.out"; tail -n 20 "$WORK/plant.out")"
wait_exit "$plant" 15
[ "$EXIT_STATUS" -eq 0 ] || fail "hil-plant-cyclone exit $EXIT_STATUS: $(tail -n 20 "$WORK/plant.out")"
wait_exit "$echo_pid" 15
[ "$EXIT_STATUS" -eq 0 ] || fail "hil-cyclone-echo exit $EXIT_STATUS: $(tail -n 20 "$WORK/echo.out")"

jq -e '.complete == true and .end_reason == "completed" and .processes.plant.external == true' \
  "$run/metrics.json" >/dev/null || fail "metrics.json: $(jq -c '{complete, end_reason, plant: .processes.plant}' "$run/metrics.json")"
jq -e '[.processes | to_entries[] | select(.value.external == false) | .value.exit_status] | all(. == 0)' \
  "$run/metrics.json" >/dev/null || fail "a process did not exit 0: $(jq -c '.processes' "$run/metrics.json")"
cmp "$WORK/sim/scenario.toml" "$run/scenario.toml" || fail "scenario.toml differs from hil-sim's"
cmp "$WORK/sim/timeseries.csv" "$run/timeseries.csv" ||
  fail "timeseries.csv differs from hil-sim's ($(rows "$run/timeseries.csv") rows vs $steps)"
# The run id from the plant's log (jq 1.6 would round a 64-bit id read as a number).
run_id=$(grep -o "run [0-9]*: scenario" "$run/plant.log" | head -n 1 | cut -d' ' -f2 | tr -d :)
[ -n "$run_id" ] || fail "plant.log does not name its run: $(head -n 5 "$run/plant.log")"
grep -q "\"run_id\": $run_id\b" "$run/metrics.json" || fail "metrics.json is not run $run_id"
grep -q "exit 0" "$run/plant.log" || fail "plant.log: no 'exit 0'"

# 3. What the Cyclone reader decoded.
summary="$WORK/echo.json"
jq -e '.end_reason == "clock FINISHED"' "$summary" >/dev/null || fail "echo: $(jq -c .end_reason "$summary")"
for who in clock plant actuator controller recorder; do
  jq -e --arg w "$who" --arg run "$run_id" '.participants[$w] |
      .samples >= 3 and .heartbeat_increasing and .last_step_nondecreasing and
      (.run_ids | index($run) != null) and (.states | index("RUNNING") != null) and
      (.states | index("FINISHED") != null or $w == "recorder")' "$summary" >/dev/null ||
    fail "echo: status of $who: $(jq -c --arg w "$who" '.participants[$w]' "$summary")"
done
for who in clock actuator controller; do
  pid=$(jqr "$run/metrics.json" ".processes.$who.pid")
  [ "$(jq -r --arg w "$who" '.participants[$w].pid' "$summary")" = "$pid" ] ||
    fail "echo: $who pid $(jq -r --arg w "$who" '.participants[$w].pid' "$summary"), metrics.json $pid"
done
[ "$(jq -r '.participants.plant.pid' "$summary")" = "$plant" ] || fail "echo: plant pid $(jq -r .participants.plant.pid "$summary"), started $plant"
jq -e --argjson last $((steps - 1)) '.participants.plant.max_last_step == $last' "$summary" >/dev/null ||
  fail "echo: plant last_step $(jq .participants.plant.max_last_step "$summary"), expected $((steps - 1))"
jq -e --arg run "$run_id" --argjson last $((steps - 1)) --argjson half $((steps / 2)) '.diagnostics |
    .samples >= $half and .strictly_increasing and .one_run and .finite and .run_id == $run and
    .last_step == $last' "$summary" >/dev/null || fail "echo: diagnostics $(jq -c .diagnostics "$summary")"
# Sampled diagnostics rows against the recorded time series, as text (step, u_rad col 8, gamma_d_rad col 3).
read -r matched differing < <(awk -F, 'NR == FNR { if (FNR > 1) { u[$1] = $2; g[$1] = $3 } next }
    FNR > 1 && ($1 in u) { n++; if (u[$1] != $8 || g[$1] != $3) { bad++;
      print "step " $1 ": echo u " u[$1] " gamma_d " g[$1] ", csv u " $8 " gamma_d " $3 > "/dev/stderr" } }
    END { print n + 0, bad + 0 }' "$WORK/echo-diagnostics.csv" "$run/timeseries.csv")
[ "$matched" -ge 5 ] || fail "echo: only $matched sampled diagnostics rows ($(wc -l <"$WORK/echo-diagnostics.csv") lines)"
[ "$differing" -eq 0 ] || fail "echo: $differing of $matched sampled diagnostics rows differ from timeseries.csv"
log "echo: $(jq -c '{status: (.participants | map_values(.samples)), diagnostics: .diagnostics.samples}' "$summary"), $matched rows equal"

check_no_orphans "$run/metrics.json"
check_no_shm_leftovers
pass "$(basename "$scenario"): hil-plant-cyclone in a Fast DDS run == hil-sim; Cyclone reads status and diagnostics"
