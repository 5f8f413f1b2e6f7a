#include "hil/monitor/loop_tap.hpp"

#include "hil/common/node.hpp"

namespace hil::monitor {
namespace {

namespace hdds = hil::common::dds;

// Best effort, as every reader of the monitor (docs/monitor.md: a reliable reader that stops
// acknowledging makes a keep-last reliable writer block). The depth covers the real-time writers'.
hdds::QosPreset tap_qos() {
  hdds::QosPreset preset = hdds::per_step_qos(common::kRealtimeDataDepth);
  preset.reliable = false;
  return preset;
}

hdds::QosPreset tap_status_qos() {
  hdds::QosPreset preset = hdds::status_qos(64);
  preset.reliable = false;
  return preset;
}

}  // namespace

LoopTap::LoopTap(common::dds::Participant& participant, OnStep on_step)
    : on_step_(std::move(on_step)) {
  const auto qos = tap_qos();
  state_reader_ = participant.make_reader<hil::PlantState, hil::PlantStatePubSubType>(
      common::topics::kPlantState, qos, [this](const hil::PlantState& s, const hdds::SampleInfo&) {
        const auto fill = [&s](LoopSample& x) {
          x.gamma_rad = s.gamma_rad();
          x.theta_rad = s.theta_rad();
          x.q_radps = s.q_radps();
          x.alpha_rad = s.alpha_rad();
        };
        std::lock_guard<std::mutex> lock(mutex_);
        fill(latest_);
        latest_parts_ |= 1u << kState;
        if (Slot* slot = slot_for(s.stamp(), kState)) {
          fill(slot->sample);
          filled(*slot);
        }
      });
  diagnostics_reader_ =
      participant.make_reader<hil::ControllerDiagnostics, hil::ControllerDiagnosticsPubSubType>(
          common::topics::kDiagnostics, qos,
          [this](const hil::ControllerDiagnostics& s, const hdds::SampleInfo&) {
            // u and gamma_d from the diagnostics, as the recorder takes them (launcher/recorder).
            const auto fill = [&s](LoopSample& x) {
              x.gamma_d_rad = s.gamma_d_rad();
              x.u_rad = s.u_rad();
              x.zeta = s.zeta();
              x.nussbaum = s.nussbaum();
              x.delta_hat1 = s.delta_hat1();
              x.delta_hat2 = s.delta_hat2();
              x.delta_hat3 = s.delta_hat3();
              x.w1_norm = s.w1_norm();
              x.w2_norm = s.w2_norm();
              x.w3_norm = s.w3_norm();
              x.guard_flags = s.guard_flags();
            };
            std::lock_guard<std::mutex> lock(mutex_);
            fill(latest_);
            latest_.step = s.stamp().step();
            latest_.t_s = static_cast<double>(s.stamp().t_ns()) * 1e-9;
            latest_parts_ |= 1u << kDiagnostics;
            if (Slot* slot = slot_for(s.stamp(), kDiagnostics)) {
              fill(slot->sample);
              filled(*slot);
            }
          });
  output_reader_ = participant.make_reader<hil::ActuatorOutput, hil::ActuatorOutputPubSubType>(
      common::topics::kActuatorOutput, qos,
      [this](const hil::ActuatorOutput& s, const hdds::SampleInfo&) {
        std::lock_guard<std::mutex> lock(mutex_);
        latest_.delta_rad = s.delta_rad();
        latest_.actuator_status = s.status();
        latest_parts_ |= 1u << kOutput;
        if (Slot* slot = slot_for(s.stamp(), kOutput)) {
          slot->sample.delta_rad = s.delta_rad();
          slot->sample.actuator_status = s.status();
          filled(*slot);
        }
      });
  status_reader_ =
      participant.make_reader<hil::ParticipantStatus, hil::ParticipantStatusPubSubType>(
          common::topics::kStatus, tap_status_qos(),
          [this](const hil::ParticipantStatus& s, const hdds::SampleInfo&) {
            std::lock_guard<std::mutex> lock(status_mutex_);
            participants_[s.participant().to_string()] = s;
          });
  // Durable (reliable, transient local): the configuration of a run that started before the tap.
  config_reader_ = participant.make_reader<hil::RunConfig, hil::RunConfigPubSubType>(
      common::topics::kRunConfig, hdds::durable_qos(),
      [this](const hil::RunConfig& s, const hdds::SampleInfo&) {
        std::lock_guard<std::mutex> lock(status_mutex_);
        if (run_config_ && run_config_->run_id() != s.run_id()) participants_.clear();
        run_config_ = s;
      });
}

LoopTap::~LoopTap() {
  // The readers go first, so that no listener runs on a half-destroyed tap.
  config_reader_ = {};
  status_reader_ = {};
  output_reader_ = {};
  diagnostics_reader_ = {};
  state_reader_ = {};
}

LoopTap::Slot* LoopTap::slot_for(const hil::StepStamp& stamp, Part part) {
  if (stamp.run_id() != run_id_) {
    // A new run on the domain: follow it when the run configuration names it (or when there is
    // none yet); a straggler of the old run is ignored.
    std::uint64_t configured = 0;
    {
      std::lock_guard<std::mutex> lock(status_mutex_);
      if (run_config_) configured = run_config_->run_id();
    }
    if (configured != 0 && configured != stamp.run_id()) return nullptr;
    run_id_ = stamp.run_id();
    for (Slot& slot : slots_) slot = Slot{};
    emitted_any_ = false;
    newest_emitted_ = 0;
  }
  const std::uint64_t step = stamp.step();
  if (emitted_any_ && step <= newest_emitted_) return nullptr;  // too late: given up
  Slot& slot = slots_[step % kWindow];
  if (slot.step != step) {
    slot = Slot{};  // an older step that never completed (counted as dropped when passed)
    slot.step = step;
    slot.run_id = stamp.run_id();
    slot.sample.step = step;
    slot.sample.t_s = static_cast<double>(stamp.t_ns()) * 1e-9;
  }
  const unsigned bit = 1u << part;
  if ((slot.mask & bit) != 0) return nullptr;  // a duplicate
  slot.mask |= bit;
  return &slot;
}

void LoopTap::filled(Slot& slot) {
  if (slot.mask != (1u << kParts) - 1) return;
  const std::uint64_t step = slot.step;
  if (emitted_any_ && step > newest_emitted_ + 1) dropped_ += step - newest_emitted_ - 1;
  emitted_any_ = true;
  newest_emitted_ = step;
  ++joined_;
  if (on_step_) on_step_(slot.sample);
  slot = Slot{};
}

LoopSample LoopTap::latest(unsigned* parts) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (parts != nullptr) *parts = latest_parts_;
  return latest_;
}

std::map<std::string, hil::ParticipantStatus> LoopTap::participants() const {
  std::lock_guard<std::mutex> lock(status_mutex_);
  return participants_;
}

std::optional<hil::RunConfig> LoopTap::run_config() const {
  std::lock_guard<std::mutex> lock(status_mutex_);
  return run_config_;
}

}  // namespace hil::monitor
