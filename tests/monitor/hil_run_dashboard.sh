#!/usr/bin/env bash
# hil-run --dashboard: the dashboard (hil-monitor serve) starts before the nodes, so its best-effort
# readers are matched first; three full-speed lockstep runs must still record every step
# (timeseries.csv byte-identical to hil-sim's: before the nodes counted only reliable readers, a
# monitor joining first made runs lose step 0). During each run the dashboard answers /api/status
# with the run's plant; at the end hil-run stops it (after its linger). A dashboard port in use stops
# hil-run before anything else is started (exit 1, naming the port).
# Nothing depends on the loop's speed: the controller is external (hil-run --external controller),
# so the clock cannot start the loop until the test starts it, which it does once the dashboard has
# listed the plant (waiting for the controller, it publishes its status); then the run goes at full
# speed.
source "$(dirname "$0")/../distributed/lib.sh"
source "$(dirname "$0")/lease.sh"
lease_domain 200 209
domain=$DOMAIN
short_scenario "$WORK/short.toml" 3
run_sim "$WORK/short.toml" "$WORK/sim"

status_json() {  # status_json URL: /api/status or nothing, within 2 s
  python3 -c 'import sys, urllib.request
print(urllib.request.urlopen(sys.argv[1] + "api/status", timeout=2).read().decode())' "$1" 2>/dev/null
}
dashboard_url() { sed -nE 's#.*dashboard: (http://127\.0\.0\.1:[0-9]+/) \(hil-monitor serve, pid [0-9]+\)$#\1#p' "$1" | head -1; }
dashboard_pid() { sed -nE 's#.*dashboard: http://.* \(hil-monitor serve, pid ([0-9]+)\)$#\1#p' "$1" | head -1; }
have_url() { [ -n "$(dashboard_url "$1")" ]; }
has_participant() { status_json "$1" | jq -e '[.participants[].name] | index("plant") != null' >/dev/null 2>&1; }
seen=""
for i in 1 2 3; do
  run="$WORK/run$i"
  start "run$i" "$HIL_BIN/hil-run" "$WORK/short.toml" --out "$run" --no-figures --quiet \
    --domain "$domain" --dashboard --dashboard-linger-s 0.5 --external controller --wait-timeout-s 60
  pid=$LAST_PID
  wait_until 30 have_url "$run/hil-run.log" ||
    fail "run $i: no dashboard address in hil-run.log: $(tail -n 5 "$run/hil-run.log" 2>&1)"
  url=$(dashboard_url "$run/hil-run.log")
  dash_pid=$(dashboard_pid "$run/hil-run.log")
  [[ $dash_pid =~ ^[0-9]+$ ]] || fail "run $i: no dashboard pid in hil-run.log: $(grep dashboard "$run/hil-run.log")"
  grep -qa 'hil-monitor' "/proc/$dash_pid/cmdline" 2>/dev/null ||
    fail "run $i: pid $dash_pid from hil-run.log is not a running hil-monitor"
  # The loop cannot start without the controller: the dashboard must list the plant meanwhile.
  wait_until 30 has_participant "$url" || fail "run $i: ${url}api/status never listed the plant: $(status_json "$url")"
  alive "$dash_pid" || fail "run $i: the dashboard (pid $dash_pid) is not running during the run"
  [ "$(rows "$run/timeseries.csv")" -eq 0 ] || fail "run $i: steps ran without the controller"
  # The command hil-run prints for the external controller.
  start "controller$i" "$HIL_BIN/hil-controller" --scenario "$run/scenario.toml" --domain "$domain" \
    --transport loopback
  controller=$LAST_PID
  grep -q "the controller is external: start it yourself" "$WORK/run$i.out" ||
    fail "run $i: hil-run did not print the external controller's command: $(cat "$WORK/run$i.out")"
  wait_exit "$pid" 90
  [ "$EXIT_STATUS" -eq 0 ] || fail "run $i: hil-run exit $EXIT_STATUS: $(tail -n 20 "$WORK/run$i.out")"
  wait_exit "$controller" 30
  [ "$EXIT_STATUS" -eq 0 ] || fail "run $i: the controller exit $EXIT_STATUS: $(tail -n 20 "$WORK/controller$i.out")"
  cmp -s "$WORK/sim/timeseries.csv" "$run/timeseries.csv" ||
    fail "run $i: timeseries.csv differs from hil-sim's ($(rows "$run/timeseries.csv") rows)"
  grep -q 'the dashboard stays up for 0.5 s' "$run/hil-run.log" ||
    fail "run $i: hil-run did not keep the dashboard for its linger: $(tail -n 5 "$run/hil-run.log")"
  alive "$dash_pid" && fail "run $i: the dashboard (pid $dash_pid) is still running after hil-run exited"
  seen="$seen $url"
done

# A port in use: a server of our own holds it.
start holder "$HIL_BIN/hil-monitor" --domain "$domain" serve --port 0 --duration-s 60
holder=$LAST_PID
holder_url() { grep -m1 -oE 'http://127\.0\.0\.1:[0-9]+/' "$WORK/holder.out"; }
wait_until 15 holder_url >/dev/null || fail "no URL from the port holder: $(cat "$WORK/holder.out")"
port=$(holder_url | sed -E 's#.*:([0-9]+)/$#\1#')
timeout 30 "$HIL_BIN/hil-run" "$WORK/short.toml" --out "$WORK/busy" --no-figures --quiet \
  --domain "$domain" --dashboard --dashboard-port "$port" >"$WORK/busy.out" 2>&1
status=$?
[ "$status" -eq 1 ] || fail "dashboard port $port in use: hil-run exit $status, expected 1: $(cat "$WORK/busy.out")"
grep -q "the dashboard did not start" "$WORK/busy.out" && grep -q "port $port is in use" "$WORK/busy.out" ||
  fail "dashboard port in use: message lacks the reason: $(cat "$WORK/busy.out")"
[ -e "$WORK/busy/clock.log" ] && fail "dashboard port in use: the clock was started anyway"
kill -TERM "$holder"
wait_exit "$holder" 10
check_no_shm_leftovers
pass "3 runs with --dashboard (started before the nodes), each held (the controller started by the test) until the dashboard listed the plant, then at full speed, equal hil-sim's; dashboards at$seen answered and were stopped after their linger; a port in use stops hil-run before it starts anything"
