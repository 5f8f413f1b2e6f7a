// The status side of the node runtime (node.hpp): the ParticipantStatus heartbeat, its IDL
// forms (lifecycle state, timing summary, rejections) and the node's command-line options.
#include <unistd.h>

#include "hil/framework/node.hpp"

namespace hil::common {

namespace {

std::string host_name() {
  char buffer[256] = {};
  if (gethostname(buffer, sizeof buffer - 1) != 0) return "unknown";
  return buffer;
}

}  // namespace

hil::TimingSummary to_idl(const TimingStats& stats) {
  hil::TimingSummary out;
  out.count(stats.count);
  out.p50_ns(stats.p50_ns);
  out.p99_ns(stats.p99_ns);
  out.max_ns(stats.max_ns);
  for (std::size_t i = 0; i < kCoarseBins; ++i) out.histogram()[i] = stats.coarse[i];
  return out;
}

void add_node_options(CLI::App& app, NodeOptions& options) {
  add_common_options(app, options.common, kAllOptions);
  dds::add_transport_extra_options(app, options.transport_extras);
  app.add_option("--config-timeout-s", options.config_timeout_s,
                 "how long to wait for the run configuration")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
}

StatusPublisher::StatusPublisher(dds::Participant& participant, const std::string& name,
                                 std::chrono::milliseconds period,
                                 std::function<void(hil::ParticipantStatus&)> fill,
                                 std::function<void()> every_10ms)
    : period_(period), fill_(std::move(fill)), every_10ms_(std::move(every_10ms)) {
  writer_ = participant.make_writer<hil::ParticipantStatus, hil::ParticipantStatusPubSubType>(
      topics::kStatus, dds::status_qos());
  status_.participant(name);
  status_.host(host_name());
  status_.pid(static_cast<std::int32_t>(getpid()));
  status_.state(hil::STATE_STARTING);
  status_.mode(hil::MODE_LOCKSTEP);
}

StatusPublisher::~StatusPublisher() {
  stop();
}

void StatusPublisher::start() {
  if (!thread_.joinable()) thread_ = std::thread([this] { loop(); });
}

void StatusPublisher::stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

bool StatusPublisher::set_state(hil::LifecycleState state, const std::string& message) {
  if (!update_state(state, message)) return false;
  publish();
  return true;
}

bool StatusPublisher::update_state(hil::LifecycleState state, const std::string& message) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (status_.state() == state && status_.message().to_string() == message) return false;
  status_.state(state);
  status_.message(message.substr(0, 511));  // ParticipantStatus.message is a string<512>
  return true;
}

hil::LifecycleState StatusPublisher::state() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return status_.state();
}

void StatusPublisher::publish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (fill_) fill_(status_);
  status_.heartbeat(status_.heartbeat() + 1);
  status_.wall_time_ns(monotonic_ns());
  writer_.write(status_);
}

void StatusPublisher::wait_delivered(std::chrono::milliseconds timeout) {
  writer_.wait_for_acknowledgments(timeout);
}

void StatusPublisher::loop() {
  while (!stop_.load()) {
    // The watchdog first: a write can block (a dead peer's shared-memory port).
    if (every_10ms_) every_10ms_();
    publish();
    const auto deadline = std::chrono::steady_clock::now() + period_;
    while (!stop_.load() && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      if (every_10ms_) every_10ms_();
    }
  }
}

void fill_rejections(hil::ParticipantStatus& status, const RejectionLog& rejections) {
  const auto counts = rejections.by_reason();
  status.rejected_by_reason().clear();
  for (std::size_t i = 0; i < counts.size(); ++i) {
    if (counts[i] == 0) continue;
    hil::RejectionCount count;
    count.reason(to_string(static_cast<RejectReason>(i)));
    count.count(counts[i]);
    status.rejected_by_reason().push_back(count);
  }
  // Samples that never became data (they did not deserialize): counted by the type support.
  const std::uint64_t undecodable = dds::undecodable_samples();
  if (undecodable > 0 && status.rejected_by_reason().size() < 8) {
    hil::RejectionCount count;
    count.reason("undecodable");
    count.count(undecodable);
    status.rejected_by_reason().push_back(count);
  }
  status.rejected_samples(rejections.total() + undecodable);
  status.foreign_writers(rejections.foreign_writers());
}

// LifecyclePhase has the order and values of the IDL's LifecycleState (lifecycle.hpp), so the two
// convert by value; the checks below keep it so.
static_assert(hil::STATE_STARTING == static_cast<int>(LifecyclePhase::kStarting) &&
              hil::STATE_READY == static_cast<int>(LifecyclePhase::kReady) &&
              hil::STATE_RUNNING == static_cast<int>(LifecyclePhase::kRunning) &&
              hil::STATE_PAUSED == static_cast<int>(LifecyclePhase::kPaused) &&
              hil::STATE_FINISHED == static_cast<int>(LifecyclePhase::kFinished) &&
              hil::STATE_ERROR == static_cast<int>(LifecyclePhase::kError));

hil::LifecycleState to_idl_state(LifecyclePhase phase) {
  return static_cast<hil::LifecycleState>(phase);
}

LifecyclePhase to_phase(hil::LifecycleState state) {
  const auto value = static_cast<long>(state);
  if (value < static_cast<long>(hil::STATE_STARTING) ||
      value > static_cast<long>(hil::STATE_ERROR)) {
    return LifecyclePhase::kError;  // a value no IDL state has (a foreign writer): not usable
  }
  return static_cast<LifecyclePhase>(value);
}

}  // namespace hil::common
