// What hil-monitor's live subcommands share (live_commands.hpp): the contract's topics, each with
// its type and a subscriber that hands over every sample as text with its arrival and stamps, and
// a sleep that ^C ends.
#include <cstdio>
#include <thread>
#include <type_traits>
#include <utility>

#include "hil/ActuatorCommandPubSubTypes.h"
#include "hil/ActuatorOutputPubSubTypes.h"
#include "hil/ClockTickPubSubTypes.h"
#include "hil/ControllerDiagnosticsPubSubTypes.h"
#include "hil/ParticipantStatusPubSubTypes.h"
#include "hil/PlantStatePubSubTypes.h"
#include "hil/ReferencePubSubTypes.h"
#include "hil/RunConfigPubSubTypes.h"
#include "hil/StepAckPubSubTypes.h"
#include "hil/monitor/format.hpp"
#include "hil/monitor/observer.hpp"
#include "live_commands.hpp"

namespace hil::monitor {

using namespace hil::common;

namespace {

template <class T, class = void>
struct HasStepStamp : std::false_type {};
template <class T>
struct HasStepStamp<T, std::void_t<decltype(std::declval<const T&>().stamp().step())>>
    : std::true_type {};

template <class T, class PubSubType>
Subscribe subscriber(const char* topic, hdds::QosPreset qos) {
  return [topic, qos](hdds::Participant& participant, const OnSample& on_sample) {
    return std::make_shared<hdds::Reader<T, PubSubType>>(participant.make_reader<T, PubSubType>(
        topic, qos, [on_sample](const T& sample, const hdds::SampleInfo& info) {
          SampleMeta meta;
          meta.arrival_ns = monotonic_ns();
          meta.source_ns = info.source_timestamp.to_ns();
          if constexpr (HasStepStamp<T>::value) {
            meta.has_step = true;
            meta.step = sample.stamp().step();
          }
          on_sample(hil::monitor::format(sample), meta);
        }));
  };
}

// A per-step topic's subscriber, with the observer's QoS (hil::monitor::observer_qos).
template <class T, class PubSubType>
Subscribe per_step(const char* topic, std::int32_t depth = kRealtimeDataDepth) {
  return subscriber<T, PubSubType>(topic, hil::monitor::observer_qos(hdds::per_step_qos(depth)));
}

}  // namespace

const std::map<std::string, TopicEntry>& known_topics() {
  static const std::map<std::string, TopicEntry> table = {
      {topics::kPlantState,
       {"hil::PlantState",
        per_step<hil::PlantState, hil::PlantStatePubSubType>(topics::kPlantState)}},
      {topics::kActuatorCommand,
       {"hil::ActuatorCommand",
        per_step<hil::ActuatorCommand, hil::ActuatorCommandPubSubType>(topics::kActuatorCommand)}},
      {topics::kActuatorOutput,
       {"hil::ActuatorOutput",
        per_step<hil::ActuatorOutput, hil::ActuatorOutputPubSubType>(topics::kActuatorOutput)}},
      {topics::kReference,
       {"hil::Reference", per_step<hil::Reference, hil::ReferencePubSubType>(topics::kReference)}},
      {topics::kDiagnostics,
       {"hil::ControllerDiagnostics",
        per_step<hil::ControllerDiagnostics, hil::ControllerDiagnosticsPubSubType>(
            topics::kDiagnostics)}},
      {topics::kTick,
       {"hil::ClockTick", per_step<hil::ClockTick, hil::ClockTickPubSubType>(topics::kTick)}},
      {topics::kControl,
       {"hil::ClockTick",
        per_step<hil::ClockTick, hil::ClockTickPubSubType>(topics::kControl, 64)}},
      {topics::kAck,
       {"hil::StepAck", per_step<hil::StepAck, hil::StepAckPubSubType>(topics::kAck)}},
      {topics::kStatus,
       {"hil::ParticipantStatus",
        subscriber<hil::ParticipantStatus, hil::ParticipantStatusPubSubType>(
            topics::kStatus, hil::monitor::observer_qos(hdds::status_qos(64)))}},
      {topics::kRunConfig,
       {"hil::RunConfig", subscriber<hil::RunConfig, hil::RunConfigPubSubType>(
                              topics::kRunConfig, hdds::durable_qos())}},
  };
  return table;
}

std::string known_list() {
  std::string out;
  for (const auto& [name, entry] : known_topics()) out += (out.empty() ? "" : ", ") + name;
  return out;
}

const TopicEntry* find_topic(const std::string& topic) {
  const auto it = known_topics().find(topic);
  if (it == known_topics().end()) {
    std::fprintf(stderr, "hil-monitor: unknown topic '%s' (known: %s)\n", topic.c_str(),
                 known_list().c_str());
    return nullptr;
  }
  return &it->second;
}

bool sleep_interruptible(std::chrono::milliseconds total) {
  const auto end = std::chrono::steady_clock::now() + total;
  while (std::chrono::steady_clock::now() < end) {
    if (Shutdown::requested()) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

}  // namespace hil::monitor
