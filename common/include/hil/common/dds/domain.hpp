// Domain ids per run, so concurrent runs and test runs on one host do not cross-talk. A network
// namespace does not isolate /dev/shm: two runs in separate namespaces with the same domain id can
// still see each other's shared-memory ports, so each run needs its own domain id.
#pragma once

#include <cstdint>

namespace hil::common::dds {

inline constexpr int kRunDomainCount =
    200;  // run domains are 1..200; 0 stays the interactive default

// 1 + seed % 200.
int domain_id_for_seed(std::uint64_t seed);

// Takes domain `domain` for this process if no other process holds it: an exclusive flock on
// /tmp/hil-dds-domain-<domain>.lock, kept until this process exits (the kernel drops it on any
// exit, SIGKILL included). True if taken (or already held by this process).
bool try_lease_domain(int domain);

// A run domain no other process on this host holds, leased for this process's lifetime: the first
// of 1 + (getpid() + i) % 200 that try_lease_domain() takes (before, 1 + getpid() % 200 alone, and
// two test processes whose pids differ by 200 shared a domain). The same value on every call.
int domain_id_for_this_process();

}  // namespace hil::common::dds
