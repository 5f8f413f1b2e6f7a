// Domain ids per run, so concurrent runs and test runs on one host do not cross-talk. A network
// namespace does not isolate /dev/shm: two runs in separate namespaces with the same domain id can
// still see each other's shared-memory ports, so each run needs its own domain id.
#pragma once

#include <cstdint>
#include <memory>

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

// A participant id of `domain` on this host, held until the lease is destroyed (or the process
// exits, SIGKILL included): why the project picks participant ids instead of Fast DDS.
//
// Fast DDS 2.9.1 gives a new participant the lowest free id, so an id is reused as soon as its last
// holder is gone, and with it the shared-memory port that the id names (fastrtps_port<N>). A
// participant that wrote to the old holder keeps the old port segment mapped; when the new holder
// finds the port a zombie it removes the segment and creates a fresh one (fixed upstream in 2.14,
// eProsima/Fast-DDS#4728), and the old writers go on writing into the removed segment: the new
// participant hears nobody who knew its predecessor, although discovery (UDP) matches them. Only
// with the shared-memory transport (--shm, opt-in); a defence against a known upstream defect, not
// caught in the act here (docs/transports.md, "Participant ids").
//
// The lease hands out the ids 0..kMaxInitialPeersRange-1 in turn, per domain and host: a freed id
// comes back only after every other free one was handed out since. The turn is kept in
// /tmp/hil-dds-domain-<domain>.participants; each id is held by an open-file-description lock on
// one byte of that file.
class ParticipantIdLease {
 public:
  virtual ~ParticipantIdLease() = default;
  virtual int id() const = 0;
};

// The next free participant id of `domain` in turn, or nullptr when every id is held or the file
// cannot be used (the caller then leaves the id to Fast DDS). `ids` is the number of ids.
std::unique_ptr<ParticipantIdLease> lease_participant_id(int domain, int ids);

}  // namespace hil::common::dds
