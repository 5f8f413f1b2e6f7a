// The QoS presets have the intended kinds (no participants created).
#include <gtest/gtest.h>

#include <stdexcept>

#include "hil/common/dds/qos.hpp"

namespace hdds = hil::common::dds;
namespace fdds = eprosima::fastdds::dds;
using namespace std::chrono_literals;

TEST(dds_qos, PerStepIsReliableVolatileKeepLastWithShortLiveliness) {
  const auto preset = hdds::per_step_qos();
  const auto writer = hdds::writer_qos(preset);
  const auto reader = hdds::reader_qos(preset);
  EXPECT_EQ(writer.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(reader.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(writer.durability().kind, fdds::VOLATILE_DURABILITY_QOS);
  EXPECT_EQ(reader.durability().kind, fdds::VOLATILE_DURABILITY_QOS);
  EXPECT_EQ(writer.history().kind, fdds::KEEP_LAST_HISTORY_QOS);
  EXPECT_EQ(writer.history().depth, 8);
  EXPECT_EQ(reader.history().depth, 8);
  EXPECT_EQ(writer.publish_mode().kind, fdds::SYNCHRONOUS_PUBLISH_MODE);
  EXPECT_EQ(writer.liveliness().kind, fdds::AUTOMATIC_LIVELINESS_QOS);
  EXPECT_EQ(writer.liveliness().lease_duration, eprosima::fastrtps::Duration_t(0, 200000000));
  EXPECT_LT(writer.liveliness().announcement_period, writer.liveliness().lease_duration);
  // Offered lease <= requested lease, or they do not match.
  EXPECT_EQ(reader.liveliness().lease_duration, writer.liveliness().lease_duration);
  EXPECT_EQ(writer.data_sharing().kind(), fdds::AUTO);
  EXPECT_EQ(hdds::writer_qos(hdds::per_step_qos(32)).history().depth, 32);
}

TEST(dds_qos, DurableIsReliableTransientLocalKeepLastOne) {
  const auto writer = hdds::writer_qos(hdds::durable_qos());
  const auto reader = hdds::reader_qos(hdds::durable_qos());
  EXPECT_EQ(writer.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(writer.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(reader.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(writer.history().depth, 1);
  EXPECT_EQ(reader.history().depth, 1);
  EXPECT_EQ(writer.liveliness().lease_duration, eprosima::fastrtps::c_TimeInfinite);
}

TEST(dds_qos, StatusIsReliableKeepLastOnePerWriterAndDeeperOnTheReader) {
  const auto writer = hdds::writer_qos(hdds::status_qos());
  const auto reader = hdds::reader_qos(hdds::status_qos());
  EXPECT_EQ(writer.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(reader.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(writer.durability().kind, fdds::VOLATILE_DURABILITY_QOS);
  EXPECT_EQ(writer.history().depth, 1);
  EXPECT_GE(reader.history().depth, 16);
  EXPECT_EQ(writer.liveliness().lease_duration, eprosima::fastrtps::Duration_t(0, 200000000));
}

TEST(dds_qos, RejectsNonsense) {
  auto preset = hdds::per_step_qos();
  preset.writer_depth = 0;
  EXPECT_THROW(hdds::writer_qos(preset), std::runtime_error);
  preset = hdds::per_step_qos();
  preset.liveliness_announcement = 300ms;
  EXPECT_THROW(hdds::writer_qos(preset), std::runtime_error);
}
