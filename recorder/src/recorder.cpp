#include "hil/recorder/recorder.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <thread>

#include "hil/common/step.hpp"
#include "hil/recorder/record_fields.hpp"

namespace hil::recorder {
namespace {

const char* topic_name(unsigned topic) {
  switch (topic) {
    case 0:
      return common::topics::kPlantState;
    case 1:
      return common::topics::kActuatorOutput;
    default:
      return common::topics::kDiagnostics;
  }
}

bool finite(std::initializer_list<double> values) {
  for (const double value : values) {
    if (!std::isfinite(value)) return false;
  }
  return true;
}

}  // namespace

Recorder::Recorder(common::NodeRuntime& runtime, const common::Scenario& scenario,
                   const std::string& run_dir, RecorderOptions options)
    : runtime_(runtime),
      options_(std::move(options)),
      scenario_(scenario),
      dt_ns_(scenario.dt_ns()),
      steps_(scenario.steps()),
      series_(std::make_unique<common::TimeSeriesWriter>(run_dir + "/timeseries.csv")),
      metrics_(scenario) {
  auto& participant = runtime_.participant();
  auto qos = common::dds::per_step_qos(kRecorderReaderDepth);
  qos.reliable = options_.reliable;
  state_reader_ = participant.make_reader<hil::PlantState, hil::PlantStatePubSubType>(
      common::topics::kPlantState, qos,
      [this](const hil::PlantState& s, const common::dds::SampleInfo& info) {
        if (!runtime_.accept_writer(common::topics::kPlantState, info)) return;
        if (options_.on_state) options_.on_state(s, info);
        if (!finite({s.gamma_rad(), s.theta_rad(), s.q_radps(), s.alpha_rad(), s.d_w_radps(),
                     s.d_n_radps2()})) {
          runtime_.reject(common::topics::kPlantState, info, common::RejectReason::kValue,
                          "non-finite state at step " + std::to_string(s.stamp().step()));
          return;
        }
        std::lock_guard<std::mutex> lock(mutex_);
        if (Slot* slot = admit(kState, s.stamp(), info)) {
          slot->state = s;
          complete_steps();
        }
      });
  output_reader_ = participant.make_reader<hil::ActuatorOutput, hil::ActuatorOutputPubSubType>(
      common::topics::kActuatorOutput, qos,
      [this](const hil::ActuatorOutput& s, const common::dds::SampleInfo& info) {
        if (!runtime_.accept_writer(common::topics::kActuatorOutput, info)) return;
        if (options_.on_output) options_.on_output(s, info);
        // The actuator's safe command at the end of the run (status bit 16): not a step's output.
        if ((s.status() & 16u) != 0u) return;
        if (!finite({s.delta_rad(), s.u_rad()})) {
          runtime_.reject(common::topics::kActuatorOutput, info, common::RejectReason::kValue,
                          "non-finite output at step " + std::to_string(s.stamp().step()));
          return;
        }
        std::lock_guard<std::mutex> lock(mutex_);
        if (Slot* slot = admit(kOutput, s.stamp(), info)) {
          slot->output = s;
          complete_steps();
        }
      });
  // Diagnostics carry u and gamma_d too (the command and the reference of the step), so the
  // recorder reads three topics, not five: on two cores every delivery costs the loop CPU time.
  // They may legitimately hold non-finite law internals (guard bit 4): recorded as they are, as the
  // in-process runner does; u and gamma_d must be finite.
  diagnostics_reader_ =
      participant.make_reader<hil::ControllerDiagnostics, hil::ControllerDiagnosticsPubSubType>(
          common::topics::kDiagnostics, qos,
          [this](const hil::ControllerDiagnostics& s, const common::dds::SampleInfo& info) {
            if (!runtime_.accept_writer(common::topics::kDiagnostics, info)) return;
            if (options_.on_diagnostics) options_.on_diagnostics(s, info);
            if (!finite({s.u_rad(), s.gamma_d_rad()})) {
              runtime_.reject(
                  common::topics::kDiagnostics, info, common::RejectReason::kValue,
                  "non-finite u or gamma_d at step " + std::to_string(s.stamp().step()));
              return;
            }
            std::lock_guard<std::mutex> lock(mutex_);
            if (Slot* slot = admit(kDiagnostics, s.stamp(), info)) {
              slot->diagnostics = s;
              complete_steps();
            }
          });
  status_reader_ =
      participant.make_reader<hil::ParticipantStatus, hil::ParticipantStatusPubSubType>(
          common::topics::kStatus, common::dds::status_qos(64),
          [this](const hil::ParticipantStatus& s, const common::dds::SampleInfo& info) {
            // The summary of the run describes the run's participants, not whoever says so.
            if (!runtime_.from_role_holder(s.participant().to_string(), info)) return;
            on_status(s);
          });
}

Recorder::~Recorder() = default;

Recorder::Slot* Recorder::admit(Topic topic, const hil::StepStamp& stamp,
                                const common::dds::SampleInfo& info) {
  const char* name = topic_name(topic);
  if (!series_) return nullptr;  // closed
  if (rig_topic_[topic]) {
    const bool have = (latest_.mask & (1u << topic)) != 0;
    std::uint64_t last = 0;
    if (have) {
      last = topic == kState    ? latest_.state.stamp().step()
             : topic == kOutput ? latest_.output.stamp().step()
                                : latest_.diagnostics.stamp().step();
    }
    if (!runtime_.accept_rig_stamp(stamp, name, info,
                                   have ? std::optional<std::uint64_t>(last) : std::nullopt)) {
      return nullptr;
    }
    latest_.mask |= 1u << topic;
    return &latest_;
  }
  if (!runtime_.accept_stamp(stamp, name, info, std::nullopt)) return nullptr;
  const std::uint64_t step = stamp.step();
  const std::uint64_t next = next_step_.load();
  if (step >= steps_ && step < steps_ + kWindow) {
    // e.g. the plant's state after the last step (real time): in flight, used by nobody
    return nullptr;
  }
  // The writer was checked first (NodeRuntime::accept_writer): only the run's participant of the
  // topic's role gets here.
  if (!options_.reliable && step < steps_) {
    // Best effort: a step already given up is not a bad sample, only a late one; a step beyond
    // the window gives up the oldest ones (their samples were lost while this one came).
    if (step < next) return nullptr;
    if (step >= next + kWindow) skip_to(step - kWindow + 1);
    latest_step_[topic] = std::max(latest_step_[topic], static_cast<std::int64_t>(step));
  }
  const std::uint64_t first = next_step_.load();
  if (step < first || step >= first + kWindow || step >= steps_) {
    runtime_.reject(name, info, common::RejectReason::kStep,
                    "step " + std::to_string(step) + " outside [" + std::to_string(first) + ", " +
                        std::to_string(first + kWindow) + ")");
    return nullptr;
  }
  Slot& slot = slots_[step % kWindow];
  if (slot.step != step) {
    slot.step = step;
    slot.mask = 0;
  }
  const unsigned bit = 1u << topic;
  if ((slot.mask & bit) != 0) {
    runtime_.reject(name, info, common::RejectReason::kDuplicate,
                    "second sample for step " + std::to_string(step));
    return nullptr;
  }
  slot.mask |= bit;
  if (topic == kState) {
    state_through_ = std::max(state_through_, static_cast<std::int64_t>(step));
  } else {
    runtime_.note_granted(step);  // the actuator or controller computed it: it was granted
  }
  return &slot;
}

void Recorder::complete_steps() {
  record_complete_steps();
  if (!await_plant_) return;  // every recorded step was acknowledged as it was written
  // Done through k: row k written and state k + 1 here (cumulative: only the latest is sent). The
  // plant integrates nothing in the last step (no state N): once every row is written, the run is.
  const auto recorded = static_cast<std::int64_t>(next_step_.load());
  const std::int64_t through = recorded == static_cast<std::int64_t>(steps_)
                                   ? recorded - 1
                                   : std::min(recorded - 1, state_through_ - 1);
  if (through <= acked_through_) return;
  acked_through_ = through;
  runtime_.ack(static_cast<std::uint64_t>(through), last_write_ns_);
}

void Recorder::record_complete_steps() {
  unsigned stepped = 0, rigs = 0;  // topics used by step, and rigs' topics used as the latest
  for (unsigned topic = 0; topic < kTopicCount; ++topic)
    (rig_topic_[topic] ? rigs : stepped) |= 1u << topic;
  if (stepped == 0) return;  // every producer a rig: no step to assign a row to
  while (series_) {
    const std::uint64_t k = next_step_.load();
    Slot& slot = slots_[k % kWindow];
    if ((latest_.mask & rigs) != rigs) return;
    if (slot.step != k || (slot.mask & stepped) != stepped) {
      if (options_.reliable) return;
      // Best effort: step k is given up once every topic that lacks it has delivered a later step.
      const unsigned have = slot.step == k ? slot.mask : 0u;
      for (unsigned topic = 0; topic < kTopicCount; ++topic) {
        const unsigned bit = 1u << topic;
        if ((stepped & bit) != 0 && (have & bit) == 0 &&
            latest_step_[topic] <= static_cast<std::int64_t>(k)) {
          return;  // its sample may still come
        }
      }
      skip_to(k + 1);
      continue;
    }
    if (options_.step_ready && !options_.step_ready(k)) return;
    const std::int64_t start_ns = common::monotonic_ns();
    // Every column from the sample of the topic the table names (record_fields.hpp); the same
    // quantities hil-sim's runner takes from the cores (sim/src/in_process_runner.cpp).
    const auto& x = rig_topic_[kState] ? latest_.state : slot.state;
    const auto& diag = rig_topic_[kDiagnostics] ? latest_.diagnostics : slot.diagnostics;
    const auto& output = rig_topic_[kOutput] ? latest_.output : slot.output;
    common::StepRecord& r = record_;
#define HIL_FROM_stamp(column, field)
#define HIL_FROM_plant_state(column, field) r.column = x.field();
#define HIL_FROM_actuator_output(column, field) r.column = output.field();
#define HIL_FROM_diagnostics(column, field) r.column = diag.field();
#define HIL_FROM_TOPIC(column, type, unit, topic, field, ...) HIL_FROM_##topic(column, field)
    HIL_RECORD_FIELDS(HIL_FROM_TOPIC)
#undef HIL_FROM_TOPIC
#undef HIL_FROM_diagnostics
#undef HIL_FROM_actuator_output
#undef HIL_FROM_plant_state
#undef HIL_FROM_stamp
    r.step = k;
    r.t_s = common::step_time_s(k, dt_ns_);
    try {
      series_->write(r);
    } catch (const std::exception& e) {
      write_error_ = e.what();
      runtime_.fail(std::string("recorder: cannot write the time series: ") + e.what());
      return;
    }
    metrics_.add(r);
    slot.mask = 0;
    slot.step = ~0ull;
    recorded_.fetch_add(1);
    next_step_.store(k + 1);
    last_step_ns_.store(common::monotonic_ns());
    runtime_.set_last_step(k);
    last_write_ns_ = common::monotonic_ns() - start_ns;
    if (!await_plant_) runtime_.ack(k, last_write_ns_);
  }
}

void Recorder::skip_to(std::uint64_t step) {
  const std::uint64_t next = next_step_.load();
  if (step <= next) return;
  for (Slot& slot : slots_) {
    if (slot.step != ~0ull && slot.step < step) {
      slot.step = ~0ull;
      slot.mask = 0;
    }
  }
  missing_.fetch_add(step - next);
  next_step_.store(step);
}

void Recorder::poll() {
  std::lock_guard<std::mutex> lock(mutex_);
  complete_steps();
}

void Recorder::on_status(const hil::ParticipantStatus& status) {
  std::lock_guard<std::mutex> lock(peers_mutex_);
  PeerStatus& peer = peers_[status.participant().to_string()];
  peer.state = status.state();
  peer.run_id = status.run_id();
  peer.last_step = status.last_step();
  peer.rejected = status.rejected_samples();
  peer.rejected_by_reason.clear();
  for (const auto& count : status.rejected_by_reason()) {
    peer.rejected_by_reason[count.reason().to_string()] = count.count();
  }
  peer.foreign_writers = status.foreign_writers();
  peer.incompatible_qos = status.incompatible_qos();
  peer.pid = status.pid();
  peer.host = status.host().to_string();
  peer.message = status.message().to_string();
  peer.seen_ns = common::monotonic_ns();
  peer.mode = status.mode();
  peer.overruns = status.overruns();
  peer.compute = status.compute();
  peer.tick_jitter = status.tick_jitter();
  peer.state_to_delta = status.state_to_delta();
  peer.input_age = status.input_age();
  peer.stale_inputs = status.stale_inputs();
  peer.input_max_age_ns = status.input_max_age_ns();
  peer.overruns_by_participant.clear();
  for (const auto& count : status.overruns_by_participant()) {
    peer.overruns_by_participant[count.participant().to_string()] = count.overruns();
  }
}

std::string Recorder::describe_pending() const {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::uint64_t k = next_step_.load();
  if (k >= steps_) return "";
  const Slot& slot = slots_[k % kWindow];
  std::string has, lacks;
  for (unsigned topic = 0; topic < kTopicCount; ++topic) {
    const bool present = rig_topic_[topic] ? (latest_.mask & (1u << topic)) != 0
                                           : slot.step == k && (slot.mask & (1u << topic)) != 0;
    std::string& list = present ? has : lacks;
    list += (list.empty() ? "" : ", ") + std::string(topic_name(topic));
  }
  std::uint64_t buffered = 0;
  for (const Slot& s : slots_) buffered += s.step != ~0ull && s.step > k ? 1 : 0;
  return "recorder at step " + std::to_string(k) + ": has " + (has.empty() ? "nothing" : has) +
         "; lacks " + (lacks.empty() ? "nothing" : lacks) + "; " + std::to_string(buffered) +
         " later step(s) buffered";
}

std::map<std::string, PeerStatus> Recorder::peers() const {
  std::lock_guard<std::mutex> lock(peers_mutex_);
  return peers_;
}

void Recorder::flush() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (series_) series_->flush();
}

void Recorder::close() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (series_) {
    series_->flush();
    series_.reset();
  }
}

int Recorder::run(std::string& error) {
  try {
    if (runtime_.run_id() == 0) runtime_.accept_run_config();  // else the caller accepted it
    std::lock_guard<std::mutex> lock(mutex_);
    rig_topic_[kState] = runtime_.free_running(common::names::kPlant);
    rig_topic_[kOutput] = runtime_.free_running(common::names::kActuator);
    rig_topic_[kDiagnostics] = runtime_.free_running(common::names::kController);
    // Lockstep with a grant window: the plant does not acknowledge (RunConfig.acknowledging), so
    // this recorder's ack of k also says the plant finished step k: it waits for state k + 1.
    bool plant_required = false, plant_acknowledges = false;
    for (const auto& who : runtime_.run_config().required())
      plant_required = plant_required || who.to_string() == common::names::kPlant;
    for (const auto& who : runtime_.run_config().acknowledging())
      plant_acknowledges = plant_acknowledges || who.to_string() == common::names::kPlant;
    await_plant_ = plant_required && !plant_acknowledges && !runtime_.realtime();
  } catch (const common::RunRefused& e) {
    error = e.what();
    return common::kExitUsage;
  } catch (const std::exception& e) {
    error = e.what();
    return common::Shutdown::requested() ? common::kExitInterrupted : common::kExitFailure;
  }
  // Only TICK_STEP 0 (from hil/clock/control): the start, for the startup time and the wall time.
  runtime_.subscribe_ticks(
      [this](const hil::ClockTick& tick) {
        last_tick_.store(tick.stamp().step());
        if (tick.stamp().step() == 0) {
          std::int64_t expected = 0;
          tick0_ns_.compare_exchange_strong(expected, common::monotonic_ns());
        }
      },
      /*every_step=*/false);  // the recorder steps on the samples; it needs only the start
  // READY only once the writers of all three topics are matched: a reliable volatile writer does
  // not deliver to a reader it has not matched yet. The wait lasts as long as the clock's (its
  // TICK_STOP ends it), bounded by the runtime's match timeout.
  for (const char* role :
       {common::names::kPlant, common::names::kActuator, common::names::kController}) {
    runtime_.require_role(role);
  }
  runtime_.set_peer_check([this]() -> std::string {
    std::string missing;
    auto add = [&](const char* who, const char* topic, std::size_t matched) {
      if (matched == 0)
        missing += (missing.empty() ? "" : ", ") + std::string(who) + " writing " + topic;
    };
    add("plant", common::topics::kPlantState, state_reader_.matched_count());
    add("actuator", common::topics::kActuatorOutput, output_reader_.matched_count());
    add("controller", common::topics::kDiagnostics, diagnostics_reader_.matched_count());
    return missing;
  });
  runtime_.wait_for_peers();
  if (common::Shutdown::requested() && !runtime_.ended()) {
    error = "interrupted while waiting for the writers";
  }
  const int status = runtime_.wait_for_end();
  if (status != common::kExitOk && error.empty()) {
    std::lock_guard<std::mutex> lock(mutex_);
    error = write_error_;
  }
  return status;
}

}  // namespace hil::recorder
