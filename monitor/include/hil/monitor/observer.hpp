// How hil-monitor's read-only participant and readers are made, once for every command (watch,
// echo, hz, list, serve, the loop tap). docs/monitor.md says why.
#pragma once

#include <memory>

#include "hil/common/dds/participant.hpp"
#include "hil/framework/node.hpp"

namespace hil::monitor {

// The preset with best-effort delivery. A reliable writer waits (up to max_blocking_time, per
// write) for the slowest reliable reader once its keep-last history is full, so a reliable monitor
// that stops acknowledging can stall the loop (seen: the plant blocked after 256 samples to a
// monitor). A best-effort reader is never waited for; the monitor may lose a sample, the loop
// never does. (The run configuration stays durable: transient-local needs reliable.)
common::dds::QosPreset observer_qos(common::dds::QosPreset preset);

// Participant "monitor" on the project's transport profile (never a default-constructed QoS),
// without data-sharing: a data-sharing reader that joins and leaves a running loop once left the
// plant's other readers without state k (the run stalled at its step timeout); over the
// shared-memory transport a monitor's coming and going is only another reader's.
std::unique_ptr<common::dds::Participant> make_observer_participant(
    const common::NodeOptions& options);

}  // namespace hil::monitor
