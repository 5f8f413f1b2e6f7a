#include "hil/monitor/observer.hpp"

namespace hil::monitor {

common::dds::QosPreset observer_qos(common::dds::QosPreset preset) {
  preset.reliable = false;
  return preset;
}

std::unique_ptr<common::dds::Participant> make_observer_participant(
    const common::NodeOptions& options) {
  common::dds::TransportOptions transport =
      common::dds::transport_from(options.common, options.transport_extras);
  transport.data_sharing = false;
  return std::make_unique<common::dds::Participant>(transport, options.common.domain_id, "monitor");
}

}  // namespace hil::monitor
