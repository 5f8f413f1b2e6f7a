#include "hil/monitor/loop_tap.hpp"

namespace hil::monitor {

LoopTap::LoopTap(common::dds::Participant&, OnStep on_step) : on_step_(std::move(on_step)) {}
LoopTap::~LoopTap() = default;
std::map<std::string, hil::ParticipantStatus> LoopTap::participants() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return participants_;
}
std::optional<hil::RunConfig> LoopTap::run_config() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return run_config_;
}

}  // namespace hil::monitor
