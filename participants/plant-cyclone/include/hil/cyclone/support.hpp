// Process plumbing of the Cyclone executables (their own, not the Fast DDS nodes'): signals, the
// monotonic clock, loggers, the domain and its participant, endpoints from the QoS presets, taking
// samples with loans, writer GUIDs for log lines.
#pragma once

#include <cstdint>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>

#include <dds/dds.h>
#include <spdlog/logger.h>

#include "hil/cyclone/config.hpp"
#include "hil/cyclone/qos.hpp"

namespace hil::cyclone {

// Exit statuses, as every executable of the testbench.
enum ExitCode : int { kExitOk = 0, kExitFailure = 1, kExitUsage = 2, kExitInterrupted = 130 };

// SIGINT/SIGTERM set a flag (the handler does nothing else); loops poll it.
void install_signal_handlers();
bool shutdown_requested();
int shutdown_signal();

// CLOCK_MONOTONIC in ns (the testbench's time base for wall_time_ns).
std::int64_t monotonic_ns();
std::string host_name();

std::shared_ptr<spdlog::logger> make_logger(const std::string& name, const std::string& level,
                                            const std::string& log_file);

// After `seconds`, exits the process with `status` even if deleting the DDS entities hangs.
void exit_if_teardown_hangs(int status, int seconds = 5);

// Throws std::runtime_error with the Cyclone error text if `rc` < 0.
dds_entity_t checked(dds_entity_t rc, const std::string& what);

// One Cyclone domain made from config_xml(options) (CYCLONEDDS_URI is not read) and one participant
// named `name` in it. Deleting it deletes every entity made in it.
class Domain {
 public:
  Domain(int domain_id, const NetworkOptions& options, const std::string& name);
  ~Domain();
  Domain(const Domain&) = delete;
  Domain& operator=(const Domain&) = delete;
  dds_entity_t participant() const { return participant_; }
  const std::string& config() const { return config_; }

  dds_entity_t writer(const dds_topic_descriptor_t& type, const char* topic,
                      const QosPreset& preset);
  dds_entity_t reader(const dds_topic_descriptor_t& type, const char* topic,
                      const QosPreset& preset);

 private:
  dds_entity_t topic(const dds_topic_descriptor_t& type, const char* name);
  std::string config_;
  dds_entity_t domain_ = 0;
  dds_entity_t participant_ = 0;
};

// Takes every available sample of `reader` (loaned) and calls on_sample(const T&, const
// dds_sample_info_t&) for each valid one. Returns the number of valid samples.
template <class T, class F>
int take_each(dds_entity_t reader, F&& on_sample) {
  constexpr int kBatch = 16;
  int valid = 0;
  for (;;) {
    void* samples[kBatch] = {};
    dds_sample_info_t infos[kBatch];
    const dds_return_t n = dds_take(reader, samples, infos, kBatch, kBatch);
    if (n <= 0) break;
    for (dds_return_t i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      ++valid;
      on_sample(*static_cast<const T*>(samples[i]), infos[i]);
    }
    dds_return_loan(reader, samples, n);
    if (n < kBatch) break;
  }
  return valid;
}

// The GUID of the writer of a received sample, as hex ("01.0f....|0.0.1.3"), or "?".
std::string writer_guid(dds_entity_t reader, dds_instance_handle_t publication_handle);

// Number of matched reliable readers of a writer (best-effort observers do not count) / of
// matched writers of a reader (0 on error).
std::uint32_t matched_readers(dds_entity_t writer);
std::uint32_t matched_writers(dds_entity_t reader);

// Copies `text` into a bounded IDL string (char[N + 1]), truncated to N characters.
template <std::size_t N>
void copy_bounded(char (&out)[N], const std::string& text) {
  const std::size_t n = text.size() < N - 1 ? text.size() : N - 1;
  std::memcpy(out, text.data(), n);
  out[n] = '\0';
}

}  // namespace hil::cyclone
