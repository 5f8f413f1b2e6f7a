#!/usr/bin/env bash
# hil-sim's command line: a good run writes the whole run folder; every kind of bad input exits 2 with
# a message naming the file, line and key; nothing is written for a rejected scenario.
set -u
sim=$1
scenarios=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
check() {  # check NAME EXPECTED_STATUS EXPECTED_TEXT -- command...
  local name=$1 want=$2 text=$3; shift 4
  local out status
  out=$("$@" 2>&1); status=$?
  if [ "$status" -ne "$want" ]; then
    echo "FAIL $name: exit $status, expected $want"; echo "$out" | tail -5; failures=$((failures+1)); return
  fi
  if [ -n "$text" ] && ! grep -qF -- "$text" <<<"$out"; then
    echo "FAIL $name: output lacks '$text'"; echo "$out" | tail -5; failures=$((failures+1)); return
  fi
  echo "ok   $name"
}

# A good run: exit 0, the run folder complete and the metrics present.
check good-run 0 "tracking_rms_deg" -- timeout 60 "$sim" "$scenarios/example9-deadzone.toml" --out "$work/run" --no-figures
for f in scenario.toml timeseries.csv metrics.json hil-sim.log; do
  [ -s "$work/run/$f" ] || { echo "FAIL run folder lacks $f"; failures=$((failures+1)); }
done
rows=$(($(wc -l < "$work/run/timeseries.csv") - 1))
[ "$rows" -eq 20000 ] || { echo "FAIL timeseries has $rows rows, expected 20000"; failures=$((failures+1)); }
grep -q '"complete": true' "$work/run/metrics.json" || { echo "FAIL metrics not complete"; failures=$((failures+1)); }
# The scenario as run reads back to the same run.
check rerun-canonical 0 "" -- timeout 60 "$sim" "$work/run/scenario.toml" --out "$work/run2" --no-figures
cmp -s "$work/run/timeseries.csv" "$work/run2/timeseries.csv" || { echo "FAIL canonical scenario gives a different run"; failures=$((failures+1)); }

printf 'name = "x"\n[controller.dsc]\nk1 = 2\nkk3 = 1\n' > "$work/unknown.toml"
check unknown-key 2 "unknown.toml:4: key 'controller.dsc.kk3': unknown key" -- "$sim" "$work/unknown.toml" --out "$work/bad1"
printf '[run]\ndt_s = "fast"\n' > "$work/type.toml"
check wrong-type 2 "type.toml:2: key 'run.dt_s': wrong type" -- "$sim" "$work/type.toml" --out "$work/bad2"
printf '[actuator.saturation]\nmax_deg = 400\n' > "$work/range.toml"
check out-of-range 2 "range.toml:2: key 'actuator.saturation.max_deg': value 400.0 out of range" -- "$sim" "$work/range.toml" --out "$work/bad3"
printf '[run\ndt_s = 1\n' > "$work/malformed.toml"
check malformed 2 "malformed.toml:1:" -- "$sim" "$work/malformed.toml" --out "$work/bad4"
check missing-file 2 "cannot open" -- "$sim" "$work/absent.toml" --out "$work/bad5"
check bad-override 2 "key 'controller.law'" -- "$sim" "$scenarios/example9-deadzone.toml" --set controller.law=mpc --out "$work/bad6"
check bad-flag 2 "" -- "$sim" --no-such-flag
check help 0 "Usage" -- "$sim" --help
check list-params 0 "controller.dsc.k1" -- "$sim" --list-params
for d in bad1 bad2 bad3 bad4 bad5 bad6; do
  [ ! -e "$work/$d" ] || { echo "FAIL a rejected scenario wrote $d"; failures=$((failures+1)); }
done

echo "cli_test: $failures failure(s)"
[ "$failures" -eq 0 ]
