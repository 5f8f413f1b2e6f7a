#!/usr/bin/env bash
# hil-monitor list / echo / hz / watch against a live hil-run, and its errors: an unknown topic exits
# 2 naming the known ones, an idle domain exits 1 naming the topic.
# The run is Example 9 paced to real time (--rtf 1) and 600 s long, so it outlasts every check at
# any speed of the loop; the test ends it with SIGINT when they are done (exit 130). Each command
# ends on a condition, with a generous bound, never after a fixed observation window: echo after 5
# samples, hz after 2000 (its rate is compared with the rate the same samples' own writer timestamps
# and steps give: no expected rate, so a slow loop cannot fail it), list once every participant and
# the plant's endpoints are there, watch after 3 full refreshes.
source "$(dirname "$0")/../distributed/lib.sh"
source "$(dirname "$0")/lease.sh"
lease_domain 150 199
domain=$DOMAIN
short_scenario "$WORK/watch.toml" 600
start launcher "$HIL_BIN/hil-run" "$WORK/watch.toml" --out "$WORK/run" --no-figures --quiet \
  --rtf 1 --domain "$domain"
launcher=$LAST_PID
wait_until 60 rows_at_least "$WORK/run/timeseries.csv" 200 ||
  fail "the run did not start: $(tail -n 20 "$WORK/launcher.out")"
# The bound of each command is its own option; timeout only guards against a hang.
mon() { timeout 120 "$HIL_BIN/hil-monitor" --domain "$domain" "$@"; }

# echo: 5 samples of the plant's state, readable, with units and increasing steps.
mon echo hil/plant/state --count 5 --timeout-s 60 >"$WORK/echo.out" 2>"$WORK/echo.err" ||
  fail "echo: exit $? ($(cat "$WORK/echo.err"))"
[ "$(grep -c '^hil/plant/state: run [0-9a-f]* step [0-9]* t [0-9.]* s  gamma .* rad (.* deg)' "$WORK/echo.out")" -eq 5 ] ||
  fail "echo output: $(cat "$WORK/echo.out")"
steps=$(sed -E 's/.* step ([0-9]+) .*/\1/' "$WORK/echo.out" | tr '\n' ' ')
sort -n -c <(tr ' ' '\n' <<<"$steps" | sed '/^$/d') || fail "echo steps not increasing: $steps"

# hz: 2000 samples of the state. hz measures at the monitor (its clock, its count); the samples say
# what their writer did over the same stretch: source timestamps (the plant's clock at write()) and
# steps (one sample per step). hz's rate must be the writer's, steps per second of the writer's
# clock between the first and the last sample hz counted, within 25 %: what can differ is only
# the delivery latency of those two samples (the stretch lasts 2 s or more: the run is paced) and
# samples the best-effort monitor lost.
mon hz hil/plant/state --count 2000 --duration-s 60 >"$WORK/hz.out" 2>"$WORK/hz.err" ||
  fail "hz: exit $? ($(cat "$WORK/hz.err")): $(cat "$WORK/hz.out")"
total=$(grep '^hil/plant/state: total ' "$WORK/hz.out") || fail "hz: no total line: $(cat "$WORK/hz.out")"
read -r n arrival_s rate source_s first last < <(sed -nE \
  's/^hil\/plant\/state: total ([0-9]+) samples in ([0-9.]+) s \(first to last arrival\): ([0-9.]+) Hz; their source timestamps ([0-9.]+) s apart; steps ([0-9]+) to ([0-9]+)$/\1 \2 \3 \4 \5 \6/p' <<<"$total")
[ -n "${last:-}" ] || fail "hz: total line not understood: $total"
[ "$n" -eq 2000 ] || fail "hz: counted $n samples, asked for 2000: $total"
[ $((last - first + 1)) -ge "$n" ] || fail "hz: $n samples of steps $first..$last: more samples than steps"
writer=$(awk -v f="$first" -v l="$last" -v s="$source_s" 'BEGIN { printf "%.1f", (l - f) / s }')
awk -v n="$n" -v a="$arrival_s" -v r="$rate" 'BEGIN { exit !(a > 0 && r > 0.999 * (n - 1) / a - 0.1 && r < 1.001 * (n - 1) / a + 0.1) }' ||
  fail "hz: its rate $rate Hz is not its $n samples over its $arrival_s s: $total"
awk -v r="$rate" -v w="$writer" 'BEGIN { exit !(r >= 0.75 * w && r <= 1.25 * w) }' ||
  fail "hz: rate $rate Hz, but the writer published $((last - first)) steps in $source_s s ($writer steps/s) over the same samples: $total"

# list: every participant of the run in RUNNING, and the contract's topics with their endpoints.
mon list --wait-s 60 --expect clock,plant,actuator,controller,recorder \
  --expect-topic hil/plant/state:1:2 >"$WORK/list.out" 2>"$WORK/list.err" ||
  fail "list: exit $? ($(cat "$WORK/list.err")): $(cat "$WORK/list.out")"
for who in clock plant actuator controller recorder; do
  grep -Eq "^  $who +[^ ]+ +[0-9]+ +RUNNING +lockstep" "$WORK/list.out" ||
    fail "list: no RUNNING $who: $(cat "$WORK/list.out")"
done
grep -Eq '^  hil/plant/state +hil::PlantState +1 +[2-9]' "$WORK/list.out" ||
  fail "list: hil/plant/state with 1 writer and >= 2 readers missing: $(cat "$WORK/list.out")"

# watch: two lines per refresh without a terminal (the loop's line, then the live metrics); it stops
# after 3 full refreshes. Read back from its output: a full refresh has the loop's values, every
# participant of the run RUNNING, the live control metrics (window, RMS and max error, the
# actuator's shares, the limit-cycle verdict) under it, and a step newer than the previous full
# one's. The step never goes back.
mon watch --count 3 --period-s 0.4 --duration-s 60 >"$WORK/watch.out" 2>"$WORK/watch.err" ||
  fail "watch: exit $? ($(cat "$WORK/watch.err")): $(cat "$WORK/watch.out")"
fsteps=$(awk '
  /^watch: step / { line = $0; step = $3 + 0; next }
  /^watch: / && line != "" {
    ok = line ~ /^watch: step [0-9]+  t [0-9.]+ s  gamma_d [-+][0-9.]+ deg  gamma [-+][0-9.]+ deg  e [-+][0-9.]+ deg  u [-+][0-9.]+ deg  delta [-+][0-9.]+ deg  zeta [-+][0-9.]+  N\(zeta\) [-+][0-9.]+  \|  [0-9]+ steps\/s  rtf [0-9.]+  overruns [0-9]+  \|  /
    split("actuator clock controller plant recorder", who, " ")
    for (i in who) ok = ok && index(line, who[i] " RUNNING") > 0
    ok = ok && $0 ~ /^watch: last [0-9.]+ s: rms e [0-9.]+ deg  max \|e\| [0-9.]+ deg  dead band [0-9]+%  backlash hold [0-9]+%  saturated [0-9]+%.*(no limit cycle|LIMIT CYCLE)/
    if (ok && (n == 0 || step > last)) { n++; last = step; printf "%d ", step }
    line = ""
  }' "$WORK/watch.out")
[ "$(wc -w <<<"$fsteps")" -ge 3 ] || fail "watch: not 3 full refreshes (full at steps: ${fsteps:-none}): $(cat "$WORK/watch.out")"
wsteps=$(grep '^watch: step' "$WORK/watch.out" | sed -E 's/^watch: step ([0-9]+) .*/\1/')
sort -n -c <<<"$wsteps" || fail "watch: the step went back: $(tr '\n' ' ' <<<"$wsteps")"

# Bad input.
mon echo hil/no/such >/dev/null 2>"$WORK/bad.err"
[ $? -eq 2 ] && grep -q "unknown topic 'hil/no/such' (known: " "$WORK/bad.err" || fail "unknown topic: $(cat "$WORK/bad.err")"
alive "$launcher" || fail "the run ended before the test stopped it: $(tail -n 20 "$WORK/launcher.out")"
kill -INT "$launcher"
wait_exit "$launcher" 60
[ "$EXIT_STATUS" -eq 130 ] || fail "hil-run on SIGINT: exit $EXIT_STATUS, expected 130: $(tail -n 20 "$WORK/launcher.out")"
jq -e '.complete == false and .end_reason == "interrupted"' "$WORK/run/metrics.json" >/dev/null ||
  fail "metrics.json after SIGINT: $(jq -c '{complete, end_reason}' "$WORK/run/metrics.json")"
check_no_orphans "$WORK/run/metrics.json"
# The domain is idle now (and leased by this test): nothing within 0.5 s.
timeout 30 "$HIL_BIN/hil-monitor" --domain "$domain" echo hil/plant/state --timeout-s 0.5 >/dev/null 2>"$WORK/idle.err"
[ $? -eq 1 ] && grep -q "no sample on hil/plant/state within 0.5 s" "$WORK/idle.err" || fail "idle domain: $(cat "$WORK/idle.err")"
check_no_shm_leftovers
pass "hil-monitor: echo 5 samples (steps $steps), hz $rate Hz over $n samples (the writer: $writer steps/s over steps $first..$last), list shows all 5 participants RUNNING, watch full refreshes at steps $fsteps"
