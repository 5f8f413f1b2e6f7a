// The options of a node's runtime (NodeRuntime, node.hpp): its command-line flags and the timing
// of the protocol. A header of its own, so that a program that only starts nodes or hosts one
// (hil-run builds its recorder's options) names them without linking the runtime (target
// hil_node_options: the plumbing of common/ only).
#pragma once

#include <chrono>

#include "hil/common/dds/transport.hpp"
#include "hil/common/process.hpp"

namespace hil::common {

// Timing of the protocol. Heartbeats every 100 ms; a peer silent for `peer_lost` is dead.
// The wait for the peers' endpoints has no timeout of its own: it lasts while the clock waits
// (hil-clock --wait-timeout-s, which ends it with TICK_STOP) and the clock's heartbeat comes, so
// one timeout governs every participant's wait. `match_timeout` is only a last bound.
struct NodeTiming {
  std::chrono::milliseconds heartbeat{100};
  std::chrono::milliseconds peer_lost{500};
  std::chrono::milliseconds config_timeout{15000};   // wait for the run configuration
  std::chrono::milliseconds match_timeout{3600000};  // last bound on the wait for the peers
};

// Command-line options of a node: the common flags plus the transport extras.
struct NodeOptions {
  CommonOptions common;
  dds::TransportExtras transport_extras;
  double config_timeout_s = 15.0;
};

}  // namespace hil::common
