#!/usr/bin/env bash
# hil-run --dashboard: the dashboard (hil-monitor serve) starts before the nodes, so its best-effort
# readers are matched first; three full-speed lockstep runs must still record every step
# (timeseries.csv byte-identical to hil-sim's: before the nodes counted only reliable readers, a
# monitor joining first made runs lose step 0). During each run the dashboard answers /api/status
# with the run's participants; at the end hil-run stops it. A dashboard port in use stops hil-run
# before anything else is started (exit 1, naming the port).
source "$(dirname "$0")/../distributed/lib.sh"
domain=$(( 200 + RANDOM % 10 ))
short_scenario "$WORK/short.toml" 3
run_sim "$WORK/short.toml" "$WORK/sim"

status_json() {  # status_json URL: /api/status or nothing, within 2 s
  python3 -c 'import sys, urllib.request
print(urllib.request.urlopen(sys.argv[1] + "api/status", timeout=2).read().decode())' "$1" 2>/dev/null
}
dashboard_url() { sed -nE 's#.*dashboard: (http://127\.0\.0\.1:[0-9]+/) \(hil-monitor serve, pid [0-9]+\)$#\1#p' "$1" | head -1; }
have_url() { [ -n "$(dashboard_url "$1")" ]; }
has_participant() { status_json "$1" | jq -e '[.participants[].name] | index("plant") != null' >/dev/null 2>&1; }

seen=""
for i in 1 2 3; do
  start "run$i" "$HIL_BIN/hil-run" "$WORK/short.toml" --out "$WORK/run$i" --no-figures --quiet \
    --domain "$domain" --dashboard --dashboard-linger-s 0.5
  pid=$LAST_PID
  wait_until 20 have_url "$WORK/run$i/hil-run.log" ||
    fail "run $i: no dashboard address in hil-run.log: $(tail -n 5 "$WORK/run$i/hil-run.log" 2>&1)"
  url=$(dashboard_url "$WORK/run$i/hil-run.log")
  dash_pid=$(sed -nE 's#.*dashboard: .* \(hil-monitor serve, pid ([0-9]+)\)$#\1#p' "$WORK/run$i/hil-run.log" | head -1)
  # The status shows the run's plant (while the run lasts, or the linger after it).
  wait_until 15 has_participant "$url" || fail "run $i: $url/api/status never listed the plant: $(status_json "$url")"
  wait_exit "$pid" 60
  [ "$EXIT_STATUS" -eq 0 ] || fail "run $i: hil-run exit $EXIT_STATUS: $(tail -n 20 "$WORK/run$i.out")"
  cmp -s "$WORK/sim/timeseries.csv" "$WORK/run$i/timeseries.csv" ||
    fail "run $i: timeseries.csv differs from hil-sim's ($(rows "$WORK/run$i/timeseries.csv") rows)"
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
pass "3 runs with --dashboard (started before the nodes) equal hil-sim's; dashboards at$seen answered and were stopped; a port in use stops hil-run before it starts anything"
