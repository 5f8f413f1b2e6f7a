#!/usr/bin/env bash
# Paper reproduction table: every scenario in scenarios/ x every law {scheme1, scheme2, pid}.
#
#   bash bench/reproduce.sh [OUTDIR]          (from the repo root; OUTDIR default /tmp/hil-reproduce)
#
# Builds nothing: it expects build/bin/hil-sim (cmake --preset release &&
# cmake --build build -j2 --target hil-sim), or the binary named by $HIL_SIM.
# Each run is OUTDIR/<scenario>__<law>/ (scenario.toml, timeseries.csv, metrics.json). The
# scenario's own law (the "main" run) is written with figures; the other laws with --no-figures.
# The law is switched with --set controller.law=<law> only; all other keys are the scenario's
# (so scheme 2 and pid inherit the scenario's dsc / pid sections and its guard limit).
# Prints one markdown table on stdout; runs sequentially (about 0.1-0.3 s each).
set -u
cd "$(dirname "$0")/.."
HIL_SIM="${HIL_SIM:-build/bin/hil-sim}"
OUT="${1:-/tmp/hil-reproduce}"
if [[ ! -x "$HIL_SIM" ]]; then
  echo "error: $HIL_SIM not found; build it first: cmake --preset release && cmake --build build -j2 --target hil-sim" >&2
  exit 2
fi
mkdir -p "$OUT"
rows=()
for scenario in scenarios/*.toml; do
  name="$(basename "$scenario" .toml)"
  own_law="$(sed -n 's/^law *= *"\([a-z0-9]*\)".*/\1/p' "$scenario" | head -n 1)"
  [[ -z "$own_law" ]] && own_law="scheme1"   # inherited (base = ...): the examples' law
  # fig1b/fig1c inherit from example9 but set scheme2 themselves; the sed above finds it.
  for law in scheme1 scheme2 pid; do
    dir="$OUT/${name}__${law}"
    rm -rf "$dir"
    figs=(--no-figures)
    [[ "$law" == "$own_law" ]] && figs=()
    "$HIL_SIM" "$scenario" --set "controller.law=$law" --out "$dir" "${figs[@]}" \
      >"$OUT/${name}__${law}.log" 2>&1
    rc=$?
    rows+=("$name|$law|$([[ $law == "$own_law" ]] && echo '*')|$dir|$rc")
  done
done
python3 - "${rows[@]}" <<'PY'
import json, sys
def f(x, nd=3):
    if x is None: return "n/a"
    if abs(x) >= 1000: return "%.3g" % x
    return "%.*f" % (nd, x)
print("| scenario | law | tracking RMS [deg] | tracking max [deg] | u max [deg] | delta max [deg] | delta rate max [deg/s] | saturated fraction | zeta max | end reason |")
print("|---|---|---|---|---|---|---|---|---|---|")
for row in sys.argv[1:]:
    name, law, main, d, rc = row.split("|")
    try:
        m = json.load(open(d + "/metrics.json"))
    except Exception as e:
        print(f"| {name} | {law} | run failed (exit {rc}) | | | | | | | |"); continue
    zeta = f(m.get("zeta_max"), 2) if law == "scheme1" else "-"
    print(f"| {name} | {law}{' (main)' if main else ''} | {f(m.get('tracking_rms_deg'))} | {f(m.get('tracking_max_deg'))} | "
          f"{f(m.get('u_max_abs_deg'), 1)} | {f(m.get('delta_max_abs_deg'), 1)} | {f(m.get('delta_rate_max_degps'), 1)} | "
          f"{f(m.get('saturated_fraction'), 3)} | {zeta} | {str(m.get('end_reason')).replace('|', chr(92) + '|')} |")
PY
echo
echo "runs in $OUT (figures in the '(main)' runs)"
