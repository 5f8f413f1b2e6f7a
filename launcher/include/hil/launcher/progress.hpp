// What hil-run tells while a run goes: what it waits for before step 0, and the progress line.
#pragma once

#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "hil/recorder/peer_status.hpp"

namespace hil::launcher {

// Before step 0: the participants the run waits for, as hil-run logs it ("waiting for ..."), or ""
// if it waits for none. The missing ones (not seen, or not READY for a reason of their own) first;
// those that only wait for their peers' endpoints (STARTING, "waiting for ...") after them.
// `nodes` are the nodes of the run, `expect` the --expect participants, `external` the --external
// nodes; `domain` is named for an external participant not seen.
std::string waiting_report(const std::map<std::string, recorder::PeerStatus>& peers,
                           const std::vector<std::string>& nodes,
                           const std::vector<std::string>& expect,
                           const std::set<std::string>& external, int domain);

// The progress line on stderr ("sim 1.234 / 10.000 s   950 steps/s   ETA 9.2 s"), its rate
// smoothed over updates.
class ProgressLine {
 public:
  ProgressLine(std::uint64_t steps, double dt_s) : steps_(steps), dt_s_(dt_s) {}
  // The line after `done` steps at `now_ns` (monotonic), without the terminal's control codes.
  std::string update(std::uint64_t done, std::int64_t now_ns);

 private:
  std::uint64_t steps_;
  double dt_s_;
  std::uint64_t rate_steps_ = 0;
  std::int64_t rate_ns_ = 0;
  double rate_ = 0;
};

}  // namespace hil::launcher
