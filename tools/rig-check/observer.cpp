#include "observer.hpp"

#include <cmath>
#include <stdexcept>

#include <fastdds/rtps/participant/ParticipantDiscoveryInfo.h>
#include <fastdds/rtps/writer/WriterDiscoveryInfo.h>
#include <spdlog/fmt/fmt.h>
#include <fastdds/dds/core/status/BaseStatus.hpp>
#include <fastdds/dds/core/status/StatusMask.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>

#include "hil/ActuatorCommandPubSubTypes.h"
#include "hil/ActuatorOutputPubSubTypes.h"
#include "hil/ClockTickPubSubTypes.h"
#include "hil/ControllerDiagnosticsPubSubTypes.h"
#include "hil/ParticipantStatusPubSubTypes.h"
#include "hil/PlantStatePubSubTypes.h"
#include "hil/ReferencePubSubTypes.h"
#include "hil/RunConfigPubSubTypes.h"
#include "hil/actuator/stages.hpp"
#include "hil/common/enum_names.hpp"
#include "hil/framework/node.hpp"
#include "hil/monitor/observer.hpp"

namespace hil::rig_check {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;
namespace hdds = hil::common::dds;
namespace topics = hil::common::topics;
namespace names = hil::common::names;
using hil::common::monotonic_ns;

const char* role_name(Role role) {
  static constexpr hil::common::EnumName<Role> kNames[] = {{Role::kPlant, names::kPlant},
                                                           {Role::kActuator, names::kActuator},
                                                           {Role::kController, names::kController}};
  return hil::common::name_of(role, kNames, "?");
}

std::optional<Role> parse_role(const std::string& name) {
  for (const Role role : {Role::kPlant, Role::kActuator, Role::kController}) {
    if (name == role_name(role)) return role;
  }
  return std::nullopt;
}

namespace {

constexpr double kHalfPi = 3.14159265358979323846 / 2.0;
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

// The consumers' checks on a value (participants/plant, participants/controller,
// participants/actuator, the recorder): finite, and for an angle within +-90 deg. Appends the first
// problem to `why`.
void finite(std::string& why, const char* field, double value) {
  if (why.empty() && !std::isfinite(value)) why = fmt::format("{} is {}", field, value);
}
void angle(std::string& why, const char* field, double value) {
  finite(why, field, value);
  if (why.empty() && std::fabs(value) > kHalfPi) {
    why =
        fmt::format("{} {:.6g} rad ({:.4g} deg) beyond +-90 deg", field, value, value * kRadToDeg);
  }
}

std::string check(const hil::PlantState& s) {
  std::string why;
  angle(why, "gamma_rad", s.gamma_rad());
  angle(why, "theta_rad", s.theta_rad());
  angle(why, "alpha_rad", s.alpha_rad());
  // The controller bounds q by the same number, pi/2 rad/s (participants/controller: kMaxAngleRad).
  finite(why, "q_radps", s.q_radps());
  if (why.empty() && std::fabs(s.q_radps()) > kHalfPi) {
    why = fmt::format("q_radps {:.6g} rad/s beyond the controller's +-pi/2 rad/s", s.q_radps());
  }
  finite(why, "d_w_radps", s.d_w_radps());  // the recorder rejects any non-finite field
  finite(why, "d_n_radps2", s.d_n_radps2());
  return why;
}
std::string check(const hil::ActuatorOutput& s) {
  std::string why;
  angle(why, "delta_rad", s.delta_rad());
  angle(why, "u_rad", s.u_rad());
  return why;
}
std::string check(const hil::ActuatorCommand& s) {
  std::string why;
  angle(why, "u_rad", s.u_rad());
  return why;
}
std::string check(const hil::Reference& s) {
  std::string why;
  angle(why, "gamma_d_rad", s.gamma_d_rad());
  finite(why, "gamma_d_dot_radps", s.gamma_d_dot_radps());
  finite(why, "gamma_d_ddot_radps2", s.gamma_d_ddot_radps2());
  return why;
}
std::string check(const hil::ControllerDiagnostics& s) {
  // The law's internals may be non-finite (guard bit 4, recorded as they are); u and gamma_d not.
  std::string why;
  angle(why, "u_rad", s.u_rad());
  angle(why, "gamma_d_rad", s.gamma_d_rad());
  return why;
}

std::int64_t duration_ns(const eprosima::fastrtps::Duration_t& d) {
  if (d == eprosima::fastrtps::c_TimeInfinite) return -1;
  return static_cast<std::int64_t>(d.seconds) * 1'000'000'000 +
         static_cast<std::int64_t>(d.nanosec);
}

// The QoS kinds by the names of the DDS specification, for the report.
const char* durability_name(fdds::DurabilityQosPolicyKind kind) {
  static constexpr hil::common::EnumName<fdds::DurabilityQosPolicyKind> kNames[] = {
      {fdds::VOLATILE_DURABILITY_QOS, "VOLATILE"},
      {fdds::TRANSIENT_LOCAL_DURABILITY_QOS, "TRANSIENT_LOCAL"},
      {fdds::TRANSIENT_DURABILITY_QOS, "TRANSIENT"},
      {fdds::PERSISTENT_DURABILITY_QOS, "PERSISTENT"}};
  return hil::common::name_of(kind, kNames, "?");
}

const char* liveliness_name(fdds::LivelinessQosPolicyKind kind) {
  static constexpr hil::common::EnumName<fdds::LivelinessQosPolicyKind> kNames[] = {
      {fdds::AUTOMATIC_LIVELINESS_QOS, "AUTOMATIC"},
      {fdds::MANUAL_BY_PARTICIPANT_LIVELINESS_QOS, "MANUAL_BY_PARTICIPANT"},
      {fdds::MANUAL_BY_TOPIC_LIVELINESS_QOS, "MANUAL_BY_TOPIC"}};
  return hil::common::name_of(kind, kNames, "?");
}

const char* representation_name(fdds::DataRepresentationId_t id) {
  static constexpr hil::common::EnumName<fdds::DataRepresentationId_t> kNames[] = {
      {fdds::XML_DATA_REPRESENTATION, "XML"},
      {fdds::XCDR_DATA_REPRESENTATION, "XCDR1"},
      {fdds::XCDR2_DATA_REPRESENTATION, "XCDR2"}};
  return hil::common::name_of(id, kNames, "?");
}

// Best effort (never waited for), an infinite requested lease (matches any offered lease: the
// offer is judged from discovery, not by failing to match).
hdds::QosPreset observe(hdds::QosPreset preset) {
  preset.liveliness_lease = std::chrono::milliseconds(0);
  preset.liveliness_announcement = std::chrono::milliseconds(0);
  return hil::monitor::observer_qos(preset);
}

}  // namespace

// Discovery callbacks only (the participant's status mask stays empty, as the factory sets it).
class Observer::Discovery final : public fdds::DomainParticipantListener {
 public:
  explicit Discovery(Observer& owner) : owner_(owner) {}
  void on_participant_discovery(fdds::DomainParticipant* /*participant*/,
                                rtps::ParticipantDiscoveryInfo&& info) override {
    if (info.status != rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT &&
        info.status != rtps::ParticipantDiscoveryInfo::CHANGED_QOS_PARTICIPANT) {
      return;
    }
    const std::string prefix = hdds::guid_prefix_string(info.info.m_guid);
    const std::string name = info.info.m_participantName.to_string();
    std::lock_guard<std::mutex> lock(owner_.mutex_);
    names_[prefix] = name;
    for (auto& writer : owner_.seen_.writers) {
      if (writer.participant.empty() && writer.guid.rfind(prefix, 0) == 0)
        writer.participant = name;
    }
  }
  void on_publisher_discovery(fdds::DomainParticipant* /*participant*/,
                              rtps::WriterDiscoveryInfo&& info) override {
    if (info.status != rtps::WriterDiscoveryInfo::DISCOVERED_WRITER &&
        info.status != rtps::WriterDiscoveryInfo::CHANGED_QOS_WRITER) {
      return;
    }
    const auto& w = info.info;
    WriterOffer offer;
    offer.arrival_ns = monotonic_ns();
    offer.guid = hdds::guid_string(w.guid());
    offer.topic = w.topicName().to_string();
    offer.type = w.typeName().to_string();
    offer.reliable = w.m_qos.m_reliability.kind == fdds::RELIABLE_RELIABILITY_QOS;
    offer.durability = durability_name(w.m_qos.m_durability.kind);
    offer.liveliness = liveliness_name(w.m_qos.m_liveliness.kind);
    offer.lease_ns = duration_ns(w.m_qos.m_liveliness.lease_duration);
    for (const auto id : w.m_qos.representation.m_value) {
      offer.representations.emplace_back(representation_name(id));
    }
    const std::string prefix = hdds::guid_prefix_string(w.guid());
    std::lock_guard<std::mutex> lock(owner_.mutex_);
    const auto name = names_.find(prefix);
    if (name != names_.end()) offer.participant = name->second;
    for (auto& known : owner_.seen_.writers) {
      if (known.guid == offer.guid) {
        known = offer;
        return;
      }
    }
    owner_.seen_.writers.push_back(offer);
  }

 private:
  Observer& owner_;
  std::map<std::string, std::string> names_;  // GUID prefix -> participant name
};

Observer::Observer(Role role, int domain) : role_(role) {
  discovery_ = std::make_unique<Discovery>(*this);
  common::NodeOptions options;
  options.common.domain_id = domain;
  participant_ = hil::monitor::make_observer_participant(options);
  // Before any other process of the run exists (hil-run is started after this): nothing is
  // discovered before the listener is there.
  participant_->native()->set_listener(discovery_.get(), fdds::StatusMask::none());
  const hdds::QosPreset data_qos = observe(hdds::per_step_qos(common::kRealtimeDataDepth));
  switch (role_) {
    case Role::kPlant:
      read_plant(data_qos);
      break;
    case Role::kActuator:
      read_actuator(data_qos);
      break;
    case Role::kController:
      read_controller(data_qos);
      break;
  }
  read_run_topics();
}

std::uint8_t Observer::add_topic(const char* name, const char* type) {
  TopicObservation t;
  t.name = name;
  t.type = type;
  seen_.topics.push_back(t);
  return static_cast<std::uint8_t>(seen_.topics.size() - 1);
}

template <class ReaderHandle>
void Observer::keep(ReaderHandle reader, std::uint8_t topic) {
  data_readers_.emplace_back(topic, reader.native());
  readers_.push_back(std::make_shared<ReaderHandle>(reader));
}

// The plant's state, and its input: the actuator's outputs (item 8: fresh input after a freeze)
// and the actuator's safe-state sample (item 9).
void Observer::read_plant(const hdds::QosPreset& data_qos) {
  auto& p = *participant_;
  const auto topic = add_topic(topics::kPlantState, "hil::PlantState");
  keep(p.make_reader<hil::PlantState, hil::PlantStatePubSubType>(
           topics::kPlantState, data_qos,
           [this, topic](const hil::PlantState& s, const hdds::SampleInfo& info) {
             on_data(topic, s.stamp(), hdds::writer_guid(info), false, check(s));
           }),
       topic);
  readers_.push_back(
      std::make_shared<hdds::Reader<hil::ActuatorOutput, hil::ActuatorOutputPubSubType>>(
          p.make_reader<hil::ActuatorOutput, hil::ActuatorOutputPubSubType>(
              topics::kActuatorOutput, data_qos,
              [this](const hil::ActuatorOutput& s, const hdds::SampleInfo& info) {
                on_plant_input(s, hdds::writer_guid(info));
              })));
}

void Observer::on_plant_input(const hil::ActuatorOutput& s, const std::string& writer) {
  const std::int64_t now = monotonic_ns();
  std::lock_guard<std::mutex> lock(mutex_);
  if ((s.status() & hil::actuator::kSafeState) != 0u) {
    seen_.safe_samples.push_back(
        {now, s.stamp().run_id(), s.stamp().step(), s.delta_rad(), writer});
  } else {
    seen_.input_arrivals.push_back(now);
    const auto step = static_cast<std::int64_t>(s.stamp().step());
    if (step > latest_input_step_.load()) latest_input_step_.store(step);
  }
}

// The actuator's outputs, its safe-state sample among them.
void Observer::read_actuator(const hdds::QosPreset& data_qos) {
  const auto topic = add_topic(topics::kActuatorOutput, "hil::ActuatorOutput");
  keep(participant_->make_reader<hil::ActuatorOutput, hil::ActuatorOutputPubSubType>(
           topics::kActuatorOutput, data_qos,
           [this, topic](const hil::ActuatorOutput& s, const hdds::SampleInfo& info) {
             const std::string writer = hdds::writer_guid(info);
             const bool safe = (s.status() & hil::actuator::kSafeState) != 0u;
             if (safe) {
               std::lock_guard<std::mutex> lock(mutex_);
               seen_.safe_samples.push_back(
                   {monotonic_ns(), s.stamp().run_id(), s.stamp().step(), s.delta_rad(), writer});
             }
             on_data(topic, s.stamp(), writer, safe, check(s));
           }),
       topic);
}

// The controller's three topics: its command, the reference, its diagnostics.
void Observer::read_controller(const hdds::QosPreset& data_qos) {
  auto& p = *participant_;
  const auto command = add_topic(topics::kActuatorCommand, "hil::ActuatorCommand");
  const auto reference = add_topic(topics::kReference, "hil::Reference");
  const auto diagnostics = add_topic(topics::kDiagnostics, "hil::ControllerDiagnostics");
  keep(p.make_reader<hil::ActuatorCommand, hil::ActuatorCommandPubSubType>(
           topics::kActuatorCommand, data_qos,
           [this, command](const hil::ActuatorCommand& s, const hdds::SampleInfo& info) {
             on_data(command, s.stamp(), hdds::writer_guid(info), false, check(s));
           }),
       command);
  keep(p.make_reader<hil::Reference, hil::ReferencePubSubType>(
           topics::kReference, data_qos,
           [this, reference](const hil::Reference& s, const hdds::SampleInfo& info) {
             on_data(reference, s.stamp(), hdds::writer_guid(info), false, check(s));
           }),
       reference);
  keep(p.make_reader<hil::ControllerDiagnostics, hil::ControllerDiagnosticsPubSubType>(
           topics::kDiagnostics, data_qos,
           [this, diagnostics](const hil::ControllerDiagnostics& s, const hdds::SampleInfo& info) {
             on_data(diagnostics, s.stamp(), hdds::writer_guid(info), false, check(s));
           }),
       diagnostics);
}

// Every run's topics: the participants' status, the clock's ticks, the run configuration.
void Observer::read_run_topics() {
  auto& p = *participant_;
  readers_.push_back(
      std::make_shared<hdds::Reader<hil::ParticipantStatus, hil::ParticipantStatusPubSubType>>(
          p.make_reader<hil::ParticipantStatus, hil::ParticipantStatusPubSubType>(
              topics::kStatus, observe(hdds::status_qos(64)),
              [this](const hil::ParticipantStatus& s, const hdds::SampleInfo&) { on_status(s); })));
  readers_.push_back(std::make_shared<hdds::Reader<hil::ClockTick, hil::ClockTickPubSubType>>(
      p.make_reader<hil::ClockTick, hil::ClockTickPubSubType>(
          topics::kControl, observe(hdds::per_step_qos(32)),
          [this](const hil::ClockTick& tick, const hdds::SampleInfo&) { on_tick(tick); })));
  // The run configuration stays durable (reliable, transient-local: a late joiner gets it; the
  // clock's writer keeps one sample, so a reliable reader of it never holds anything up).
  readers_.push_back(std::make_shared<hdds::Reader<hil::RunConfig, hil::RunConfigPubSubType>>(
      p.make_reader<hil::RunConfig, hil::RunConfigPubSubType>(
          topics::kRunConfig, hdds::durable_qos(),
          [this](const hil::RunConfig& c, const hdds::SampleInfo&) { on_config(c); })));
}

void Observer::on_config(const hil::RunConfig& c) {
  RunConfigRecord r;
  r.arrival_ns = monotonic_ns();
  r.run_id = c.run_id();
  r.scenario_name = c.scenario_name().to_string();
  r.dt_ns = c.dt_ns();
  r.steps = c.steps();
  r.realtime = c.mode() == hil::CLOCK_MODE_REALTIME;
  for (const auto& n : c.required()) r.required.push_back(n.to_string());
  for (const auto& n : c.free_running()) r.free_running.push_back(n.to_string());
  std::lock_guard<std::mutex> lock(mutex_);
  seen_.config = r;
  run_id_.store(r.run_id);
}

Observer::~Observer() {
  close();
}

void Observer::close() {
  if (!participant_) return;
  participant_->native()->set_listener(nullptr, fdds::StatusMask::none());
  data_readers_.clear();
  readers_.clear();
  participant_.reset();
}

void Observer::on_status(const hil::ParticipantStatus& s) {
  StatusRecord r;
  r.arrival_ns = monotonic_ns();
  r.run_id = s.run_id();
  r.participant = s.participant().to_string();
  r.host = s.host().to_string();
  r.pid = s.pid();
  r.state = s.state();
  r.mode = s.mode();
  r.heartbeat = s.heartbeat();
  r.last_step = s.last_step();
  r.overruns = s.overruns();
  r.rejected = s.rejected_samples();
  r.stale_inputs = s.stale_inputs();
  r.input_age_count = s.input_age().count();
  r.input_max_age_ns = s.input_max_age_ns();
  r.wall_time_ns = s.wall_time_ns();
  r.message = s.message().to_string();
  std::lock_guard<std::mutex> lock(mutex_);
  if (r.participant == role_name(role_)) {
    seen_.role_status.push_back(std::move(r));
  } else if (r.participant == names::kActuator) {
    seen_.actuator_status = std::move(r);
  } else if (r.participant == names::kClock) {
    seen_.clock_status = std::move(r);
  }
}

void Observer::on_tick(const hil::ClockTick& tick) {
  TickRecord r;
  r.arrival_ns = monotonic_ns();
  r.run_id = tick.stamp().run_id();
  r.kind = tick.kind();
  r.step = tick.stamp().step();
  r.abort = tick.abort();
  r.wall_time_ns = tick.wall_time_ns();
  if (r.kind == hil::TICK_STEP && r.step == 0) {
    std::int64_t none = 0;
    tick0_ns_.compare_exchange_strong(none, r.arrival_ns);
  }
  if (r.kind == hil::TICK_STOP) {
    std::int64_t none = 0;
    stop_ns_.compare_exchange_strong(none, r.arrival_ns);
  }
  std::lock_guard<std::mutex> lock(mutex_);
  seen_.control.push_back(r);
}

void Observer::on_data(std::uint8_t topic, const hil::StepStamp& stamp, const std::string& writer,
                       bool safe_state, const std::string& why) {
  DataRecord r;
  r.arrival_ns = monotonic_ns();
  r.topic = topic;
  r.safe_state = safe_state;
  r.run_id = stamp.run_id();
  r.step = stamp.step();
  r.t_ns = stamp.t_ns();
  std::lock_guard<std::mutex> lock(mutex_);
  TopicObservation& t = seen_.topics[topic];
  std::size_t index = 0;
  while (index < t.writers.size() && t.writers[index] != writer) ++index;
  if (index == t.writers.size()) t.writers.push_back(writer);
  r.writer = static_cast<std::uint16_t>(index);
  ++t.samples;
  if (!why.empty()) {
    if (t.range_violations++ == 0)
      t.first_violation = "step " + std::to_string(r.step) + ": " + why;
  }
  if (topic == 0 && !safe_state) {
    const auto step = static_cast<std::int64_t>(r.step);
    if (step > latest_step_.load()) latest_step_.store(step);
  }
  seen_.data.push_back(r);
}

std::uint64_t Observer::lost(std::uint8_t topic) const {
  for (const auto& [t, reader] : data_readers_) {
    fdds::SampleLostStatus status;
    if (t == topic && reader != nullptr &&
        reader->get_sample_lost_status(status) ==
            eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      return static_cast<std::uint64_t>(status.total_count);
    }
  }
  return 0;
}

Observation Observer::snapshot() const {
  std::lock_guard<std::mutex> lock(mutex_);
  Observation copy = seen_;
  for (std::size_t t = 0; t < copy.topics.size(); ++t) {
    copy.topics[t].lost = lost(static_cast<std::uint8_t>(t));
  }
  return copy;
}

std::optional<RunConfigRecord> Observer::config() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return seen_.config;
}

std::optional<StatusRecord> Observer::latest_role_status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (seen_.role_status.empty()) return std::nullopt;
  return seen_.role_status.back();
}

std::int64_t Observer::start_ns(std::int64_t dt_ns) const {
  if (const std::int64_t tick0 = tick0_ns_.load(); tick0 != 0) return tick0;
  std::lock_guard<std::mutex> lock(mutex_);
  const auto& clock = seen_.clock_status;
  if (!clock || clock->state != hil::STATE_RUNNING || clock->last_step == 0) return 0;
  return clock->arrival_ns - static_cast<std::int64_t>(clock->last_step) * dt_ns;
}

std::optional<StatusRecord> Observer::actuator_status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return seen_.actuator_status;
}

}  // namespace hil::rig_check
