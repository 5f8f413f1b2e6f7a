# shellcheck shell=bash
# shellcheck disable=SC2034  # SCENARIOS, EXIT_STATUS: for the scripts that source this
# Helpers of the separate-hosts tests (sourced). Each "host" is a network namespace of its own (and
# a UTS namespace, so its hostname differs too), linked by a veth pair to a bridge in a "switch"
# namespace; the addresses are 10.77.0.0/24, which exists only inside those namespaces. Every wait
# is bounded; on every exit path the processes are stopped (their process groups), the namespaces
# deleted (which deletes their veths and the bridge) and the Fast DDS files left in /dev/shm removed.
# Environment (set by CMake): HIL_BIN (build/bin), HIL_TEST_BIN (hil-shm-check), HIL_SOURCE_DIR.
set -euo pipefail
: "${HIL_BIN:?}" "${HIL_TEST_BIN:?}" "${HIL_SOURCE_DIR:?}"

# Namespaces need root (CI runs the tests as root); anyone else: skipped (ctest SKIP_RETURN_CODE).
# Under CI (CI=true: scripts/install-deps.sh, run as root) a skip would hide the test: a failure.
if [ "$(id -u)" -ne 0 ]; then
  if [ "${CI:-}" = true ]; then
    echo "FAIL (CI=true, no skip): the separate-hosts tests need root (ip netns, veth, bridge)" >&2
    exit 1
  fi
  echo "SKIP: the separate-hosts tests need root (ip netns, veth, bridge)" >&2
  exit 77
fi

# Nothing here may reach the machine's real network: run in a private network namespace (only lo).
# If this one has more than lo, re-run the script in a new one (CI already runs ctest inside one).
if ip -o link show | grep -qv ': lo:'; then
  if [ -n "${HIL_HOSTS_NETNS_REEXEC:-}" ]; then
    echo "FAIL: still not in a private network namespace: $(ip -o link show | cut -d: -f2 | tr '\n' ' ')" >&2
    exit 1
  fi
  export HIL_HOSTS_NETNS_REEXEC=1
  exec unshare -n bash -c 'ip link set lo up && exec bash "$@"' bash "$0" "$@"
fi
ip link set lo up

SCENARIOS="$HIL_SOURCE_DIR/scenarios"
WORK=$(mktemp -d "${TMPDIR:-/tmp}/hil-hosts.XXXXXX")
ID="$$"                       # unique per test run: namespace names
NS_PREFIX="hil-hosts-$ID"
SUBNET="10.77.0"
NAMESPACES=()                 # every namespace this test created (deleted on exit)
STARTED=()                    # pids (= process group ids, started with setsid)
declare -A HOST_ADDRESS=()    # host name -> its address
declare -A HOST_NS=()         # host name -> its namespace
TEST_OK=0
"$HIL_TEST_BIN/hil-shm-check" snapshot "$WORK/shm.before"

now_ns() { date +%s%N; }
ms_since() { echo $((($(now_ns) - $1) / 1000000)); }
log() { echo "[$(date +%H:%M:%S.%N | cut -c1-12)] $*" >&2; }
fail() {
  echo "FAIL: $*" >&2
  exit 1
}

# wait_until SECONDS CMD...: polls CMD every 20 ms until it succeeds; 1 on timeout.
wait_until() {
  local limit_ns=$(($(now_ns) + $(awk "BEGIN{printf \"%.0f\", $1 * 1e9}")))
  shift
  until "$@"; do
    [ "$(now_ns)" -lt "$limit_ns" ] || return 1
    sleep 0.02
  done
}

# exited PID: gone, or a zombie not reaped yet.
exited() {
  local state
  state=$(ps -o stat= -p "$1" 2>/dev/null) || return 0
  [[ $state == Z* ]]
}
group_gone() {
  local pid
  for pid in $(pgrep -g "$1" 2>/dev/null || true); do
    exited "$pid" || return 1
  done
}

# wait_exit PID SECONDS: waits for a child of this shell; sets EXIT_STATUS (124 on timeout, after
# killing its process group).
wait_exit() {
  local pid=$1 seconds=$2
  EXIT_STATUS=0
  if wait_until "$seconds" exited "$pid"; then
    wait "$pid" || EXIT_STATUS=$?
  else
    log "pid $pid still running after $seconds s: killing it"
    kill -KILL -- "-$pid" 2>/dev/null || true
    wait "$pid" 2>/dev/null || true
    EXIT_STATUS=124
  fi
}

# add_switch: the namespace holding the bridge every host is plugged into.
add_switch() {
  SWITCH_NS="$NS_PREFIX-switch"
  ip netns add "$SWITCH_NS"
  NAMESPACES+=("$SWITCH_NS")
  quiet_namespace "$SWITCH_NS"
  ip -n "$SWITCH_NS" link add br0 type bridge
  ip -n "$SWITCH_NS" link set br0 up
}

# No IPv6 (no router solicitations, neighbour discovery or MLD reports on the links): the only
# packets on the wire are the ones the test's processes send.
quiet_namespace() {
  ip netns exec "$1" sysctl -q -w net.ipv6.conf.all.disable_ipv6=1 \
    net.ipv6.conf.default.disable_ipv6=1
  ip -n "$1" link set lo up
}

# add_host NAME OCTET: namespace $NS_PREFIX-NAME with eth0 = $SUBNET.OCTET/24, plugged into the
# switch's bridge; nothing else (no default route).
add_host() {
  local name=$1 octet=$2 ns="$NS_PREFIX-$1"
  ip netns add "$ns"
  NAMESPACES+=("$ns")
  quiet_namespace "$ns"
  ip link add "hv$ID-$octet" type veth peer name "hp$ID-$octet"
  ip link set "hv$ID-$octet" netns "$ns"
  ip link set "hp$ID-$octet" netns "$SWITCH_NS"
  ip -n "$ns" link set "hv$ID-$octet" name eth0
  ip -n "$ns" addr add "$SUBNET.$octet/24" dev eth0
  ip -n "$ns" link set eth0 up
  ip -n "$SWITCH_NS" link set "hp$ID-$octet" master br0
  ip -n "$SWITCH_NS" link set "hp$ID-$octet" up
  HOST_ADDRESS[$name]="$SUBNET.$octet"
  HOST_NS[$name]="$ns"
}

# link_ready NAME: host NAME's eth0 is up and its switch port forwards (the links come up
# asynchronously; a minimal machine has no ping).
link_ready() {
  local octet=${HOST_ADDRESS[$1]##*.}
  [ "$(ip netns exec "${HOST_NS[$1]}" cat /sys/class/net/eth0/operstate 2>/dev/null)" = up ] &&
    [ "$(ip netns exec "$SWITCH_NS" cat "/sys/class/net/hp$ID-$octet/brport/state" 2>/dev/null)" = 3 ]
}
check_links() {
  local name
  for name in "$@"; do
    wait_until 5 link_ready "$name" || fail "host $name: link not up and forwarding within 5 s"
  done
}

# in_host NAME LOGNAME CMD...: runs CMD on host NAME (its network namespace, and a UTS namespace with
# hostname $NS_PREFIX-NAME) in its own session/process group, stdout+stderr to $WORK/LOGNAME.out.
# Sets LAST_PID.
in_host() {
  local name=$1 out=$2
  shift 2
  # shellcheck disable=SC2016  # expanded by that sh
  setsid ip netns exec "${HOST_NS[$name]}" unshare -u -- \
    sh -c 'hostname "$0" && exec "$@"' "${HOST_NS[$name]}" "$@" >"$WORK/$out.out" 2>&1 &
  LAST_PID=$!
  STARTED+=("$LAST_PID")
}

# ns_of PID: the network namespace inode of a process.
ns_of() { readlink "/proc/$1/ns/net"; }

# udp_sockets NAME: "address:port" of every UDP socket of host NAME's namespace, one a line
# (/proc/net/udp: the address is little-endian hex).
udp_sockets() {
  local local_address h
  ip netns exec "${HOST_NS[$1]}" cat /proc/net/udp >"$WORK/udp.raw"
  while read -r _ local_address _; do
    [ "$local_address" = local_address ] && continue
    h=${local_address%%:*}
    printf '%d.%d.%d.%d:%d\n' "$((16#${h:6:2}))" "$((16#${h:4:2}))" "$((16#${h:2:2}))" \
      "$((16#${h:0:2}))" "$((16#${local_address##*:}))"
  done <"$WORK/udp.raw"
}
# at_least_sockets NAME N: host NAME has at least N UDP sockets open.
at_least_sockets() { [ "$(udp_sockets "$1" | wc -l)" -ge "$2" ]; }

# check_sockets_own_address NAME: every UDP socket of host NAME is bound to its own address (none on
# 0.0.0.0, 127.0.0.1 or another host's address). Snapshot in $WORK/NAME.udp.
check_sockets_own_address() {
  local name=$1 bad
  udp_sockets "$name" | sort >"$WORK/$name.udp"
  [ -s "$WORK/$name.udp" ] || fail "host $name: no UDP socket open"
  bad=$(grep -v "^${HOST_ADDRESS[$name]//./\\.}:" "$WORK/$name.udp" || true)
  [ -z "$bad" ] || fail "host $name: UDP sockets not on its address ${HOST_ADDRESS[$name]}: ${bad//$'\n'/ }"
}

# link_counter NAME tx|rx: packets through host NAME's eth0.
link_counter() {
  ip netns exec "${HOST_NS[$1]}" cat "/sys/class/net/eth0/statistics/${2}_packets"
}

# ipext NAME KEY: a counter of /proc/net/netstat's IpExt line in host NAME's namespace.
ipext() {
  # shellcheck disable=SC2016  # awk's fields
  ip netns exec "${HOST_NS[$1]}" awk -v key="$2" '$1 == "IpExt:" {
      if (!seen) { for (i = 2; i <= NF; i++) col[$i] = i; seen = 1 } else print $col[key] }' \
    /proc/net/netstat
}

# check_no_multicast NAME DOMAIN: host NAME sent and received no IPv4 multicast packet, its
# interfaces joined no group but the kernel's own 224.0.0.1, and no socket has the RTPS multicast
# port of the domain (7400 + 250 d).
check_no_multicast() {
  local name=$1 domain=$2 out in groups port=$((7400 + 250 * $2))
  out=$(ipext "$name" OutMcastPkts)
  in=$(ipext "$name" InMcastPkts)
  if [ "$out" != 0 ] || [ "$in" != 0 ]; then
    fail "host $name: multicast packets sent $out, received $in"
  fi
  groups=$(ip netns exec "${HOST_NS[$name]}" cat /proc/net/igmp |
    grep -oE '^[[:space:]]+[0-9A-F]{8}' | awk '{print $1}' | grep -v '^010000E0$' || true)
  [ -z "$groups" ] || fail "host $name: joined multicast groups (hex): ${groups//$'\n'/ }"
  if grep -q ":$port\$" "$WORK/$name.udp"; then
    fail "host $name: a socket on the multicast port $port of domain $domain: $(grep ":$port\$" "$WORK/$name.udp")"
  fi
}

run_sim() { # run_sim SCENARIO OUT
  "$HIL_BIN/hil-sim" "$1" --out "$2" --no-figures >"$2.sim.out" 2>&1 ||
    fail "hil-sim $1: exit $? ($(tail -3 "$2.sim.out"))"
}
rows() { if [ -f "$1" ]; then echo $(($(wc -l <"$1") - 1)); else echo 0; fi; }

cleanup() {
  local status=$? pid ns left
  set +e
  for pid in "${STARTED[@]}"; do kill -TERM -- "-$pid" 2>/dev/null; done
  for pid in "${STARTED[@]}"; do
    wait_until 5 group_gone "$pid" || kill -KILL -- "-$pid" 2>/dev/null
    wait "$pid" 2>/dev/null
  done
  # A namespace goes away with its last process; deleting it takes its veth (and the bridge) along.
  for ns in "${NAMESPACES[@]}"; do ip netns del "$ns" 2>/dev/null || log "cannot delete namespace $ns"; done
  left=$(ip netns list 2>/dev/null | grep -o "^$NS_PREFIX-[a-z]*" || true)
  [ -z "$left" ] || log "namespaces left: ${left//$'\n'/ }"
  left=$("$HIL_TEST_BIN/hil-shm-check" leftovers "$WORK/shm.before" --remove --wait-s 2)
  [ -z "$left" ] || log "removed Fast DDS leftovers: ${left//$'\n'/ }"
  if [ "$status" -eq 0 ] && [ "$TEST_OK" -eq 1 ]; then
    rm -rf "$WORK"
  else
    log "test failed (status $status): work folder kept: $WORK"
    [ "$status" -ne 0 ] || status=1
  fi
  exit "$status"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

pass() {
  TEST_OK=1
  echo "PASS: $*"
  exit 0
}
