// The testbench's QoS presets (common/src/dds/qos.cpp, docs/topics.md) for Cyclone DDS endpoints.
// Every policy that takes part in RTPS matching is set explicitly to what the Fast DDS side uses,
// so each Cyclone endpoint matches its Fast DDS counterpart:
//   reliability RELIABLE (writer max_blocking_time 100 ms), durability VOLATILE or TRANSIENT_LOCAL,
//   history KEEP_LAST depth (writer and reader depths as the Fast DDS presets), liveliness
//   AUTOMATIC with the preset's lease (200 ms; infinite for the durable preset), data
//   representation XCDR1 (what Fast DDS 2.9 writes for final types).
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>

#include <dds/dds.h>

namespace hil::cyclone {

struct QosPreset {
  std::int32_t writer_depth = 8;
  std::int32_t reader_depth = 8;
  bool transient_local = false;
  std::chrono::milliseconds liveliness_lease{0};  // 0: infinite
};

inline constexpr std::chrono::milliseconds kLivelinessLease{200};

// per_step_qos(depth): reliable, volatile, keep-last depth on both sides, liveliness 200 ms.
QosPreset per_step_qos(std::int32_t depth = 8);
// durable_qos(): reliable, transient-local, keep-last 1 on both sides, infinite liveliness lease.
QosPreset durable_qos();
// status_qos(reader_depth): reliable, volatile, writer keep-last 1, reader keep-last reader_depth,
// liveliness 200 ms.
QosPreset status_qos(std::int32_t reader_depth = 32);

struct QosDeleter {
  void operator()(dds_qos_t* qos) const { dds_delete_qos(qos); }
};
using Qos = std::unique_ptr<dds_qos_t, QosDeleter>;

Qos writer_qos(const QosPreset& preset);
Qos reader_qos(const QosPreset& preset);

}  // namespace hil::cyclone
