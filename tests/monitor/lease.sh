# A DDS domain for one monitor test (sourced after ../distributed/lib.sh). A network namespace does
# not isolate /dev/shm, so two runs on the same domain id cross-talk through their shared-memory
# ports even from separate namespaces (common/include/hil/common/dds/domain.hpp). ctest's RUN_SERIAL
# keeps the monitor tests apart from each other, but not from another ctest, or a hil-run that picks
# its own domain, on the same machine: a random pick in a fixed range could land on a domain in use.
#
# lease_domain FIRST LAST: sets DOMAIN to a domain in FIRST..LAST (tried from a random one on) that
# has no Fast DDS shared-memory port in /dev/shm and that this shell can lease: the lease of
# domain.hpp, an exclusive flock on /tmp/hil-dds-domain-N.lock, which hil-run and every process that
# picks its own domain honour. The lock's descriptor stays open in this shell (and the processes it
# starts), so the lease lasts until the test has exited. Fails the test if every domain is taken.
lease_domain() {
  local first=$1 last=$2
  local n=$((last - first + 1))
  local offset=$((RANDOM % n)) i d
  for ((i = 0; i < n; i++)); do
    d=$((first + (offset + i) % n))
    # RTPS ports of domain d: 7400 + 250 d + offset, offset < 250 (as launcher::pick_free_domain).
    if ls /dev/shm 2>/dev/null | sed -n 's/^fastrtps_port\([0-9][0-9]*\).*/\1/p' |
      awk -v d="$d" '$1 >= 7400 + 250 * d && $1 < 7650 + 250 * d { found = 1 } END { exit !found }'; then
      continue
    fi
    exec {DOMAIN_LEASE_FD}>>"/tmp/hil-dds-domain-$d.lock" || continue
    if flock -n "$DOMAIN_LEASE_FD"; then
      DOMAIN=$d
      return 0
    fi
    exec {DOMAIN_LEASE_FD}>&-
  done
  fail "no free DDS domain in $first..$last (every one has shared-memory ports or is leased)"
}
