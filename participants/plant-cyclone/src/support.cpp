// Mirrors two things of the Fast DDS processes. The DDS half (the domain and its one participant,
// typed endpoints from the QoS presets, taking samples, writer GUIDs, matched counts) is
// common/src/dds/ (participant.cpp, endpoint.cpp) on Cyclone's C API: it cannot be shared, hil_dds
// links Fast DDS. The process half (signal flag, logger, teardown bound) has a twin in hil_process
// (common/src/process.cpp), which this plant links; it is kept because it differs in what a user
// sees: the log line pattern, the teardown message, SIGPIPE ignored and no crash backtrace
// handler. The monotonic clock is hil_process's.
#include "hil/cyclone/support.hpp"

#include <unistd.h>
#include <csignal>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>
#include <vector>

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "hil/common/process.hpp"

namespace hil::cyclone {
namespace {

std::atomic<int> g_signal{0};

extern "C" void on_signal(int signal_number) {
  g_signal.store(signal_number);
}

}  // namespace

void install_signal_handlers() {
  struct sigaction action {};
  action.sa_handler = on_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
}

bool shutdown_requested() {
  return g_signal.load() != 0;
}

int shutdown_signal() {
  return g_signal.load();
}

std::int64_t monotonic_ns() {
  return common::monotonic_ns();
}

std::string host_name() {
  char buffer[256] = {};
  if (gethostname(buffer, sizeof buffer - 1) != 0) return "unknown";
  return buffer;
}

std::shared_ptr<spdlog::logger> make_logger(const std::string& name, const std::string& level,
                                            const std::string& log_file) {
  std::vector<spdlog::sink_ptr> sinks;
  sinks.push_back(std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  if (!log_file.empty()) {
    sinks.push_back(std::make_shared<spdlog::sinks::basic_file_sink_mt>(log_file, true));
  }
  auto logger = std::make_shared<spdlog::logger>(name, sinks.begin(), sinks.end());
  logger->set_pattern("[%H:%M:%S.%e] [%n] [%^%l%$] %v");
  logger->set_level(spdlog::level::from_str(level));
  logger->flush_on(spdlog::level::info);
  return logger;
}

void exit_if_teardown_hangs(int status, int seconds) {
  std::thread([status, seconds] {
    std::this_thread::sleep_for(std::chrono::seconds(seconds));
    std::fprintf(stderr, "teardown did not finish within %d s: exit %d\n", seconds, status);
    std::_Exit(status);
  }).detach();
}

dds_entity_t checked(dds_entity_t rc, const std::string& what) {
  if (rc < 0) throw std::runtime_error(what + ": " + dds_strretcode(rc));
  return rc;
}

Domain::Domain(int domain_id, const NetworkOptions& options, const std::string& name)
    : config_(config_xml(options)) {
  // An explicit configuration: Cyclone then ignores CYCLONEDDS_URI (checked,
  // docs/cyclone-plant.md).
  domain_ = checked(dds_create_domain(static_cast<dds_domainid_t>(domain_id), config_.c_str()),
                    "dds_create_domain " + std::to_string(domain_id));
  Qos qos(dds_create_qos());
  dds_qset_entity_name(qos.get(), name.c_str());
  participant_ = dds_create_participant(static_cast<dds_domainid_t>(domain_id), qos.get(), nullptr);
  if (participant_ < 0) {
    dds_delete(domain_);
    throw std::runtime_error("dds_create_participant: " +
                             std::string(dds_strretcode(participant_)));
  }
}

Domain::~Domain() {
  if (participant_ > 0) dds_delete(participant_);
  if (domain_ > 0) dds_delete(domain_);
}

dds_entity_t Domain::topic(const dds_topic_descriptor_t& type, const char* name) {
  return checked(dds_create_topic(participant_, &type, name, nullptr, nullptr),
                 std::string("topic ") + name);
}

dds_entity_t Domain::writer(const dds_topic_descriptor_t& type, const char* name,
                            const QosPreset& preset) {
  const Qos qos = writer_qos(preset);
  return checked(dds_create_writer(participant_, topic(type, name), qos.get(), nullptr),
                 std::string("writer of ") + name);
}

dds_entity_t Domain::reader(const dds_topic_descriptor_t& type, const char* name,
                            const QosPreset& preset) {
  const Qos qos = reader_qos(preset);
  return checked(dds_create_reader(participant_, topic(type, name), qos.get(), nullptr),
                 std::string("reader of ") + name);
}

std::string writer_guid(dds_entity_t reader, dds_instance_handle_t publication_handle) {
  dds_builtintopic_endpoint_t* endpoint =
      dds_get_matched_publication_data(reader, publication_handle);
  if (endpoint == nullptr) return "?";
  std::string out;
  char buffer[4];
  for (int i = 0; i < 16; ++i) {
    std::snprintf(buffer, sizeof buffer, "%02x", endpoint->key.v[i]);
    out += buffer;
    if (i == 11)
      out += '|';
    else if (i < 15)
      out += '.';
  }
  dds_builtintopic_free_endpoint(endpoint);
  return out;
}

std::uint32_t matched_readers(dds_entity_t writer) {
  // Only readers that asked for reliable delivery count, as in the Fast DDS nodes
  // (Writer::matched_reliable_count): a best-effort observer (hil-monitor, hil-rig-check) matched
  // first must not make this plant READY before the run's consumers are matched (state 0 would be
  // lost and the run stall at step 0; seen in 3 of 26 hil-rig-check runs).
  dds_instance_handle_t handles[64];
  const dds_return_t n = dds_get_matched_subscriptions(writer, handles, 64);
  if (n < 0) return 0;
  std::uint32_t reliable = 0;
  for (dds_return_t i = 0; i < n && i < 64; ++i) {
    dds_builtintopic_endpoint_t* reader = dds_get_matched_subscription_data(writer, handles[i]);
    if (reader == nullptr) continue;
    dds_reliability_kind_t kind = DDS_RELIABILITY_BEST_EFFORT;
    dds_duration_t blocking = 0;
    if (reader->qos != nullptr && dds_qget_reliability(reader->qos, &kind, &blocking) &&
        kind == DDS_RELIABILITY_RELIABLE) {
      ++reliable;
    }
    dds_builtintopic_free_endpoint(reader);
  }
  return reliable;
}

std::uint32_t matched_writers(dds_entity_t reader) {
  dds_subscription_matched_status_t status{};
  if (dds_get_subscription_matched_status(reader, &status) < 0) return 0;
  return status.current_count;
}

}  // namespace hil::cyclone
