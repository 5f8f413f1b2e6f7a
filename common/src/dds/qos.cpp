#include "hil/common/dds/qos.hpp"

#include <stdexcept>

#include "hil/common/enum_names.hpp"

namespace hil::common::dds {

namespace fdds = eprosima::fastdds::dds;

namespace {

eprosima::fastrtps::Duration_t duration(std::chrono::milliseconds value) {
  if (value.count() <= 0) {
    return eprosima::fastrtps::c_TimeInfinite;
  }
  return eprosima::fastrtps::Duration_t(
      static_cast<std::int32_t>(value.count() / 1000),
      static_cast<std::uint32_t>((value.count() % 1000) * 1000000));
}

void check(const QosPreset& preset) {
  if (preset.writer_depth < 1 || preset.reader_depth < 1) {
    throw std::runtime_error("QoS preset " + to_string(preset.topic_class) +
                             ": history depth must be >= 1");
  }
  if (preset.liveliness_lease.count() > 0 &&
      (preset.liveliness_announcement.count() <= 0 ||
       preset.liveliness_announcement >= preset.liveliness_lease)) {
    throw std::runtime_error("QoS preset " + to_string(preset.topic_class) +
                             ": liveliness announcement must be positive and below the lease");
  }
}

}  // namespace

QosPreset per_step_qos(std::int32_t depth, std::chrono::milliseconds liveliness_lease) {
  QosPreset preset;
  preset.topic_class = TopicClass::kPerStep;
  preset.writer_depth = depth;
  preset.reader_depth = depth;
  preset.liveliness_lease = liveliness_lease;
  preset.liveliness_announcement = liveliness_lease / 4;
  return preset;
}

QosPreset durable_qos() {
  QosPreset preset;
  preset.topic_class = TopicClass::kDurable;
  preset.writer_depth = 1;
  preset.reader_depth = 1;
  preset.transient_local = true;
  return preset;
}

QosPreset status_qos(std::int32_t reader_depth) {
  QosPreset preset;
  preset.topic_class = TopicClass::kStatus;
  preset.writer_depth = 1;
  preset.reader_depth = reader_depth;
  preset.liveliness_lease = kDefaultLivelinessLease;
  preset.liveliness_announcement = kDefaultLivelinessAnnouncement;
  return preset;
}

fdds::TopicQos topic_qos(const QosPreset& preset) {
  check(preset);
  fdds::TopicQos qos = fdds::TOPIC_QOS_DEFAULT;
  qos.reliability().kind =
      preset.reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
  qos.durability().kind =
      preset.transient_local ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
  qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  qos.history().depth = preset.writer_depth;
  return qos;
}

fdds::DataWriterQos writer_qos(const QosPreset& preset) {
  check(preset);
  fdds::DataWriterQos qos = fdds::DATAWRITER_QOS_DEFAULT;
  qos.reliability().kind =
      preset.reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
  qos.reliability().max_blocking_time = eprosima::fastrtps::Duration_t(0, 100000000);  // 100 ms
  qos.durability().kind =
      preset.transient_local ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
  qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  qos.history().depth = preset.writer_depth;
  // Synchronous: write() hands the sample to the transport in the caller's thread, no extra
  // thread hop (the lowest latency; the samples are small, so nothing blocks for long).
  qos.publish_mode().kind = fdds::SYNCHRONOUS_PUBLISH_MODE;
  qos.liveliness().kind = fdds::AUTOMATIC_LIVELINESS_QOS;
  qos.liveliness().lease_duration = duration(preset.liveliness_lease);
  qos.liveliness().announcement_period = duration(preset.liveliness_announcement);
  // Data-sharing: left to Fast DDS (AUTO), see docs/topics.md.
  if (preset.topic_class == TopicClass::kPerStep) {
    // A dropped datagram (a full shared-memory port queue, a lost UDP packet) is repaired only
    // after the reader learns of it from a heartbeat: Fast DDS's default period, 3 s, is longer
    // than a step's timeout (2 s). 50 ms bounds the repair of a per-step sample.
    qos.reliable_writer_qos().times.heartbeatPeriod = duration(kPerStepHeartbeatPeriod);
  }
  return qos;
}

fdds::DataReaderQos reader_qos(const QosPreset& preset) {
  check(preset);
  fdds::DataReaderQos qos = fdds::DATAREADER_QOS_DEFAULT;
  qos.reliability().kind =
      preset.reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
  qos.durability().kind =
      preset.transient_local ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
  qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  qos.history().depth = preset.reader_depth;
  qos.liveliness().kind = fdds::AUTOMATIC_LIVELINESS_QOS;
  // Requested lease must be >= the offered one; equal is the tightest that still matches.
  qos.liveliness().lease_duration = duration(preset.liveliness_lease);
  return qos;
}

std::string to_string(TopicClass topic_class) {
  static constexpr EnumName<TopicClass> kNames[] = {{TopicClass::kPerStep, "per-step"},
                                                    {TopicClass::kDurable, "durable"},
                                                    {TopicClass::kStatus, "status"}};
  return name_of(topic_class, kNames, "unknown");
}

}  // namespace hil::common::dds
