#!/usr/bin/env bash
# hil-monitor list / echo / hz / watch against a live hil-run (a 15 s real-time Example 9, so the run lasts
# long enough to watch, at a known rate of 1 kHz), and its errors: an unknown topic exits 2 naming
# the known ones, an idle domain exits 1 naming the topic.
source "$(dirname "$0")/../distributed/lib.sh"
short_scenario "$WORK/watch.toml" 15
domain=$(( 150 + RANDOM % 60 ))
start launcher "$HIL_BIN/hil-run" "$WORK/watch.toml" --out "$WORK/run" --no-figures --quiet \
  --mode realtime --domain "$domain"
launcher=$LAST_PID
wait_until 30 rows_at_least "$WORK/run/timeseries.csv" 200 ||
  fail "the run did not start: $(tail -n 20 "$WORK/launcher.out")"
mon() { timeout 30 "$HIL_BIN/hil-monitor" --domain "$domain" "$@"; }

# echo: 5 samples of the plant's state, readable, with units and increasing steps.
mon echo hil/plant/state --count 5 >"$WORK/echo.out" 2>"$WORK/echo.err" ||
  fail "echo: exit $? ($(cat "$WORK/echo.err"))"
[ "$(grep -c '^hil/plant/state: run [0-9a-f]* step [0-9]* t [0-9.]* s  gamma .* rad (.* deg)' "$WORK/echo.out")" -eq 5 ] ||
  fail "echo output: $(cat "$WORK/echo.out")"
steps=$(sed -E 's/.* step ([0-9]+) .*/\1/' "$WORK/echo.out" | tr '\n' ' ')
sort -n -c <(tr ' ' '\n' <<<"$steps" | sed '/^$/d') || fail "echo steps not increasing: $steps"

# hz: the state topic at about 1 kHz (real time).
mon hz hil/plant/state --duration-s 3 >"$WORK/hz.out" 2>"$WORK/hz.err" || fail "hz: exit $? ($(cat "$WORK/hz.err"))"
# The first window starts before the reader is matched: the fullest window counts.
rate=$(grep -o '[0-9.]* Hz' "$WORK/hz.out" | cut -d' ' -f1 | sort -g | tail -1)
awk -v r="$rate" 'BEGIN{exit !(r >= 700 && r <= 1300)}' || fail "hz: rate $rate Hz, expected about 1000: $(cat "$WORK/hz.out")"

# list: every participant of the run in RUNNING, and the contract's topics with their endpoints.
mon list --wait-s 1.5 >"$WORK/list.out" 2>"$WORK/list.err" || fail "list: exit $? ($(cat "$WORK/list.err"))"
for who in clock plant actuator controller recorder; do
  grep -Eq "^  $who +[^ ]+ +[0-9]+ +RUNNING +lockstep" "$WORK/list.out" ||
    fail "list: no RUNNING $who: $(cat "$WORK/list.out")"
done
grep -Eq '^  hil/plant/state +hil::PlantState +1 +[2-9]' "$WORK/list.out" ||
  fail "list: hil/plant/state with 1 writer and >= 2 readers missing: $(cat "$WORK/list.out")"

# watch: one line per refresh without a terminal; the step advances, the loop's values and every
# participant's state are there.
mon watch --duration-s 1.6 --period-s 0.4 >"$WORK/watch.out" 2>"$WORK/watch.err" ||
  fail "watch: exit $? ($(cat "$WORK/watch.err"))"
[ "$(grep -c '^watch: step [0-9]* .*gamma_d .* deg .* u .* deg .* delta .* zeta .* steps/s .* plant RUNNING' "$WORK/watch.out")" -ge 3 ] ||
  fail "watch output: $(cat "$WORK/watch.out")"
wsteps=$(grep '^watch: step' "$WORK/watch.out" | sed -E 's/^watch: step ([0-9]+) .*/\1/')
[ "$(sort -n -u <<<"$wsteps" | wc -l)" -eq "$(wc -l <<<"$wsteps")" ] && sort -n -c <<<"$wsteps" ||
  fail "watch: steps do not advance: $(tr '\n' ' ' <<<"$wsteps")"
# The live control metrics under each refresh: window, RMS and max error, the actuator's shares,
# the limit-cycle verdict.
[ "$(grep -Ec '^watch: last [0-9.]+ s: rms e [0-9.]+ deg  max \|e\| [0-9.]+ deg  dead band [0-9]+%  backlash hold [0-9]+%  saturated [0-9]+%.*(no limit cycle|LIMIT CYCLE)' "$WORK/watch.out")" -ge 3 ] ||
  fail "watch: no live metrics lines: $(cat "$WORK/watch.out")"

# Bad input.
mon echo hil/no/such >/dev/null 2>"$WORK/bad.err"
[ $? -eq 2 ] && grep -q "unknown topic 'hil/no/such' (known: " "$WORK/bad.err" || fail "unknown topic: $(cat "$WORK/bad.err")"
wait_exit "$launcher" 60
[ "$EXIT_STATUS" -eq 0 ] || fail "hil-run exit $EXIT_STATUS: $(tail -n 20 "$WORK/launcher.out")"
timeout 30 "$HIL_BIN/hil-monitor" --domain "$domain" echo hil/plant/state --timeout-s 0.5 >/dev/null 2>"$WORK/idle.err"
[ $? -eq 1 ] && grep -q "no sample on hil/plant/state within 0.5 s" "$WORK/idle.err" || fail "idle domain: $(cat "$WORK/idle.err")"
check_no_shm_leftovers
pass "hil-monitor: echo 5 samples (steps $steps), hz $rate Hz, list shows all 5 participants RUNNING, watch steps $(tr '\n' ' ' <<<"$wsteps")"
