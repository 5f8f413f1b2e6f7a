#!/usr/bin/env bash
# hil-monitor serve refuses bad input with a message and a non-zero exit: a bind address that is not
# this machine's, the wildcard, a non-address, a port out of range (all exit 2), and a port in use
# (exit 1, naming it). None of these reaches DDS; the port-in-use case runs a first server.
source "$(dirname "$0")/../distributed/lib.sh"
source "$(dirname "$0")/lease.sh"
lease_domain 227 232   # this test's domains: 227-232
domain=$DOMAIN
serve() { timeout 20 "$HIL_BIN/hil-monitor" --domain "$domain" serve "$@"; }

expect_refusal() {  # expect_refusal STATUS MESSAGE ARGS...
  local want=$1 message=$2
  shift 2
  serve "$@" >"$WORK/bad.out" 2>"$WORK/bad.err"
  local got=$?
  [ "$got" -eq "$want" ] || fail "serve $*: exit $got, expected $want ($(cat "$WORK/bad.err"))"
  grep -qF -- "$message" "$WORK/bad.err" || fail "serve $*: message '$(cat "$WORK/bad.err")' lacks '$message'"
  [ -s "$WORK/bad.out" ] && fail "serve $*: printed on stdout: $(cat "$WORK/bad.out")"
  return 0
}
# 192.0.2.1 is TEST-NET-1 (RFC 5737): never an address of this machine.
expect_refusal 2 "refused --bind 192.0.2.1: 192.0.2.1 is not an address of this machine" --bind 192.0.2.1 --port 0
expect_refusal 2 "0.0.0.0 would serve on every interface" --bind 0.0.0.0 --port 0
expect_refusal 2 ":: would serve on every interface" --bind :: --port 0
expect_refusal 2 "is not a numeric IPv4 or IPv6 address" --bind example.invalid --port 0
expect_refusal 2 "--port" --port 70000

start first "$HIL_BIN/hil-monitor" --domain "$domain" serve --port 0 --duration-s 60
first=$LAST_PID
url_line() { grep -m1 -E '^hil-monitor serve: http://127\.0\.0\.1:[0-9]+/$' "$WORK/first.out"; }
wait_until 15 url_line >/dev/null || fail "no URL line from the first server: $(cat "$WORK/first.out")"
port=$(url_line | sed -E 's#.*:([0-9]+)/$#\1#')
expect_refusal 1 "cannot listen on 127.0.0.1:$port: port $port is in use" --port "$port"
alive "$first" || fail "the first server died"
kill -TERM "$first"
wait_exit "$first" 10
[ "$EXIT_STATUS" -eq 130 ] || fail "first server on SIGTERM: exit $EXIT_STATUS, expected 130"
check_no_shm_leftovers
pass "serve refuses a foreign bind address, the wildcard (IPv4 and IPv6), a non-address, port 70000 (exit 2) and port $port in use (exit 1)"
