#!/usr/bin/env bash
# shellcheck disable=SC2317  # predicates defined here are called through wait_until
# The distributed run across separate hosts: hil-run (the clock and the recorder), hil-plant,
# hil-actuator and hil-controller each on a host of its own (a network namespace and hostname of
# its own, 10.77.0.0/24 through a bridge), UDP only. The run's timeseries.csv equals hil-sim's byte
# for byte, and the traffic really crossed the hosts.
#   separate_hosts.sh lan [SCENARIO]                like that, --transport lan with the others as peers
#   separate_hosts.sh discovery-server [SCENARIO]   --transport discovery-server, a Fast DDS discovery
#                                                   server on a fifth host; no multicast, no peers
# shellcheck source-path=SCRIPTDIR source=lib.sh
source "$(dirname "$0")/lib.sh"
#   separate_hosts.sh lan SCENARIO secure           lan, every process with DDS Security (a keystore
#                                                   made by hil-keystore, docs/security.md)
profile=${1:?usage: separate_hosts.sh lan|discovery-server [SCENARIO [secure]]}
scenario=${2:-$SCENARIOS/example9-deadzone.toml}
case "$profile" in lan | discovery-server) ;; *) fail "unknown profile '$profile'" ;; esac
security=()
if [ "${3:-}" = secure ]; then
  "$HIL_BIN/hil-keystore" create "$WORK/keystore" >"$WORK/keystore.out" 2>&1 || fail "hil-keystore: $(cat "$WORK/keystore.out")"
  for who in clock plant actuator controller recorder; do
    "$HIL_BIN/hil-keystore" enclave "$WORK/keystore" "$who" >>"$WORK/keystore.out" 2>&1 ||
      fail "hil-keystore enclave $who: $(tail -n 3 "$WORK/keystore.out")"
  done
  security=(--security "$WORK/keystore")
fi

nodes=(plant actuator controller)
hosts=(clock "${nodes[@]}")
t_setup=$(now_ns)
add_switch
add_host clock 1
add_host plant 2
add_host actuator 3
add_host controller 4
server_port=11811
if [ "$profile" = discovery-server ]; then
  add_host server 10
  hosts+=(server)
fi
check_links "${hosts[@]}"
log "hosts up in $(ms_since "$t_setup") ms: $(for h in "${hosts[@]}"; do printf '%s=%s ' "$h" "${HOST_ADDRESS[$h]}"; done)"

# An address that is not this host's is refused at once (it is another host's: the addresses really
# are per host), instead of a participant that opens no socket and discovers nothing.
in_host plant wrong_interface "$HIL_BIN/hil-plant" --domain 1 --transport lan \
  --interface "${HOST_ADDRESS[clock]}" --log-file "$WORK/wrong_interface.log"
wait_exit "$LAST_PID" 10
if [ "$EXIT_STATUS" -eq 0 ] || [ "$EXIT_STATUS" -eq 124 ]; then
  fail "hil-plant --interface ${HOST_ADDRESS[clock]} on host plant: exit $EXIT_STATUS, expected a refusal"
fi
grep -q "${HOST_ADDRESS[clock]} is not an address of this machine (its IPv4 addresses: .*${HOST_ADDRESS[plant]}" \
  "$WORK/wrong_interface.out" || fail "no clear refusal: $(cat "$WORK/wrong_interface.out")"

run_sim "$scenario" "$WORK/sim"
domain=$("$HIL_TEST_BIN/hil-shm-check" free-domain "$ID")

# The transport flags of host NAME.
transport_flags() {
  local name=$1 other
  case "$profile" in
  lan)
    echo --transport lan --interface "${HOST_ADDRESS[$name]}"
    for other in "${hosts[@]}"; do
      [ "$other" = "$name" ] || echo --peer "${HOST_ADDRESS[$other]}"
    done
    ;;
  discovery-server)
    echo --transport discovery-server --discovery-server "${HOST_ADDRESS[server]}:$server_port" \
      --interface "${HOST_ADDRESS[$name]}"
    ;;
  esac
}

if [ "$profile" = discovery-server ]; then
  # The server uses UDP on its own address only (its default would add shared memory and bind
  # 0.0.0.0): a participant profile of the same kind as the clients'.
  cat >"$WORK/server.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>udp_server_only</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList><address>${HOST_ADDRESS[server]}</address></interfaceWhiteList>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="hil_discovery_server" is_default_profile="true">
    <rtps>
      <userTransports><transport_id>udp_server_only</transport_id></userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <builtin>
        <discovery_config><discoveryProtocol>SERVER</discoveryProtocol></discovery_config>
        <metatrafficUnicastLocatorList>
          <locator><udpv4><address>${HOST_ADDRESS[server]}</address><port>$server_port</port></udpv4></locator>
        </metatrafficUnicastLocatorList>
      </builtin>
    </rtps>
  </participant>
</profiles>
EOF
  server_cmd=(fastdds discovery -i 0 -l "${HOST_ADDRESS[server]}" -p "$server_port" -x "$WORK/server.xml")
  log "server: ${server_cmd[*]}"
  in_host server server env SKIP_DEFAULT_XML_FILE=1 "${server_cmd[@]}"
  server_pid=$LAST_PID
  server_listening() { udp_sockets server | grep -qx "${HOST_ADDRESS[server]}:$server_port"; }
  wait_until 10 server_listening ||
    fail "the discovery server does not listen on ${HOST_ADDRESS[server]}:$server_port: $(cat "$WORK/server.out")"
fi

# hil-run on the clock's host: the clock and the recorder only, every node external.
mkdir -p "$WORK/nodes"
mapfile -t clock_flags < <(transport_flags clock | tr ' ' '\n')
run_cmd=("$HIL_BIN/hil-run" "$scenario" --out "$WORK/run" --no-figures --quiet --domain "$domain"
  --wait-timeout-s 20 "${clock_flags[@]}" "${security[@]}" --external plant --external actuator --external controller)
log "clock host: ${run_cmd[*]}"
t0=$(now_ns)
in_host clock launcher "${run_cmd[@]}"
launcher=$LAST_PID
externals_printed() { [ "$(grep -c 'is external' "$WORK/launcher.out")" -eq 3 ]; }
wait_until 20 externals_printed || fail "hil-run did not print the external nodes' commands: $(cat "$WORK/launcher.out")"
[ -s "$WORK/run/scenario.toml" ] || fail "no $WORK/run/scenario.toml"

declare -A node_pid=()
for name in "${nodes[@]}"; do
  mapfile -t flags < <(transport_flags "$name" | tr ' ' '\n')
  cmd=("$HIL_BIN/hil-$name" --scenario "$WORK/run/scenario.toml" --domain "$domain" "${flags[@]}"
    "${security[@]}" --log-file "$WORK/nodes/$name.log")
  log "$name host: ${cmd[*]}"
  in_host "$name" "$name" "${cmd[@]}"
  node_pid[$name]=$LAST_PID
done

# While the run is on: every host's UDP sockets are bound to its own address only.
for name in "${hosts[@]}"; do
  min=3
  [ "$name" = clock ] && min=6   # the clock and the recorder
  [ "$name" = server ] && min=1
  wait_until 20 at_least_sockets "$name" "$min" ||
    fail "host $name: fewer than $min UDP sockets: $(udp_sockets "$name" | tr '\n' ' ')"
  check_sockets_own_address "$name"
  log "host $name (${HOST_ADDRESS[$name]}) UDP sockets: $(tr '\n' ' ' <"$WORK/$name.udp")"
done
# ... and the processes live in distinct network namespaces, none of them the test's own.
own_ns=$(readlink /proc/self/ns/net)
process_namespaces="$(ns_of "$launcher") $(for name in "${nodes[@]}"; do ns_of "${node_pid[$name]}"; done)"
[ "$(echo "$process_namespaces" | tr ' ' '\n' | grep -v "^$own_ns\$" | sort -u | wc -l)" -eq 4 ] ||
  fail "hil-run and the nodes are not in 4 distinct namespaces apart from the test's: $process_namespaces (test: $own_ns)"

wait_exit "$launcher" 60
status=$EXIT_STATUS
elapsed_ms=$(ms_since "$t0")
[ "$status" -eq 0 ] || fail "hil-run exit $status: $(tail -n 30 "$WORK/launcher.out"; tail -n 5 "$WORK/run/clock.log")"
for name in "${nodes[@]}"; do
  wait_exit "${node_pid[$name]}" 10
  [ "$EXIT_STATUS" -eq 0 ] || fail "hil-$name on host $name: exit $EXIT_STATUS: $(tail -n 5 "$WORK/$name.out" "$WORK/nodes/$name.log")"
done
metrics="$WORK/run/metrics.json"
log "run across hosts ($profile): hil-run exit 0 in $elapsed_ms ms, $(jq -r .steps "$metrics") steps," \
  "$(jq -r .steps_per_s "$metrics") steps/s, startup $(jq -r .startup_s "$metrics") s"

# The result: the in-process run's, byte for byte.
jq -e '.complete == true and .end_reason == "completed" and .mode == "distributed"' "$metrics" >/dev/null ||
  fail "metrics.json: not a completed distributed run: $(jq -c '{complete, end_reason}' "$metrics")"
cmp "$WORK/sim/timeseries.csv" "$WORK/run/timeseries.csv" ||
  fail "timeseries.csv differs from hil-sim's ($(rows "$WORK/run/timeseries.csv") rows vs $(rows "$WORK/sim/timeseries.csv"))"
steps=$(rows "$WORK/run/timeseries.csv")

# Separate hosts: every node was external, seen by the recorder with its own pid and hostname; the
# clock is hil-run's child on the clock's host.
for name in "${nodes[@]}"; do
  jq -e --arg n "$name" --arg host "${HOST_NS[$name]}" --argjson pid "${node_pid[$name]}" \
    '.processes[$n] | .external == true and .host == $host and .pid == $pid' "$metrics" >/dev/null ||
    fail "metrics.json processes.$name: $(jq -c --arg n "$name" '.processes[$n]' "$metrics"), expected host ${HOST_NS[$name]} pid ${node_pid[$name]}"
done
jq -e '.processes.clock.external == false and .processes.clock.exit_status == 0' "$metrics" >/dev/null ||
  fail "metrics.json processes.clock: $(jq -c .processes.clock "$metrics")"

# Each process logged its own address as its transport; the clock and the recorder the clock host's.
for name in "${nodes[@]}"; do
  grep -q "UDPv4 on ${HOST_ADDRESS[$name]}," "$WORK/nodes/$name.log" ||
    fail "$name.log does not name its transport on ${HOST_ADDRESS[$name]}: $(grep -m1 "transport" "$WORK/nodes/$name.log")"
done
for name in clock recorder; do
  grep -q "UDPv4 on ${HOST_ADDRESS[clock]}," "$WORK/run/$name.log" ||
    fail "$name.log does not name its transport on ${HOST_ADDRESS[clock]}: $(grep -m1 "transport" "$WORK/run/$name.log")"
done

# The data went over the links: every host sent and received at least one packet per step, except
# what the clock host sends: its clock grants steps in windows (docs/lockstep.md: with the default
# W = 4 a tick every second step) and its recorder's acks stay on the host, so at least one packet
# per two steps.
for name in "${hosts[@]}"; do
  tx=$(link_counter "$name" tx)
  rx=$(link_counter "$name" rx)
  log "host $name eth0: $tx packets sent, $rx received ($steps steps)"
  if [ "$name" != server ]; then
    min_tx=$steps
    [ "$name" = clock ] && min_tx=$((steps / 2))
    if [ "$tx" -lt "$min_tx" ] || [ "$rx" -lt "$steps" ]; then
      fail "host $name: only $tx packets sent, $rx received on eth0 for $steps steps: the traffic did not cross hosts"
    fi
  fi
  # No multicast: nothing sent, received or joined, no socket on the domain's multicast port.
  check_no_multicast "$name" "$domain"
done

# The discovery server was used, and no one was given a peer.
if [ "$profile" = discovery-server ]; then
  [ "$(link_counter server rx)" -gt 0 ] || fail "the discovery server received nothing"
  alive_server() { ! exited "$server_pid"; }
  alive_server || fail "the discovery server died: $(cat "$WORK/server.out")"
  for name in "${nodes[@]}"; do
    grep -q "discovery-server client of ${HOST_ADDRESS[server]}:$server_port" "$WORK/nodes/$name.log" ||
      fail "$name.log: not a client of the server"
  done
  if grep -q -- '--peer' "$WORK/launcher.out" "$WORK/run/hil-run.log"; then
    fail "a --peer in the discovery-server run"
  fi
fi

# Nothing left in /dev/shm: the UDP-only profiles open no shared memory at all.
left=$("$HIL_TEST_BIN/hil-shm-check" leftovers "$WORK/shm.before" --wait-s 3) ||
  fail "Fast DDS files in /dev/shm after the run: ${left//$'\n'/ }"
if [ ${#security[@]} -gt 0 ]; then
  grep -q "DDS Security (keystore $WORK/keystore)" "$WORK/run/clock.log" ||
    fail "the clock did not run with DDS Security: $(head -n 3 "$WORK/run/clock.log")"
  for name in "${nodes[@]}"; do
    grep -q "DDS Security" "$WORK/nodes/$name.log" || fail "$name did not run with DDS Security"
  done
  profile="$profile, DDS Security"
fi
pass "$(basename "$scenario") across 4 hosts ($profile$([ "$profile" = discovery-server ] && echo ", server on a 5th host")): == hil-sim, $steps steps in $elapsed_ms ms"
