#!/usr/bin/env bash
# DDS Security's cost (docs/benchmarks.md, "DDS Security"): Example 9 stretched to DURATION s, plain
# and secure with each governance protection (hil-run --security with keystores made here by
# hil-keystore: encrypt, the default; none = authentication and access control only), PAIRS
# rounds interleaved on one machine, inside `unshare -n` (loopback only). Prints steps/s, startup to
# step 0 and the peak resident memory per process of each run, and each kind's median against
# plain's.
#   bash bench/security/run.sh [DURATION_S] [PAIRS]     (default 20 s, 3 pairs)
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
bin="$root/build/bin"
duration=${1:-20}
pairs=${2:-3}
if ip -o link show 2>/dev/null | grep -qv ': lo:'; then
  exec unshare -n bash -c 'ip link set lo up && exec bash "$@"' bash "$0" "$duration" "$pairs"
fi
for tool in hil-run hil-keystore; do
  [ -x "$bin/$tool" ] || { echo "$bin/$tool missing: build first" >&2; exit 2; }
done
command -v jq >/dev/null || { echo "jq is needed" >&2; exit 2; }
out=$(mktemp -d "${TMPDIR:-/tmp}/hil-security-bench.XXXXXX")
trap 'rm -rf "$out"' EXIT
kinds=(plain encrypt none)
for protection in encrypt none; do
  "$bin/hil-keystore" create "$out/keystore-$protection" --protection "$protection" >/dev/null
  for who in clock plant actuator controller recorder; do
    "$bin/hil-keystore" enclave "$out/keystore-$protection" "$who" >/dev/null
  done
done
cat >"$out/long.toml" <<TOML
base = "$root/scenarios/example9-deadzone.toml"
name = "example9-long"
[run]
duration_s = $duration
TOML
echo "DDS Security benchmark: Example 9 for $duration s, $pairs pairs; $(nproc) cores; load $(cut -d' ' -f1-3 /proc/loadavg); $(date -u '+%Y-%m-%d %H:%M UTC')"
printf "%-7s %5s %10s %10s %s\n" run pair steps/s startup_s "max RSS MB (clock plant actuator controller recorder)"
declare -A sps startup
for i in $(seq "$pairs"); do
  for kind in "${kinds[@]}"; do
    extra=()
    [ "$kind" != plain ] && extra=(--security "$out/keystore-$kind")
    "$bin/hil-run" "$out/long.toml" --out "$out/run-$kind-$i" --no-figures --quiet "${extra[@]}" >"$out/$kind-$i.out" 2>&1 ||
      { echo "hil-run ($kind) failed:" >&2; tail -n 20 "$out/$kind-$i.out" >&2; exit 1; }
    m="$out/run-$kind-$i/metrics.json"
    sps[$kind]+="$(jq -r .steps_per_s "$m") "
    startup[$kind]+="$(jq -r .startup_s "$m") "
    rss=$(jq -r '[.processes.clock, .processes.plant, .processes.actuator, .processes.controller, .processes.recorder] | map((.max_rss_kb // 0) / 1024 | . * 10 | round / 10) | join(" ")' "$m")
    printf "%-7s %5d %10.0f %10.3f %s\n" "$kind" "$i" "$(jq -r .steps_per_s "$m")" "$(jq -r .startup_s "$m")" "$rss"
  done
done
median() { tr ' ' '\n' | grep -v '^$' | sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
p=$(echo "${sps[plain]}" | median)
ps=$(echo "${startup[plain]}" | median)
for kind in "${kinds[@]}"; do
  k=$(echo "${sps[$kind]}" | median)
  ks=$(echo "${startup[$kind]}" | median)
  printf "median %-7s %8.0f steps/s (%.2f x plain), startup %.3f s (%.2f x plain)\n" "$kind" "$k" \
    "$(awk -v a="$k" -v b="$p" 'BEGIN {print a / b}')" "$ks" "$(awk -v a="$ks" -v b="$ps" 'BEGIN {print a / b}')"
done
