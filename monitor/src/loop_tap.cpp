#include "hil/monitor/loop_tap.hpp"

#include <array>

#include "hil/framework/node.hpp"
#include "hil/monitor/observer.hpp"

namespace hil::monitor {

namespace hdds = hil::common::dds;

struct LoopTap::State {
  enum Part : unsigned { kState = 0, kDiagnostics, kOutput, kParts };
  static constexpr std::uint64_t kWindow = 64;  // steps held while their parts arrive
  struct Slot {
    std::uint64_t step = ~0ull;
    unsigned mask = 0;
    LoopSample sample;
  };

  // With mutex held: the slot of (run, step) with `part` not yet filled, or nullptr (another
  // run's sample, a duplicate, a step already given up, the tap closed).
  Slot* slot_for(const hil::StepStamp& stamp, Part part);
  void filled(Slot& slot);  // with mutex held: emits the step once its three parts are in

  OnStep on_step;
  bool closed = false;       // the tap is gone: callbacks do nothing (both mutexes guard it)
  mutable std::mutex mutex;  // the join and latest
  std::array<Slot, kWindow> slots;
  std::uint64_t run_id = 0;
  std::uint64_t newest_emitted = 0;
  bool emitted_any = false;
  LoopSample latest;
  unsigned latest_parts = 0;
  std::uint64_t joined = 0, dropped = 0;

  mutable std::mutex status_mutex;  // participants and run_config
  std::map<std::string, hil::ParticipantStatus> participants;
  std::optional<hil::RunConfig> run_config;
};

LoopTap::LoopTap(common::dds::Participant& participant, OnStep on_step)
    : state_(std::make_shared<State>()) {
  state_->on_step = std::move(on_step);
  // The depth covers the real-time writers'.
  const auto qos = observer_qos(hdds::per_step_qos(common::kRealtimeDataDepth));
  const std::shared_ptr<State> shared = state_;
  state_reader_ = participant.make_reader<hil::PlantState, hil::PlantStatePubSubType>(
      common::topics::kPlantState, qos,
      [shared](const hil::PlantState& s, const hdds::SampleInfo&) {
        const auto fill = [&s](LoopSample& x) {
          x.gamma_rad = s.gamma_rad();
          x.theta_rad = s.theta_rad();
          x.q_radps = s.q_radps();
          x.alpha_rad = s.alpha_rad();
        };
        std::lock_guard<std::mutex> lock(shared->mutex);
        if (shared->closed) return;
        fill(shared->latest);
        shared->latest_parts |= 1u << State::kState;
        if (State::Slot* slot = shared->slot_for(s.stamp(), State::kState)) {
          fill(slot->sample);
          shared->filled(*slot);
        }
      });
  diagnostics_reader_ =
      participant.make_reader<hil::ControllerDiagnostics, hil::ControllerDiagnosticsPubSubType>(
          common::topics::kDiagnostics, qos,
          [shared](const hil::ControllerDiagnostics& s, const hdds::SampleInfo&) {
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
            std::lock_guard<std::mutex> lock(shared->mutex);
            if (shared->closed) return;
            fill(shared->latest);
            shared->latest.step = s.stamp().step();
            shared->latest.t_s = static_cast<double>(s.stamp().t_ns()) * 1e-9;
            shared->latest_parts |= 1u << State::kDiagnostics;
            if (State::Slot* slot = shared->slot_for(s.stamp(), State::kDiagnostics)) {
              fill(slot->sample);
              shared->filled(*slot);
            }
          });
  output_reader_ = participant.make_reader<hil::ActuatorOutput, hil::ActuatorOutputPubSubType>(
      common::topics::kActuatorOutput, qos,
      [shared](const hil::ActuatorOutput& s, const hdds::SampleInfo&) {
        if ((s.status() & 16u) != 0u) return;  // the actuator's safe state: not a step's output
        std::lock_guard<std::mutex> lock(shared->mutex);
        if (shared->closed) return;
        shared->latest.delta_rad = s.delta_rad();
        shared->latest.actuator_status = s.status();
        shared->latest_parts |= 1u << State::kOutput;
        if (State::Slot* slot = shared->slot_for(s.stamp(), State::kOutput)) {
          slot->sample.delta_rad = s.delta_rad();
          slot->sample.actuator_status = s.status();
          shared->filled(*slot);
        }
      });
  status_reader_ =
      participant.make_reader<hil::ParticipantStatus, hil::ParticipantStatusPubSubType>(
          common::topics::kStatus, observer_qos(hdds::status_qos(64)),
          [shared](const hil::ParticipantStatus& s, const hdds::SampleInfo&) {
            std::lock_guard<std::mutex> lock(shared->status_mutex);
            if (!shared->closed) shared->participants[s.participant().to_string()] = s;
          });
  // Durable (reliable, transient local): the configuration of a run that started before the tap.
  config_reader_ = participant.make_reader<hil::RunConfig, hil::RunConfigPubSubType>(
      common::topics::kRunConfig, hdds::durable_qos(),
      [shared](const hil::RunConfig& s, const hdds::SampleInfo&) {
        std::lock_guard<std::mutex> lock(shared->status_mutex);
        if (shared->closed) return;
        if (shared->run_config && shared->run_config->run_id() != s.run_id()) {
          shared->participants.clear();
        }
        shared->run_config = s;
      });
}

LoopTap::~LoopTap() {
  std::lock_guard<std::mutex> lock(state_->mutex);
  std::lock_guard<std::mutex> status_lock(state_->status_mutex);
  state_->closed = true;
  state_->on_step = nullptr;  // it may refer to the owner's objects, which go next
}

LoopTap::State::Slot* LoopTap::State::slot_for(const hil::StepStamp& stamp, Part part) {
  if (stamp.run_id() != run_id) {
    // A new run on the domain: follow it when the run configuration names it (or when there is
    // none yet); a straggler of the old run is ignored.
    std::uint64_t configured = 0;
    {
      std::lock_guard<std::mutex> lock(status_mutex);
      if (run_config) configured = run_config->run_id();
    }
    if (configured != 0 && configured != stamp.run_id()) return nullptr;
    run_id = stamp.run_id();
    for (Slot& slot : slots) slot = Slot{};
    emitted_any = false;
    newest_emitted = 0;
  }
  const std::uint64_t step = stamp.step();
  if (emitted_any && step <= newest_emitted) return nullptr;  // too late: given up
  Slot& slot = slots[step % kWindow];
  if (slot.step != step) {
    slot = Slot{};  // an older step that never completed (counted as dropped when passed)
    slot.step = step;
    slot.sample.run_id = stamp.run_id();
    slot.sample.step = step;
    slot.sample.t_s = static_cast<double>(stamp.t_ns()) * 1e-9;
  }
  const unsigned bit = 1u << part;
  if ((slot.mask & bit) != 0) return nullptr;  // a duplicate
  slot.mask |= bit;
  return &slot;
}

void LoopTap::State::filled(Slot& slot) {
  if (slot.mask != (1u << kParts) - 1) return;
  const std::uint64_t step = slot.step;
  if (emitted_any && step > newest_emitted + 1) dropped += step - newest_emitted - 1;
  emitted_any = true;
  newest_emitted = step;
  ++joined;
  if (on_step) on_step(slot.sample);
  slot = Slot{};
}

LoopSample LoopTap::latest(unsigned* parts) const {
  std::lock_guard<std::mutex> lock(state_->mutex);
  if (parts != nullptr) *parts = state_->latest_parts;
  return state_->latest;
}

std::uint64_t LoopTap::steps_joined() const {
  std::lock_guard<std::mutex> lock(state_->mutex);
  return state_->joined;
}

std::uint64_t LoopTap::steps_dropped() const {
  std::lock_guard<std::mutex> lock(state_->mutex);
  return state_->dropped;
}

std::map<std::string, hil::ParticipantStatus> LoopTap::participants() const {
  std::lock_guard<std::mutex> lock(state_->status_mutex);
  return state_->participants;
}

std::optional<hil::RunConfig> LoopTap::run_config() const {
  std::lock_guard<std::mutex> lock(state_->status_mutex);
  return state_->run_config;
}

}  // namespace hil::monitor
