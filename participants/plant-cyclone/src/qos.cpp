// Mirrors the QoS presets of the Fast DDS processes (common/src/dds/qos.cpp) policy by policy, so
// that each Cyclone endpoint matches its Fast DDS counterpart (hil/cyclone/qos.hpp says which
// differ on purpose). It cannot share them: those are Fast DDS C++ QoS objects, this is Cyclone's
// C dds_qos_t, and hil_dds links Fast DDS, which this plant must not.
#include "hil/cyclone/qos.hpp"

#include <stdexcept>

namespace hil::cyclone {
namespace {

dds_duration_t lease(std::chrono::milliseconds value) {
  return value.count() <= 0 ? DDS_INFINITY : DDS_MSECS(value.count());
}

Qos common_qos(const QosPreset& preset, std::int32_t depth, bool keep_all) {
  if (depth < 1) throw std::invalid_argument("QoS preset: history depth must be >= 1");
  Qos qos(dds_create_qos());
  // max_blocking_time: the Fast DDS writers' 100 ms (ignored on a reader).
  dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(
      qos.get(), preset.transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
  if (keep_all) {
    // Bounded: a full history holds reliable deliveries back (qos.hpp), it does not grow.
    dds_qset_history(qos.get(), DDS_HISTORY_KEEP_ALL, 0);
    dds_qset_resource_limits(qos.get(), depth, DDS_LENGTH_UNLIMITED, depth);
  } else {
    dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, depth);
  }
  // Requested (reader) lease equal to the offered (writer) one: the tightest that still matches.
  dds_qset_liveliness(qos.get(), DDS_LIVELINESS_AUTOMATIC, lease(preset.liveliness_lease));
  // Plain CDR only: Fast DDS 2.9 neither writes nor announces XCDR2.
  const dds_data_representation_id_t xcdr1[] = {DDS_DATA_REPRESENTATION_XCDR1};
  dds_qset_data_representation(qos.get(), 1, xcdr1);
  return qos;
}

}  // namespace

QosPreset per_step_qos(std::int32_t depth) {
  QosPreset preset;
  preset.writer_depth = depth;
  preset.reader_depth = kKeepAllReaderSamples;
  preset.reader_keep_all = true;
  preset.liveliness_lease = kLivelinessLease;
  return preset;
}

QosPreset durable_qos() {
  QosPreset preset;
  preset.writer_depth = 1;
  preset.reader_depth = 1;
  preset.transient_local = true;
  return preset;
}

QosPreset status_qos() {
  QosPreset preset;
  preset.writer_depth = 1;
  preset.reader_depth = kKeepAllReaderSamples;
  preset.reader_keep_all = true;
  preset.liveliness_lease = kLivelinessLease;
  return preset;
}

Qos writer_qos(const QosPreset& preset) {
  return common_qos(preset, preset.writer_depth, false);
}

Qos reader_qos(const QosPreset& preset) {
  return common_qos(preset, preset.reader_depth, preset.reader_keep_all);
}

}  // namespace hil::cyclone
