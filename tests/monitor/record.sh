#!/usr/bin/env bash
# hil-monitor record against live runs (docs/monitor-record.md). DDS domains 210-220 (leased).
#   record.sh barrier     hil-run --expect monitor, lockstep at full speed, recorded in the barrier:
#                         timeseries.csv byte-identical to hil-sim's, every step 0..N-1 on every
#                         per-step topic of the MCAP, the independent npm check passes
#   record.sh besteffort  a recording outside the barrier of a run paced to real time: it completes,
#                         every row it wrote is hil-sim's, recorded + missing = steps; a --duration-s 2
#                         recording ends by itself before the (6 s at least) run does, with a valid
#                         MCAP; --barrier against a run that does not expect it is refused
#   record.sh badinput    a non-empty folder, an unwritable folder, no run within --wait-s: a clear
#                         error, a non-zero exit, nothing written
#   record.sh memory      the recorder's peak RSS does not grow with the run's length (it streams)
source "$(dirname "$0")/../distributed/lib.sh"
source "$(dirname "$0")/lease.sh"
part=${1:?part}
CHECK_DIR="$HIL_SOURCE_DIR/tests/monitor/mcap-check"
mon() { "$HIL_BIN/hil-monitor" --domain "$domain" "$@"; }

mcap_check() {  # mcap_check RUN_DIR [check.js options]
  [ -d "$CHECK_DIR/node_modules/@mcap/core" ] ||
    fail "the npm packages of $CHECK_DIR are not installed (scripts/test.sh runs npm ci there)"
  node "$CHECK_DIR/check.js" "$@" >"$WORK/check.out" 2>&1 || fail "mcap check of $1: $(cat "$WORK/check.out")"
  cat "$WORK/check.out"
}

case "$part" in
barrier)
  lease_domain 210 220
  domain=$DOMAIN
  short_scenario "$WORK/s.toml" 4
  run_sim "$WORK/s.toml" "$WORK/sim"
  steps=$(rows "$WORK/sim/timeseries.csv")
  start run "$HIL_BIN/hil-run" "$WORK/s.toml" --out "$WORK/run" --no-figures --quiet \
    --domain "$domain" --expect monitor
  run_pid=$LAST_PID
  start rec "$HIL_BIN/hil-monitor" --domain "$domain" record --barrier --out "$WORK/rec" --wait-s 30
  rec_pid=$LAST_PID
  wait_exit "$rec_pid" 150
  rec_status=$EXIT_STATUS
  wait_exit "$run_pid" 60
  [ "$EXIT_STATUS" -eq 0 ] || fail "hil-run exit $EXIT_STATUS: $(tail -n 20 "$WORK/run.out")"
  [ "$rec_status" -eq 0 ] || fail "record exit $rec_status: $(tail -n 20 "$WORK/rec.out")"
  cmp "$WORK/sim/timeseries.csv" "$WORK/rec/timeseries.csv" ||
    fail "the recorded timeseries.csv differs from hil-sim's"
  cmp -s "$WORK/sim/scenario.toml" "$WORK/rec/scenario.toml" || fail "scenario.toml differs from hil-sim's"
  m="$WORK/rec/metrics.json"
  [ "$(jqr "$m" .steps_recorded)" = "$steps" ] && [ "$(jqr "$m" .steps_missing)" = 0 ] &&
    [ "$(jqr "$m" .barrier)" = true ] && [ "$(jqr "$m" .complete)" = true ] &&
    [ "$(jqr "$m" .end_reason)" = completed ] || fail "metrics.json: $(cat "$m")"
  # The run's own metrics keys are the same as hil-sim's (same rows, same accumulator).
  for key in tracking_rms_deg u_max_abs delta_total_variation_deg zeta_final dead_band_fraction; do
    [ "$(jqr "$m" ".$key")" = "$(jqr "$WORK/sim/metrics.json" ".$key")" ] ||
      fail "metrics.json $key: $(jqr "$m" ".$key"), hil-sim $(jqr "$WORK/sim/metrics.json" ".$key")"
  done
  # The clock waited for the monitor: it is in the run's barrier and acknowledged every step.
  grep -q "required: .*monitor" "$WORK/run/clock.log" || fail "the clock did not require monitor: $(grep required "$WORK/run/clock.log")"
  checked=$(mcap_check "$WORK/rec" --require-steps "$steps")
  check_no_shm_leftovers
  pass "record --barrier of a full-speed lockstep run: $steps steps, timeseries.csv identical to hil-sim's, every step in the MCAP; $checked"
  ;;

besteffort)
  lease_domain 210 220
  domain=$DOMAIN
  short_scenario "$WORK/s.toml" 6
  run_sim "$WORK/s.toml" "$WORK/sim"
  steps=$(rows "$WORK/sim/timeseries.csv")
  # The recorders wait for the run (bounded), so they see it from its start.
  start rec "$HIL_BIN/hil-monitor" --domain "$domain" record --out "$WORK/rec" --wait-s 30
  rec_pid=$LAST_PID
  start short "$HIL_BIN/hil-monitor" --domain "$domain" record --out "$WORK/short" --wait-s 30 \
    --name monitor2 --duration-s 2
  short_pid=$LAST_PID
  start refused "$HIL_BIN/hil-monitor" --domain "$domain" record --barrier --name monitor3 \
    --out "$WORK/refused" --wait-s 30
  refused_pid=$LAST_PID
  # Paced to real time: the run's 6000 steps take 6 s or more at any speed of the loop, so the
  # --duration-s 2 recording (2 s from the run configuration, which comes before step 0) ends
  # before the run does however fast the machine is (at full speed, a loop above 3000 steps/s
  # would finish first).
  start run "$HIL_BIN/hil-run" "$WORK/s.toml" --out "$WORK/run" --no-figures --quiet --domain "$domain" \
    --rtf 1
  run_pid=$LAST_PID
  wait_exit "$refused_pid" 60
  [ "$EXIT_STATUS" -eq 2 ] && grep -q "does not expect 'monitor3' in its barrier" "$WORK/refused.out" ||
    fail "record --barrier against a run without --expect: exit $EXIT_STATUS: $(cat "$WORK/refused.out")"
  [ ! -e "$WORK/refused" ] || fail "the refused recording left $WORK/refused: $(ls -A "$WORK/refused")"
  wait_exit "$run_pid" 120
  [ "$EXIT_STATUS" -eq 0 ] || fail "hil-run exit $EXIT_STATUS: $(tail -n 20 "$WORK/run.out")"
  wait_exit "$rec_pid" 30
  [ "$EXIT_STATUS" -eq 0 ] || fail "record exit $EXIT_STATUS: $(tail -n 20 "$WORK/rec.out")"
  wait_exit "$short_pid" 30
  [ "$EXIT_STATUS" -eq 0 ] || fail "record --duration-s exit $EXIT_STATUS: $(tail -n 20 "$WORK/short.out")"
  m="$WORK/rec/metrics.json"
  recorded=$(jqr "$m" .steps_recorded)
  missing=$(jqr "$m" .steps_missing)
  [ "$(jqr "$m" .barrier)" = false ] && [ "$(jqr "$m" .end_reason)" = completed ] ||
    fail "metrics.json: $(cat "$m")"
  [ $((recorded + missing)) -eq "$steps" ] || fail "recorded $recorded + missing $missing != $steps steps"
  [ "$(rows "$WORK/rec/timeseries.csv")" -eq "$recorded" ] || fail "rows != steps_recorded $recorded"
  [ "$recorded" -gt 0 ] || fail "nothing recorded"
  # Every row written is hil-sim's row of that step, byte for byte; none is guessed.
  head -n 1 "$WORK/rec/timeseries.csv" | cmp -s - <(head -n 1 "$WORK/sim/timeseries.csv") || fail "header differs"
  extra=$(comm -23 <(tail -n +2 "$WORK/rec/timeseries.csv" | sort) <(tail -n +2 "$WORK/sim/timeseries.csv" | sort) | head -n 3)
  [ -z "$extra" ] || fail "rows that are not hil-sim's: $extra"
  sort -n -c -t, -k1,1 <(tail -n +2 "$WORK/rec/timeseries.csv") || fail "rows not in step order"
  checked=$(mcap_check "$WORK/rec")
  # --duration-s: ended early, by itself, with a complete MCAP.
  [ "$(jqr "$WORK/short/metrics.json" .end_reason)" = duration ] || fail "short: $(cat "$WORK/short/metrics.json")"
  short_rows=$(rows "$WORK/short/timeseries.csv")
  [ "$short_rows" -lt "$steps" ] || fail "the 2 s recording has all $steps rows: it did not end at its --duration-s"
  short_checked=$(mcap_check "$WORK/short")
  check_no_shm_leftovers
  pass "best-effort record of a run paced to real time: $recorded rows recorded, $missing missing (of $steps), all rows hil-sim's; $checked; --duration-s 2: $short_rows rows, valid MCAP; --barrier refused"
  ;;

badinput)
  lease_domain 210 220
  domain=$DOMAIN
  # A non-empty folder without --force: exit 2, names it, leaves it as it was.
  mkdir -p "$WORK/full" && echo keep >"$WORK/full/notes.txt"
  mon record --out "$WORK/full" --wait-s 1 >"$WORK/full.out" 2>&1
  status=$?
  [ "$status" -eq 2 ] && grep -q "$WORK/full: folder exists and is not empty" "$WORK/full.out" ||
    fail "non-empty folder: exit $status: $(cat "$WORK/full.out")"
  [ "$(ls -A "$WORK/full")" = notes.txt ] || fail "the non-empty folder changed: $(ls -A "$WORK/full")"
  # An unwritable folder (below a regular file: root ignores permission bits): exit 1, named.
  mon record --out "$WORK/full/notes.txt/sub" --wait-s 1 >"$WORK/unwritable.out" 2>&1
  status=$?
  [ "$status" -eq 1 ] && grep -q "$WORK/full/notes.txt/sub: cannot create the folder" "$WORK/unwritable.out" ||
    fail "unwritable folder: exit $status: $(cat "$WORK/unwritable.out")"
  # No run within --wait-s: exit 1, names the topic and the domain, the new folder is not left.
  t0=$(now_ns)
  mon record --out "$WORK/new" --wait-s 1 >"$WORK/norun.out" 2>&1
  status=$?
  [ "$status" -eq 1 ] && grep -q "no run configuration on hil/run/config within 1 s (is hil-clock running on domain $domain?)" "$WORK/norun.out" ||
    fail "no run: exit $status: $(cat "$WORK/norun.out")"
  [ "$(ms_since "$t0")" -lt 10000 ] || fail "no run: took $(ms_since "$t0") ms for --wait-s 1"
  [ ! -e "$WORK/new" ] || fail "no run: $WORK/new was left behind"
  # --force into a non-empty folder, but no run: its files stay as they were.
  mon record --out "$WORK/full" --force --wait-s 1 >"$WORK/force.out" 2>&1
  status=$?
  [ "$status" -eq 1 ] && [ "$(ls -A "$WORK/full")" = notes.txt ] ||
    fail "--force without a run: exit $status, folder $(ls -A "$WORK/full"): $(cat "$WORK/force.out")"
  # A missing --out is a usage error.
  mon record >"$WORK/noout.out" 2>&1
  [ $? -eq 2 ] || fail "record without --out: $(cat "$WORK/noout.out")"
  check_no_shm_leftovers
  pass "record: non-empty folder (exit 2), unwritable folder (exit 1), no run within 1 s (exit 1, names topic and domain), nothing written"
  ;;
memory)
  # Streaming: the recorder's peak RSS (VmHWM, in metrics.json) does not grow with the run's length.
  # 5 s and 15 s of Example 9 at 1 kHz in the barrier: the MCAP grows by about 11 MB; a recorder
  # that kept it in memory would grow as much, the bound allows 4 MB (one 1 MiB chunk, allocator).
  for d in 5 15; do
    lease_domain 210 220  # one domain per run (the first one's lease is kept)
    domain=$DOMAIN
    short_scenario "$WORK/s$d.toml" "$d"
    start run$d "$HIL_BIN/hil-run" "$WORK/s$d.toml" --out "$WORK/run$d" --no-figures --quiet \
      --domain "$domain" --expect monitor
    run_pid=$LAST_PID
    start rec$d "$HIL_BIN/hil-monitor" --domain "$domain" record --barrier --out "$WORK/rec$d" --wait-s 30
    rec_pid=$LAST_PID
    wait_exit "$rec_pid" 200
    [ "$EXIT_STATUS" -eq 0 ] || fail "record $d s: exit $EXIT_STATUS: $(tail -n 20 "$WORK/rec$d.out")"
    wait_exit "$run_pid" 60
    [ "$EXIT_STATUS" -eq 0 ] || fail "hil-run $d s: exit $EXIT_STATUS: $(tail -n 20 "$WORK/run$d.out")"
    [ "$(jqr "$WORK/rec$d/metrics.json" .steps_recorded)" = $((d * 1000)) ] || fail "$d s: $(cat "$WORK/rec$d/metrics.json")"
  done
  rss5=$(jqr "$WORK/rec5/metrics.json" .max_rss_kb)
  rss15=$(jqr "$WORK/rec15/metrics.json" .max_rss_kb)
  mcap5=$(stat -c %s "$WORK/rec5/recording.mcap")
  mcap15=$(stat -c %s "$WORK/rec15/recording.mcap")
  [ $((mcap15 - mcap5)) -gt $((8 * 1024 * 1024)) ] || fail "the 15 s MCAP ($mcap15 B) is not much larger than the 5 s one ($mcap5 B)"
  [ "$rss15" -le $((rss5 + 4096)) ] || fail "peak RSS grows with the run: $rss5 kB (5 s) -> $rss15 kB (15 s)"
  check_no_shm_leftovers
  pass "record memory: peak RSS $rss5 kB (5 s, MCAP $mcap5 B) and $rss15 kB (15 s, MCAP $mcap15 B)"
  ;;
*)
  fail "unknown part $part"
  ;;
esac
