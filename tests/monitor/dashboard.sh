#!/usr/bin/env bash
# hil-monitor serve against a live run, seen in a real browser: a paced (rtf 1) Example 9 run,
# hil-monitor serve --port 0, and tests/monitor/browser/dashboard.mjs in Debian's headless Chromium:
# the JSON endpoints, then the page: a screenshot, a second one once the page has moved on (lastStep
# grew, a redraw, every plot's pixels changed), the table shows the run's participants RUNNING.
# The run lasts 600 s of loop time, so it is still going when the browser is done at any speed of
# the loop; the test then stops it (SIGINT, exit 130) and it must stop cleanly.
# HIL_DASHBOARD_FIGURE=PATH also writes the second screenshot there (docs/figures/dashboard.png:
# tests/monitor/dashboard_figure.sh); HIL_TEST_OUT=DIR keeps the screenshots there (CMake sets it).
source "$(dirname "$0")/../distributed/lib.sh"
source "$(dirname "$0")/lease.sh"
browser_dir="$HIL_SOURCE_DIR/tests/monitor/browser"
[ -f "$browser_dir/node_modules/playwright-core/package.json" ] ||
  fail "playwright-core is not installed in $browser_dir: run 'npm ci' there (scripts/test.sh does)"
[ -x /usr/bin/chromium ] || fail "/usr/bin/chromium missing (Debian package chromium)"
shots=${HIL_TEST_OUT:-$WORK}
mkdir -p "$shots"
lease_domain 221 226   # this test's domains: 221-226
domain=$DOMAIN
figure_args=()
if [ -n "${HIL_DASHBOARD_FIGURE:-}" ]; then
  # The figure shows the run well under way (12 s into Example 9: the dead band's effect on δ).
  figure_args=(--figure "$HIL_DASHBOARD_FIGURE" --figure-at-t "${HIL_DASHBOARD_FIGURE_AT_T:-12}")
fi

# The order: the browser first (Chromium's start-up is the heaviest moment, and on two cores it took
# a running loop's margin: a run aborted with "recorder lost: no heartbeat for 500 ms"), then the
# run, then the server joins the running loop, as a monitor does (docs/monitor.md). A monitor that
# is there before the run starts made 3 of 7 runs abort at step 0 ("no acknowledgement from
# recorder"): reported, not worked around here.
t0=$(now_ns)
# Chromium (a child of node) at a lower priority than the loop. In its own process group (start), so
# the cleanup ends Chromium with node; its profile is a fresh folder in the work folder.
# Each of its waits is bounded by --wait-s; timeout only guards against a hang.
start browser nice -n 15 timeout 300 node "$browser_dir/dashboard.mjs" --url-file "$WORK/url" \
  --out "$shots" --ready "$WORK/browser-ready" --profile "$WORK/chromium-profile" \
  --expect clock,plant,actuator,controller,recorder --scenario example9-deadzone \
  --wait-s 45 "${figure_args[@]}"
browser=$LAST_PID
browser_ready() { [ -f "$WORK/browser-ready" ] || exited "$browser"; }
wait_until 60 browser_ready || fail "Chromium did not start in 60 s: $(cat "$WORK/browser.out")"
[ -f "$WORK/browser-ready" ] || fail "browser: $(cat "$WORK/browser.out")"

# Example 9 lengthened to 600 s (its reference and disturbances are defined for any t): the test
# ends it long before.
start launcher "$HIL_BIN/hil-run" "$SCENARIOS/example9-deadzone.toml" --rtf 1 --out "$WORK/run" \
  --set run.duration_s=600 --no-figures --quiet --domain "$domain"
launcher=$LAST_PID
wait_until 30 rows_at_least "$WORK/run/timeseries.csv" 200 ||
  fail "the run did not start: $(tail -n 20 "$WORK/launcher.out")"

start serve "$HIL_BIN/hil-monitor" --domain "$domain" serve --port 0 --duration-s 400
serve=$LAST_PID
url_line() { grep -m1 -E '^hil-monitor serve: http://127\.0\.0\.1:[0-9]+/$' "$WORK/serve.out"; }
wait_until 15 url_line >/dev/null || fail "no URL line from hil-monitor serve: $(cat "$WORK/serve.out")"
url=$(url_line | cut -d' ' -f3)
echo "$url" >"$WORK/url"
log "dashboard at $url (domain $domain)"
wait_exit "$browser" 300
browser_status=$EXIT_STATUS
browser_ms=$(ms_since "$t0")
grep -v '^PASS: ' "$WORK/browser.out" >&2
grep -q '^PASS: ' "$WORK/browser.out" && [ "$browser_status" -eq 0 ] ||
  fail "browser check (exit $browser_status): $(cat "$WORK/browser.out") | serve: $(tail -n 5 "$WORK/serve.out") | run: $(grep -h error "$WORK"/run/*.log | head -n 3)"
alive "$serve" || fail "hil-monitor serve exited early: $(tail -n 5 "$WORK/serve.out")"

kill -TERM "$serve"
wait_exit "$serve" 10
[ "$EXIT_STATUS" -eq 130 ] || fail "hil-monitor serve on SIGTERM: exit $EXIT_STATUS, expected 130"
alive "$launcher" || fail "the run ended before the test stopped it: $(tail -n 20 "$WORK/launcher.out")"
kill -INT "$launcher"
wait_exit "$launcher" 60
[ "$EXIT_STATUS" -eq 130 ] || fail "hil-run on SIGINT: exit $EXIT_STATUS, expected 130: $(tail -n 20 "$WORK/launcher.out")"
jq -e '.complete == false and .end_reason == "interrupted"' "$WORK/run/metrics.json" >/dev/null ||
  fail "metrics.json after SIGINT: $(jq -c '{complete, end_reason}' "$WORK/run/metrics.json")"
check_no_orphans "$WORK/run/metrics.json"
check_no_shm_leftovers
pass "$(sed -n 's/^PASS: //p' "$WORK/browser.out") (browser part ${browser_ms} ms; screenshots in $shots)"
