// QoS presets of the testbench's topic classes. See docs/topics.md for which topic uses which and
// why, and docs/latency.md for what the per-step preset costs.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/qos/TopicQos.hpp>

namespace hil::common::dds {

enum class TopicClass {
  kPerStep,  // ticks, acks, plant state, command, output, reference, diagnostics, probe
  kDurable,  // run configuration: late joiners get the last sample
  kStatus,   // participant status / heartbeat
};

struct QosPreset {
  TopicClass topic_class = TopicClass::kPerStep;
  // History depth of the writer and of the reader (keep-last). On a non-keyed topic the reader's
  // depth is shared by all its writers: make it >= writers x samples in flight.
  std::int32_t writer_depth = 8;
  std::int32_t reader_depth = 8;
  bool transient_local = false;
  bool reliable = true;
  // Writer liveliness: AUTOMATIC, asserted by the participant every `liveliness_announcement`;
  // a reader notices a dead writer after `liveliness_lease`. Zero lease = infinite (no detection).
  std::chrono::milliseconds liveliness_lease{0};
  std::chrono::milliseconds liveliness_announcement{0};
};

inline constexpr std::int32_t kDefaultPerStepDepth = 8;
inline constexpr std::chrono::milliseconds kDefaultLivelinessLease{200};
inline constexpr std::chrono::milliseconds kDefaultLivelinessAnnouncement{50};
// Heartbeat period of per-step writers (Fast DDS's default is 3 s): how soon a lost sample is
// repaired.
inline constexpr std::chrono::milliseconds kPerStepHeartbeatPeriod{50};

// Reliable, volatile, keep-last `depth` on both sides, liveliness AUTOMATIC with a short lease,
// synchronous publishing.
QosPreset per_step_qos(std::int32_t depth = kDefaultPerStepDepth,
                       std::chrono::milliseconds liveliness_lease = kDefaultLivelinessLease);
// Reliable, transient-local, keep-last 1 on both sides, infinite liveliness lease.
QosPreset durable_qos();
// Reliable, volatile, writer keep-last 1, reader keep-last `reader_depth` (one status topic, many
// writers), liveliness AUTOMATIC with the short lease.
QosPreset status_qos(std::int32_t reader_depth = 32);

eprosima::fastdds::dds::TopicQos topic_qos(const QosPreset& preset);
eprosima::fastdds::dds::DataWriterQos writer_qos(const QosPreset& preset);
eprosima::fastdds::dds::DataReaderQos reader_qos(const QosPreset& preset);

std::string to_string(TopicClass topic_class);

}  // namespace hil::common::dds
