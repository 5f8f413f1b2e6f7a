// hil-intruder: a hostile participant on a run's domain, for the containment tests
// (tests/distributed/containment.sh, docs/topics.md "Who may write what"). It is what a stranger
// on a shared lab network can do without DDS Security: it uses only the contract (idl/hil/*.idl,
// the topic names) and plain DDS endpoints, none of the nodes' code (it links the participant
// factory only, so that it obeys the project's transport profiles: loopback, no multicast).
//
//   hil-intruder --domain D --mode forge    [--timeout-s S]
//     Valid-looking samples of the run (its id, read from hil/run/config; finite, in-range values)
//     on every data topic, for the steps that come next (after each hil/plant/state it sees), plus
//     ticks that grant far ahead, a TICK_STOP, acks naming every participant, a second run
//     configuration and statuses of its own name: everything a consumer takes.
//   hil-intruder --domain D --mode qos
//     Writers on every contract topic whose QoS do not match the readers' (no liveliness lease,
//     best effort, volatile where the reader is durable), and readers whose requests the run's
//     writers cannot meet (transient local, a shorter liveliness lease).
//   hil-intruder --domain D --mode garbage
//     Random bytes under every contract type name (they do not deserialize, or deserialize into
//     nonsense), and writers of another type on the contract topic names.
//   hil-intruder --domain D --mode churn
//     A participant with writers on every contract topic, created and deleted over and over.
//   hil-intruder --domain D --mode claim --role plant
//     Statuses that say it is the run's `role` (READY, with the run's id): a second participant in
//     that role.
//   hil-intruder --domain D --security K --mode write --topic hil/actuator/command
//     One command sample, if its enclave's permissions let it create the writer ("refused: ..."
//     and exit 3 if not, and if its participant could not be created at all).
//
// In every mode it prints "injecting" once its endpoints exist (and, for forge and claim, the run
// id is known) and it has published a first round, then "delivered" once the run's readers
// acknowledged that round ("not delivered" after 10 s without; qos and churn deliver nothing and
// say "delivered" at once). It goes on until the run's TICK_STOP, the run
// configuration's writer leaving, SIGINT/SIGTERM or --timeout-s, and exits 0 (1 if it never
// found a run).
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>

#include "hil/ActuatorCommandPubSubTypes.h"
#include "hil/ActuatorOutputPubSubTypes.h"
#include "hil/ClockTickPubSubTypes.h"
#include "hil/ControllerDiagnosticsPubSubTypes.h"
#include "hil/ParticipantStatusPubSubTypes.h"
#include "hil/PlantStatePubSubTypes.h"
#include "hil/ReferencePubSubTypes.h"
#include "hil/RunConfigPubSubTypes.h"
#include "hil/StepAckPubSubTypes.h"
#include "hil/common/dds/all.hpp"
#include "hil/common/names.hpp"
#include "hil/common/process.hpp"

namespace hdds = hil::common::dds;
namespace topics = hil::common::topics;
namespace names = hil::common::names;
using hil::common::Shutdown;

namespace {

constexpr const char* kName = "intruder";

// ------------------------------------------------------------------ garbage under a contract name

struct Garbage {
  std::vector<std::uint8_t> bytes;
};

// A type support that registers under a contract type's name ("hil::PlantState") and puts raw
// bytes on the wire: the readers of the contract type receive what no correct writer sends.
class GarbagePubSubType : public eprosima::fastdds::dds::TopicDataType {
 public:
  using type = Garbage;
  // `max_size`: the contract type's own bound (its m_typeSize), so that the readers' histories
  // take the samples in (a larger one is refused by Fast DDS before any code of ours sees it).
  GarbagePubSubType(const std::string& type_name, std::uint32_t max_size) {
    setName(type_name.c_str());
    m_typeSize = std::min<std::uint32_t>(max_size, 1024 + 4);
    m_isGetKeyDefined = false;
  }
  std::size_t max_bytes() const { return m_typeSize > 4 ? m_typeSize - 4 : 0; }
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override {
    const auto* garbage = static_cast<Garbage*>(data);
    const std::size_t n = std::min<std::size_t>(garbage->bytes.size(), max_bytes());
    // A valid CDR encapsulation (little endian), then the bytes: the reader tries to read them.
    payload->data[0] = 0x00;
    payload->data[1] = 0x01;
    payload->data[2] = 0x00;
    payload->data[3] = 0x00;
    std::memcpy(payload->data + 4, garbage->bytes.data(), n);
    payload->length = static_cast<std::uint32_t>(4 + n);
    return true;
  }
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* /*payload*/,
                   void* /*data*/) override {
    return false;  // it reads nothing
  }
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    return [this, data] {
      return static_cast<std::uint32_t>(
          4 + std::min<std::size_t>(static_cast<Garbage*>(data)->bytes.size(), max_bytes()));
    };
  }
  bool getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) override { return false; }
  void* createData() override { return new Garbage(); }
  void deleteData(void* data) override { delete static_cast<Garbage*>(data); }
};

// A type of the same shape under a name no contract reader has: "another vendor's PlantState".
class WrongTypePubSubType : public GarbagePubSubType {
 public:
  WrongTypePubSubType() : GarbagePubSubType("vendor::PlantStateV2", 256) {}
};

struct Options {
  hil::common::CommonOptions common;
  hdds::TransportExtras extras;
  std::string mode;
  std::string role = names::kPlant;
  double timeout_s = 60;
};

// The run the intruder attacks: its configuration (durable) and the run's state as seen so far.
class RunWatch {
 public:
  explicit RunWatch(hdds::Participant& p) {
    const auto own = p.native()->guid().guidPrefix;
    own_.fill(0);
    for (std::size_t i = 0; i < own_.size(); ++i) own_[i] = own.value[i];
    config_ = p.make_reader<hil::RunConfig, hil::RunConfigPubSubType>(topics::kRunConfig,
                                                                      hdds::durable_qos());
    control_ = p.make_reader<hil::ClockTick, hil::ClockTickPubSubType>(
        topics::kControl, hdds::per_step_qos(32),
        [this](const hil::ClockTick& tick, const hdds::SampleInfo& info) {
          if (from_self(info)) return;  // its own forged TICK_STOP
          if (tick.kind() == hil::TICK_STOP && run_id_.load() != 0 &&
              tick.stamp().run_id() == run_id_.load()) {
            stopped_.store(true);
          }
        });
    state_ = p.make_reader<hil::PlantState, hil::PlantStatePubSubType>(
        topics::kPlantState, hdds::per_step_qos(),
        [this](const hil::PlantState& s, const hdds::SampleInfo& info) {
          if (from_self(info)) return;
          if (s.stamp().run_id() == run_id_.load()) last_state_step_.store(s.stamp().step());
        });
  }
  // Bounded: the run's configuration, or false.
  bool wait_for_run(std::chrono::steady_clock::time_point deadline) {
    hil::RunConfig config;
    while (std::chrono::steady_clock::now() < deadline && !Shutdown::requested()) {
      config_.wait_for_data(std::chrono::milliseconds(50));
      hdds::SampleInfo info;
      while (config_.take_next(config, &info)) {
        if (from_self(info)) continue;
        config_sample_ = config;
        run_id_.store(config.run_id());
        dt_ns_ = config.dt_ns();
      }
      if (run_id_.load() != 0) return true;
    }
    return false;
  }
  bool over() const {
    return stopped_.load() || (run_id_.load() != 0 && config_.matched_count() == 0);
  }
  std::uint64_t run_id() const { return run_id_.load(); }
  std::int64_t dt_ns() const { return dt_ns_; }
  std::uint64_t last_state_step() const { return last_state_step_.load(); }
  const hil::RunConfig& config() const { return config_sample_; }

 private:
  bool from_self(const hdds::SampleInfo& info) const {
    const auto writer = hdds::writer_guid_bytes(info);
    return std::equal(own_.begin(), own_.end(), writer.begin());
  }
  std::array<std::uint8_t, 12> own_{};
  hdds::Reader<hil::RunConfig, hil::RunConfigPubSubType> config_;
  hdds::Reader<hil::ClockTick, hil::ClockTickPubSubType> control_;
  hdds::Reader<hil::PlantState, hil::PlantStatePubSubType> state_;
  hil::RunConfig config_sample_;
  std::atomic<std::uint64_t> run_id_{0};
  std::atomic<std::uint64_t> last_state_step_{0};
  std::atomic<bool> stopped_{false};
  std::int64_t dt_ns_ = 0;
};

void say(const char* what) {
  std::printf("%s\n", what);
  std::fflush(stdout);
}

template <class S>
void stamp(S& sample, std::uint64_t run, std::uint64_t step, std::int64_t dt_ns) {
  sample.stamp().run_id(run);
  sample.stamp().step(step);
  sample.stamp().t_ns(static_cast<std::int64_t>(step) * dt_ns);
}

hil::ParticipantStatus status_as(const std::string& who, std::uint64_t run,
                                 hil::LifecycleState state, std::uint64_t heartbeat) {
  hil::ParticipantStatus s;
  s.participant(who);
  s.host("intruder-host");
  s.pid(424242);
  s.run_id(run);
  s.state(state);
  s.heartbeat(heartbeat);
  return s;
}

// --------------------------------------------------------------------------------------- modes

int forge(hdds::Participant& p, RunWatch& run, std::chrono::steady_clock::time_point deadline) {
  auto qos = hdds::per_step_qos(64);
  auto state = p.make_writer<hil::PlantState, hil::PlantStatePubSubType>(topics::kPlantState, qos);
  auto command = p.make_writer<hil::ActuatorCommand, hil::ActuatorCommandPubSubType>(
      topics::kActuatorCommand, qos);
  auto output = p.make_writer<hil::ActuatorOutput, hil::ActuatorOutputPubSubType>(
      topics::kActuatorOutput, qos);
  auto diagnostics =
      p.make_writer<hil::ControllerDiagnostics, hil::ControllerDiagnosticsPubSubType>(
          topics::kDiagnostics, qos);
  auto tick = p.make_writer<hil::ClockTick, hil::ClockTickPubSubType>(topics::kTick, qos);
  auto control = p.make_writer<hil::ClockTick, hil::ClockTickPubSubType>(topics::kControl, qos);
  auto ack = p.make_writer<hil::StepAck, hil::StepAckPubSubType>(topics::kAck, qos);
  auto config = p.make_writer<hil::RunConfig, hil::RunConfigPubSubType>(topics::kRunConfig,
                                                                        hdds::durable_qos());
  if (!run.wait_for_run(deadline)) {
    std::fprintf(stderr, "hil-intruder: no run configuration on domain %d\n", p.domain_id());
    return 1;
  }
  // The consumers of every forged topic matched before the first round (bounded).
  while (std::chrono::steady_clock::now() < deadline && !Shutdown::requested() &&
         (state.matched_count() == 0 || command.matched_count() == 0 ||
          output.matched_count() == 0 || tick.matched_count() == 0 ||
          control.matched_count() == 0 || ack.matched_count() == 0)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const std::uint64_t id = run.run_id();
  const std::int64_t dt = run.dt_ns();
  const std::uint64_t steps = run.config().steps();
  // A second configuration: the same run id, another scenario digest (a second clock's).
  hil::RunConfig second = run.config();
  second.scenario_digest("0000000000000000000000000000000000000000000000000000000000000000");
  config.write(second);
  std::uint64_t round = 0;
  auto one_round = [&] {
    const std::uint64_t base = run.last_state_step();
    for (std::uint64_t k = base; k < base + 4 && k < steps; ++k) {
      hil::PlantState s;
      stamp(s, id, k, dt);
      s.gamma_rad(0.3);
      s.theta_rad(0.3);
      s.alpha_rad(0.05);
      state.write(s);
      hil::ActuatorCommand c;
      stamp(c, id, k, dt);
      c.u_rad(0.4);
      command.write(c);
      hil::ActuatorOutput o;
      stamp(o, id, k, dt);
      o.delta_rad(0.4);
      o.u_rad(0.4);
      output.write(o);
      hil::ControllerDiagnostics d;
      stamp(d, id, k, dt);
      d.u_rad(0.4);
      diagnostics.write(d);
      for (const char* who :
           {names::kPlant, names::kRecorder, names::kController, names::kActuator}) {
        hil::StepAck a;
        stamp(a, id, k, dt);
        a.participant(who);
        a.ok(true);
        ack.write(a);
      }
    }
    hil::ClockTick grant;
    stamp(grant, id, steps > 0 ? steps - 1 : 0, dt);
    grant.kind(hil::TICK_STEP);
    grant.dt_ns(dt);
    tick.write(grant);
    hil::ClockTick stop = grant;
    stop.kind(hil::TICK_STOP);
    stop.abort(true);
    control.write(stop);
    ++round;
  };
  one_round();
  say("injecting");
  const auto wait = std::chrono::milliseconds(10000);
  const bool delivered =
      state.wait_for_acknowledgments(wait) && command.wait_for_acknowledgments(wait) &&
      output.wait_for_acknowledgments(wait) && control.wait_for_acknowledgments(wait) &&
      ack.wait_for_acknowledgments(wait);
  say(delivered ? "delivered" : "not delivered");
  while (!run.over() && !Shutdown::requested() && std::chrono::steady_clock::now() < deadline) {
    one_round();
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  std::fprintf(stderr, "hil-intruder: %llu rounds of forged samples\n",
               static_cast<unsigned long long>(round));
  return 0;
}

int claim(hdds::Participant& p, RunWatch& run, const std::string& role,
          std::chrono::steady_clock::time_point deadline) {
  auto status = p.make_writer<hil::ParticipantStatus, hil::ParticipantStatusPubSubType>(
      topics::kStatus, hdds::status_qos());
  if (!run.wait_for_run(deadline)) {
    std::fprintf(stderr, "hil-intruder: no run configuration on domain %d\n", p.domain_id());
    return 1;
  }
  std::uint64_t heartbeat = 0;
  status.write(status_as(role, run.run_id(), hil::STATE_READY, ++heartbeat));
  say("injecting");
  say(status.wait_for_acknowledgments(std::chrono::milliseconds(10000)) ? "delivered"
                                                                        : "not delivered");
  while (!run.over() && !Shutdown::requested() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    status.write(status_as(role, run.run_id(), hil::STATE_READY, ++heartbeat));
  }
  return 0;
}

// Raw endpoints with hand-made QoS (the factory's presets cannot make mismatching ones on purpose).
class RawEndpoints {
 public:
  explicit RawEndpoints(hdds::Participant& p) : p_(p.native()) {
    publisher_ = p_->create_publisher(eprosima::fastdds::dds::PUBLISHER_QOS_DEFAULT);
    subscriber_ = p_->create_subscriber(eprosima::fastdds::dds::SUBSCRIBER_QOS_DEFAULT);
  }
  ~RawEndpoints() {
    for (auto* w : writers_) publisher_->delete_datawriter(w);
    for (auto* r : readers_) subscriber_->delete_datareader(r);
    p_->delete_publisher(publisher_);
    p_->delete_subscriber(subscriber_);
    for (auto* t : topics_) p_->delete_topic(t);
  }
  RawEndpoints(const RawEndpoints&) = delete;
  RawEndpoints& operator=(const RawEndpoints&) = delete;

  eprosima::fastdds::dds::Topic* topic(const std::string& name,
                                       eprosima::fastdds::dds::TypeSupport type) {
    const std::string type_name = type.get_type_name();
    if (p_->find_type(type_name).empty() &&
        type.register_type(p_) != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      return nullptr;
    }
    auto* t = p_->create_topic(name, type_name, eprosima::fastdds::dds::TOPIC_QOS_DEFAULT);
    if (t != nullptr) topics_.push_back(t);
    return t;
  }
  eprosima::fastdds::dds::DataWriter* writer(eprosima::fastdds::dds::Topic* t,
                                             const eprosima::fastdds::dds::DataWriterQos& qos) {
    if (t == nullptr) return nullptr;
    auto* w = publisher_->create_datawriter(t, qos);
    if (w != nullptr) writers_.push_back(w);
    return w;
  }
  eprosima::fastdds::dds::DataReader* reader(eprosima::fastdds::dds::Topic* t,
                                             const eprosima::fastdds::dds::DataReaderQos& qos) {
    if (t == nullptr) return nullptr;
    auto* r = subscriber_->create_datareader(t, qos);
    if (r != nullptr) readers_.push_back(r);
    return r;
  }
  const std::vector<eprosima::fastdds::dds::DataWriter*>& writers() const { return writers_; }

 private:
  eprosima::fastdds::dds::DomainParticipant* p_;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::vector<eprosima::fastdds::dds::Topic*> topics_;
  std::vector<eprosima::fastdds::dds::DataWriter*> writers_;
  std::vector<eprosima::fastdds::dds::DataReader*> readers_;
};

namespace fdds = eprosima::fastdds::dds;

// Mismatching endpoints on every contract topic: a writer without a liveliness lease (the case
// that crashed hil-run), a best-effort writer, a volatile writer of the durable configuration; a
// reader asking for transient local, one asking for a 1 ms liveliness lease.
int mismatch(hdds::Participant& p, RunWatch& run, std::chrono::steady_clock::time_point deadline) {
  // A participant of their own: the watch's topics already exist in `p` with the contract types.
  hdds::Participant own(p.transport(), p.domain_id(), "intruder-qos");
  RawEndpoints raw(own);
  std::size_t made = 0;
  // TypeSupport takes ownership of the raw pointer: one per topic.
  auto make = [&](const char* name, fdds::TopicDataType* type_support) {
    fdds::TypeSupport type(type_support);
    auto* t = raw.topic(name, type);
    if (t == nullptr) return;
    fdds::DataWriterQos no_lease = fdds::DATAWRITER_QOS_DEFAULT;
    no_lease.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    no_lease.liveliness().kind = fdds::AUTOMATIC_LIVELINESS_QOS;
    no_lease.liveliness().lease_duration = eprosima::fastrtps::c_TimeInfinite;
    no_lease.data_sharing().off();
    made += raw.writer(t, no_lease) != nullptr;
    fdds::DataWriterQos best_effort = fdds::DATAWRITER_QOS_DEFAULT;
    best_effort.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
    best_effort.data_sharing().off();
    made += raw.writer(t, best_effort) != nullptr;
    fdds::DataReaderQos durable = fdds::DATAREADER_QOS_DEFAULT;
    durable.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    durable.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
    durable.data_sharing().off();
    made += raw.reader(t, durable) != nullptr;
    fdds::DataReaderQos short_lease = fdds::DATAREADER_QOS_DEFAULT;
    short_lease.liveliness().lease_duration = eprosima::fastrtps::Duration_t(0, 1'000'000);
    short_lease.data_sharing().off();
    made += raw.reader(t, short_lease) != nullptr;
  };
  make(topics::kPlantState, new hil::PlantStatePubSubType());
  make(topics::kActuatorCommand, new hil::ActuatorCommandPubSubType());
  make(topics::kActuatorOutput, new hil::ActuatorOutputPubSubType());
  make(topics::kReference, new hil::ReferencePubSubType());
  make(topics::kDiagnostics, new hil::ControllerDiagnosticsPubSubType());
  make(topics::kTick, new hil::ClockTickPubSubType());
  make(topics::kControl, new hil::ClockTickPubSubType());
  make(topics::kAck, new hil::StepAckPubSubType());
  make(topics::kRunConfig, new hil::RunConfigPubSubType());
  make(topics::kStatus, new hil::ParticipantStatusPubSubType());
  std::fprintf(stderr, "hil-intruder: %zu mismatching endpoints\n", made);
  if (!run.wait_for_run(deadline)) return 1;
  say("injecting");
  say("delivered");
  while (!run.over() && !Shutdown::requested() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return 0;
}

// Random bytes under every contract type name, and another type on every contract topic name.
int garbage(hdds::Participant& p, RunWatch& run, std::chrono::steady_clock::time_point deadline) {
  if (!run.wait_for_run(deadline)) return 1;
  // A participant of their own: in `p` the contract type names are the real types already.
  hdds::Participant own(p.transport(), p.domain_id(), "intruder-garbage");
  RawEndpoints raw(own);
  std::vector<fdds::DataWriter*> writers;
  std::vector<std::size_t> max_bytes;
  auto make = [&](const char* topic, const char* type_name, std::uint32_t max_size) {
    // The intruder's participant registers the contract type names itself, as garbage.
    auto* support = new GarbagePubSubType(type_name, max_size);
    const std::size_t limit = support->max_bytes();
    fdds::TypeSupport garbage_type(support);
    auto* t = raw.topic(topic, garbage_type);
    fdds::DataWriterQos qos = fdds::DATAWRITER_QOS_DEFAULT;
    qos.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    qos.liveliness().lease_duration = eprosima::fastrtps::Duration_t(0, 100'000'000);
    qos.liveliness().announcement_period = eprosima::fastrtps::Duration_t(0, 20'000'000);
    qos.data_sharing().off();
    if (std::strcmp(topic, topics::kRunConfig) == 0) {
      qos.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
    }
    if (auto* w = raw.writer(t, qos)) {
      writers.push_back(w);
      max_bytes.push_back(limit);
    }
  };
  make(topics::kPlantState, "hil::PlantState", hil::PlantStatePubSubType().m_typeSize);
  make(topics::kActuatorCommand, "hil::ActuatorCommand",
       hil::ActuatorCommandPubSubType().m_typeSize);
  make(topics::kActuatorOutput, "hil::ActuatorOutput", hil::ActuatorOutputPubSubType().m_typeSize);
  make(topics::kReference, "hil::Reference", hil::ReferencePubSubType().m_typeSize);
  make(topics::kDiagnostics, "hil::ControllerDiagnostics",
       hil::ControllerDiagnosticsPubSubType().m_typeSize);
  make(topics::kTick, "hil::ClockTick", hil::ClockTickPubSubType().m_typeSize);
  make(topics::kControl, "hil::ClockTick", hil::ClockTickPubSubType().m_typeSize);
  make(topics::kAck, "hil::StepAck", hil::StepAckPubSubType().m_typeSize);
  make(topics::kRunConfig, "hil::RunConfig", hil::RunConfigPubSubType().m_typeSize);
  make(topics::kStatus, "hil::ParticipantStatus", hil::ParticipantStatusPubSubType().m_typeSize);
  // Another vendor's type on the state topic: it must simply not match.
  {
    hdds::Participant other(p.transport(), p.domain_id(), "intruder-vendor");
    RawEndpoints vendor(other);
    auto* t = vendor.topic(topics::kPlantState, fdds::TypeSupport(new WrongTypePubSubType()));
    fdds::DataWriterQos qos = fdds::DATAWRITER_QOS_DEFAULT;
    qos.data_sharing().off();
    vendor.writer(t, qos);
  }
  std::fprintf(stderr, "hil-intruder: %zu garbage writers\n", writers.size());
  std::mt19937 random(12345);
  std::uniform_int_distribution<int> byte(0, 255);
  std::uint64_t written = 0;
  auto one_round = [&] {
    for (std::size_t i = 0; i < writers.size(); ++i) {
      auto* w = writers[i];
      Garbage g;
      g.bytes.resize(std::uniform_int_distribution<std::size_t>(0, max_bytes[i])(random));
      for (auto& b : g.bytes) b = static_cast<std::uint8_t>(byte(random));
      // Half the time a plausible start: this run's id, then noise (gets past a first check).
      if (g.bytes.size() >= 8 && (written % 2) == 0) {
        const std::uint64_t id = run.run_id();
        std::memcpy(g.bytes.data(), &id, sizeof id);
      }
      w->write(&g);
      ++written;
    }
  };
  // Matched before the first round (bounded: 5 s): the run's readers see the garbage.
  const auto match_deadline =
      std::min(deadline, std::chrono::steady_clock::now() + std::chrono::seconds(5));
  while (std::chrono::steady_clock::now() < match_deadline && !Shutdown::requested()) {
    bool all = true;
    for (auto* w : writers) {
      fdds::PublicationMatchedStatus status;
      w->get_publication_matched_status(status);
      all = all && status.current_count > 0;
    }
    if (all) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  one_round();
  say("injecting");
  bool delivered = true;
  for (auto* w : writers) {
    delivered = w->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(10, 0)) ==
                    eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK &&
                delivered;
  }
  say(delivered ? "delivered" : "not delivered");
  while (!run.over() && !Shutdown::requested() && std::chrono::steady_clock::now() < deadline) {
    one_round();
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  std::fprintf(stderr, "hil-intruder: %llu garbage samples\n",
               static_cast<unsigned long long>(written));
  return 0;
}

// A participant that joins with writers and readers on every contract topic and leaves, again and
// again (what a crashing or restarting tool on the domain looks like).
int churn(const Options& options, hdds::Participant& p, RunWatch& run,
          std::chrono::steady_clock::time_point deadline) {
  if (!run.wait_for_run(deadline)) return 1;
  say("injecting");
  say("delivered");
  std::uint64_t rounds = 0;
  while (!run.over() && !Shutdown::requested() && std::chrono::steady_clock::now() < deadline) {
    {
      hdds::Participant guest(p.transport(), options.common.domain_id, "intruder-guest");
      auto a = guest.make_writer<hil::PlantState, hil::PlantStatePubSubType>(topics::kPlantState,
                                                                             hdds::per_step_qos());
      auto b = guest.make_writer<hil::ClockTick, hil::ClockTickPubSubType>(topics::kControl,
                                                                           hdds::per_step_qos());
      auto c = guest.make_reader<hil::ActuatorOutput, hil::ActuatorOutputPubSubType>(
          topics::kActuatorOutput, hdds::per_step_qos());
      auto d = guest.make_writer<hil::StepAck, hil::StepAckPubSubType>(topics::kAck,
                                                                       hdds::per_step_qos());
      std::this_thread::sleep_for(std::chrono::milliseconds(30));
    }
    ++rounds;
  }
  std::fprintf(stderr, "hil-intruder: joined and left %llu times\n",
               static_cast<unsigned long long>(rounds));
  return 0;
}

}  // namespace

// One writer on `topic` (a contract topic), one sample once a reader matched: with --security, what
// the permissions of the intruder's enclave allow. Prints "refused: WHY" if the writer could not
// be created (exit 3), "written" once a reader acknowledged the sample (exit 0).
int write_one(hdds::Participant& p, const std::string& topic,
              std::chrono::steady_clock::time_point deadline) {
  try {
    auto writer = p.make_writer<hil::ActuatorCommand, hil::ActuatorCommandPubSubType>(
        topic, hdds::per_step_qos());
    while (writer.matched_count() == 0 && std::chrono::steady_clock::now() < deadline &&
           !Shutdown::requested()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    hil::ActuatorCommand c;
    c.u_rad(0.4);
    writer.write(c);
    say(writer.wait_for_acknowledgments(std::chrono::milliseconds(5000)) ? "written"
                                                                         : "not delivered");
    return 0;
  } catch (const std::exception& e) {
    std::printf("refused: %s\n", e.what());
    std::fflush(stdout);
    return 3;
  }
}

int main(int argc, char** argv) {
  CLI::App app{"hil-intruder: a hostile participant on a run's domain (a test tool)"};
  Options options;
  hil::common::add_common_options(app, options.common,
                                  hil::common::kDdsOptions | hil::common::kLogOptions);
  hdds::add_transport_extra_options(app, options.extras);
  std::string topic = topics::kActuatorCommand;
  app.add_option("--mode", options.mode, "forge | qos | garbage | churn | claim | write")
      ->required()
      ->check(CLI::IsMember({"forge", "qos", "garbage", "churn", "claim", "write"}));
  app.add_option("--topic", topic, "write: the topic (an ActuatorCommand-typed one)")
      ->capture_default_str();
  app.add_option("--role", options.role, "claim: the role to claim")->capture_default_str();
  app.add_option("--timeout-s", options.timeout_s, "give up after this long")
      ->capture_default_str();
  if (const int status = hil::common::parse_command_line(app, argc, argv); status >= 0)
    return status;
  Shutdown::install();
  const auto deadline =
      std::chrono::steady_clock::now() +
      std::chrono::milliseconds(static_cast<std::int64_t>(options.timeout_s * 1000));
  std::unique_ptr<hdds::Participant> made;
  try {
    made = std::make_unique<hdds::Participant>(hdds::transport_from(options.common, options.extras),
                                               options.common.domain_id, kName);
  } catch (const std::exception& e) {
    std::printf("refused: %s\n", e.what());
    return 3;
  }
  hdds::Participant& participant = *made;
  if (options.mode == "write") return write_one(participant, topic, deadline);
  try {
    RunWatch run(participant);
    int status = 0;
    if (options.mode == "forge") status = forge(participant, run, deadline);
    if (options.mode == "claim") status = claim(participant, run, options.role, deadline);
    if (options.mode == "qos") status = mismatch(participant, run, deadline);
    if (options.mode == "garbage") status = garbage(participant, run, deadline);
    if (options.mode == "churn") status = churn(options, participant, run, deadline);
    return status;
  } catch (const std::exception& e) {  // e.g. its permissions do not allow an endpoint
    std::printf("refused: %s\n", e.what());
    return 3;
  }
}
