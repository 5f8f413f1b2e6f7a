// The testbench's QoS presets (common/src/dds/qos.cpp, docs/topics.md) for Cyclone DDS endpoints.
// Every policy that takes part in RTPS matching is set explicitly to what the Fast DDS side uses,
// so each Cyclone endpoint matches its Fast DDS counterpart:
//   reliability RELIABLE (writer max_blocking_time 100 ms), durability VOLATILE or TRANSIENT_LOCAL,
//   history KEEP_LAST depth on the writers (the Fast DDS presets' depths), liveliness
//   AUTOMATIC with the preset's lease (200 ms; infinite for the durable preset), data
//   representation XCDR1 (what Fast DDS 2.9 writes for final types).
// History is not matched, and the per-step and status readers differ from Fast DDS's on purpose:
// KEEP_ALL within resource limits. This plant takes its samples in its own thread (a waitset), so
// samples pile up in a reader's history while that thread is not running; on a non-keyed topic
// every writer shares the one history, and with KEEP_LAST a foreign writer's flood evicts the
// run's own sample before it is taken (seen: the plant never saw the actuator's output of a step
// and the clock aborted the run). A full KEEP_ALL reader instead holds reliable deliveries back
// until the plant has taken what is there (Cyclone retries the store): nothing of the run is lost,
// a flood only delays it. (The Fast DDS nodes take each sample in the listener, in the thread that
// delivers it, so their histories do not pile up.)
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>

#include <dds/dds.h>

namespace hil::cyclone {

struct QosPreset {
  std::int32_t writer_depth = 8;
  std::int32_t reader_depth = 8;  // KEEP_LAST depth, or with reader_keep_all its max_samples
  bool reader_keep_all = false;
  bool transient_local = false;
  std::chrono::milliseconds liveliness_lease{0};  // 0: infinite
};

inline constexpr std::chrono::milliseconds kLivelinessLease{200};

// A KEEP_ALL reader's bound (max_samples): room for a flood while the plant's thread is away.
inline constexpr std::int32_t kKeepAllReaderSamples = 256;

// per_step_qos(depth): reliable, volatile, writer keep-last depth, reader keep-all (at most
// kKeepAllReaderSamples), liveliness 200 ms.
QosPreset per_step_qos(std::int32_t depth = 8);
// durable_qos(): reliable, transient-local, keep-last 1 on both sides, infinite liveliness lease.
QosPreset durable_qos();
// status_qos(): reliable, volatile, writer keep-last 1, reader keep-all (at most
// kKeepAllReaderSamples), liveliness 200 ms.
QosPreset status_qos();

struct QosDeleter {
  void operator()(dds_qos_t* qos) const { dds_delete_qos(qos); }
};
using Qos = std::unique_ptr<dds_qos_t, QosDeleter>;

Qos writer_qos(const QosPreset& preset);
Qos reader_qos(const QosPreset& preset);

}  // namespace hil::cyclone
