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
// 1 + getpid() % 200: a different domain for each concurrently running test process.
int domain_id_for_this_process();

}  // namespace hil::common::dds
