#include "hil/common/dds/endpoint.hpp"

#include <mutex>
#include <set>
#include <sstream>

#include <spdlog/spdlog.h>

namespace hil::common::dds {

namespace fdds = eprosima::fastdds::dds;
using ReturnCode = eprosima::fastrtps::types::ReturnCode_t;

namespace {

std::atomic<std::uint64_t> g_undecodable{0};  // dds::undecodable_samples()

eprosima::fastrtps::Duration_t to_duration(std::chrono::milliseconds value) {
  if (value.count() < 0) {
    value = std::chrono::milliseconds(0);
  }
  return eprosima::fastrtps::Duration_t(
      static_cast<std::int32_t>(value.count() / 1000),
      static_cast<std::uint32_t>((value.count() % 1000) * 1000000));
}

std::chrono::milliseconds left_until(std::chrono::steady_clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
      deadline - std::chrono::steady_clock::now());
  return left.count() > 0 ? left : std::chrono::milliseconds(0);
}

}  // namespace

std::string guid_string(const eprosima::fastrtps::rtps::GUID_t& guid) {
  std::ostringstream out;
  out << guid;
  return out.str();
}

std::string guid_prefix_string(const eprosima::fastrtps::rtps::GUID_t& guid) {
  std::ostringstream out;
  out << guid.guidPrefix;
  return out.str();
}

std::string writer_guid(const eprosima::fastrtps::rtps::InstanceHandle_t& publication_handle) {
  return guid_string(eprosima::fastrtps::rtps::iHandle2GUID(publication_handle));
}

std::array<std::uint8_t, 16> writer_guid_bytes(const SampleInfo& info) {
  const auto guid = eprosima::fastrtps::rtps::iHandle2GUID(info.publication_handle);
  std::array<std::uint8_t, 16> bytes{};
  for (std::size_t i = 0; i < 12; ++i) bytes[i] = guid.guidPrefix.value[i];
  for (std::size_t i = 0; i < 4; ++i) bytes[12 + i] = guid.entityId.value[i];
  return bytes;
}

hil::common::GuidPrefix writer_prefix(const SampleInfo& info) {
  const auto bytes = writer_guid_bytes(info);
  hil::common::GuidPrefix prefix{};
  for (std::size_t i = 0; i < prefix.size(); ++i) prefix[i] = bytes[i];
  return prefix;
}

std::string writer_guid(const SampleInfo& info) {
  return writer_guid(info.publication_handle);
}

std::uint64_t undecodable_samples() {
  return g_undecodable.load();
}

std::string to_string(PeerLost::Reason reason) {
  return reason == PeerLost::Reason::kLivelinessLost ? "liveliness lost" : "unmatched";
}

namespace detail {

namespace {
// The process's logger for what the endpoints report from Fast DDS threads. A copy of the
// shared pointer, taken under spdlog's registry lock: it may be null (a process that dropped
// its default logger, as hil-run once did: every such call then crashed it) and it stays valid
// while used even if the default is replaced meanwhile.
template <class... Args>
void report_warning(fmt::format_string<Args...> format, Args&&... args) noexcept {
  try {
    if (auto logger = spdlog::default_logger()) logger->warn(format, std::forward<Args>(args)...);
  } catch (...) {
  }
}
}  // namespace

void note_undecodable(const char* type_name) noexcept {
  g_undecodable.fetch_add(1);
  try {
    static std::mutex mutex;
    static std::set<std::string> seen;  // bounded: one entry per contract type name
    std::lock_guard<std::mutex> lock(mutex);
    if (seen.size() < 64 && seen.insert(type_name != nullptr ? type_name : "").second) {
      report_warning(
          "dds: a sample of type {} did not deserialize (a foreign writer's garbage or another "
          "encoding): dropped; further ones are only counted",
          type_name != nullptr ? type_name : "?");
    }
  } catch (...) {
  }
}

void log_callback_error(const std::string& topic, const char* what) noexcept {
  try {
    if (auto logger = spdlog::default_logger()) {
      logger->error("dds: reading a sample of topic '{}' failed: {}", topic, what);
    }
  } catch (...) {
  }
}

// ---------------------------------------------------------------------------------------- writer

WriterCore::WriterCore(std::string topic) : topic_(std::move(topic)) {}

void WriterCore::attach(fdds::DataWriter* writer) {
  writer_.store(writer);
}

fdds::DataWriter* WriterCore::detach() {
  std::lock_guard<std::mutex> lock(mutex_);
  matched_changed_.notify_all();
  return writer_.exchange(nullptr);
}

bool WriterCore::write(void* sample) {
  auto* writer = writer_.load();
  return writer != nullptr && writer->write(sample);
}

bool WriterCore::wait_for_matched(std::size_t count, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  return matched_changed_.wait_for(lock, timeout, [&] {
    return matched_ >= count || writer_.load() == nullptr;
  }) && matched_ >= count;
}

std::size_t WriterCore::matched_count() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return matched_;
}

std::size_t WriterCore::matched_reliable_count() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!is_reliable_reader_) return matched_;
  std::size_t count = 0;
  for (const auto& reader : matched_readers_) count += is_reliable_reader_(reader) ? 1 : 0;
  return count;
}

void WriterCore::set_reliable_reader_lookup(IsReliableReader lookup) {
  std::lock_guard<std::mutex> lock(mutex_);
  is_reliable_reader_ = std::move(lookup);
}

bool WriterCore::wait_for_acknowledgments(std::chrono::milliseconds timeout) {
  auto* writer = writer_.load();
  return writer != nullptr &&
         writer->wait_for_acknowledgments(to_duration(timeout)) == ReturnCode::RETCODE_OK;
}

void WriterCore::set_on_reader_lost(PeerLostCallback callback) {
  std::lock_guard<std::mutex> lock(mutex_);
  on_reader_lost_ = std::move(callback);
}

void WriterCore::on_publication_matched(fdds::DataWriter* /*writer*/,
                                        const fdds::PublicationMatchedStatus& info) {
  PeerLostCallback callback;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    matched_ = info.current_count > 0 ? static_cast<std::size_t>(info.current_count) : 0;
    const auto reader = eprosima::fastrtps::rtps::iHandle2GUID(info.last_subscription_handle);
    if (info.current_count_change > 0) {
      matched_readers_.insert(reader);
    } else if (info.current_count_change < 0) {
      matched_readers_.erase(reader);
    }
    if (info.current_count_change < 0 && writer_.load() != nullptr) {
      callback = on_reader_lost_;  // not once detached: its owner may be gone
    }
  }
  matched_changed_.notify_all();
  if (callback) {
    PeerLost event;
    event.reason = PeerLost::Reason::kUnmatched;
    event.topic = topic_;
    event.peer = guid_string(eprosima::fastrtps::rtps::iHandle2GUID(info.last_subscription_handle));
    event.remaining = info.current_count;
    try {
      callback(event);
    } catch (const std::exception& error) {
      log_callback_error(topic_, error.what());
    }
  }
}

void WriterCore::on_liveliness_lost(fdds::DataWriter* /*writer*/,
                                    const fdds::LivelinessLostStatus& /*status*/) {
  liveliness_lost_.fetch_add(1);
}

void WriterCore::on_offered_incompatible_qos(fdds::DataWriter* /*writer*/,
                                             const fdds::OfferedIncompatibleQosStatus& status) {
  // A foreign reader can trigger this as often as it likes: counted always, logged the first time.
  if (incompatible_qos_.fetch_add(1) != 0) return;
  report_warning(
      "dds: writer on '{}' found a reader with incompatible QoS (policy id {}; not matched, "
      "further ones only counted)",
      topic_, static_cast<int>(status.last_policy_id));
}

// ---------------------------------------------------------------------------------------- reader

ReaderCore::ReaderCore(std::string topic, WakeMode wake, DataHook on_data)
    : topic_(std::move(topic)),
      wake_(on_data ? WakeMode::kListener : wake),
      on_data_(std::move(on_data)) {}

fdds::StatusMask ReaderCore::listener_mask() const {
  fdds::StatusMask mask = fdds::StatusMask::subscription_matched();
  mask << fdds::StatusMask::liveliness_changed() << fdds::StatusMask::requested_incompatible_qos();
  if (wake_ == WakeMode::kListener) {
    mask << fdds::StatusMask::data_available();
  }
  return mask;
}

void ReaderCore::attach(fdds::DataReader* reader) {
  if (wake_ == WakeMode::kWaitSet) {
    wait_set_ = std::make_unique<fdds::WaitSet>();
    auto& condition = reader->get_statuscondition();
    condition.set_enabled_statuses(fdds::StatusMask::data_available());
    wait_set_->attach_condition(condition);
  }
  reader_.store(reader);
}

fdds::DataReader* ReaderCore::detach() {
  fdds::DataReader* reader = nullptr;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    reader = reader_.exchange(nullptr);
    ++data_generation_;
  }
  changed_.notify_all();
  if (reader != nullptr && wait_set_) {
    wait_set_->detach_condition(reader->get_statuscondition());
  }
  return reader;
}

bool ReaderCore::wait_for_data(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  if (wake_ == WakeMode::kWaitSet) {
    while (true) {
      auto* reader = reader_.load();
      if (reader == nullptr) {
        return false;
      }
      if (reader->get_unread_count() > 0) {
        return true;
      }
      const auto left = left_until(deadline);
      if (left.count() == 0) {
        return false;
      }
      fdds::ConditionSeq active;
      if (wait_set_->wait(active, to_duration(left)) != ReturnCode::RETCODE_OK) {
        return reader_.load() != nullptr && reader_.load()->get_unread_count() > 0;
      }
    }
  }
  while (true) {
    std::uint64_t generation = 0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      generation = data_generation_;
    }
    auto* reader = reader_.load();
    if (reader == nullptr) {
      return false;
    }
    if (reader->get_unread_count() > 0) {
      return true;
    }
    std::unique_lock<std::mutex> lock(mutex_);
    if (!changed_.wait_until(lock, deadline, [&] { return data_generation_ != generation; })) {
      lock.unlock();
      reader = reader_.load();
      return reader != nullptr && reader->get_unread_count() > 0;
    }
  }
}

bool ReaderCore::wait_for_matched(std::size_t count, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  return changed_.wait_for(lock, timeout, [&] {
    return matched_ >= count || reader_.load() == nullptr;
  }) && matched_ >= count;
}

std::size_t ReaderCore::matched_count() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return matched_;
}

std::size_t ReaderCore::alive_writers() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return alive_;
}

void ReaderCore::set_on_writer_lost(PeerLostCallback callback) {
  std::lock_guard<std::mutex> lock(mutex_);
  on_writer_lost_ = std::move(callback);
}

void ReaderCore::on_data_available(fdds::DataReader* reader) {
  // Detached (its participant closed the readers): inert, whatever Fast DDS still delivers.
  if (reader_.load() == nullptr) return;
  if (on_data_) {
    on_data_(reader);
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++data_generation_;
  }
  changed_.notify_all();
}

void ReaderCore::on_sample_lost(fdds::DataReader* /*reader*/,
                                const fdds::SampleLostStatus& status) {
  samples_lost_.fetch_add(static_cast<std::uint64_t>(status.total_count_change));
  report_warning("{}: {} sample(s) lost by this reader ({} in all)", topic_,
                 status.total_count_change, status.total_count);
}

void ReaderCore::on_subscription_matched(fdds::DataReader* /*reader*/,
                                         const fdds::SubscriptionMatchedStatus& info) {
  bool lost = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    matched_ = info.current_count > 0 ? static_cast<std::size_t>(info.current_count) : 0;
    lost = info.current_count_change < 0;
  }
  changed_.notify_all();
  if (lost) {
    PeerLost event;
    event.reason = PeerLost::Reason::kUnmatched;
    event.topic = topic_;
    event.peer = writer_guid(info.last_publication_handle);
    event.remaining = info.current_count;
    report(event);
  }
}

void ReaderCore::on_liveliness_changed(fdds::DataReader* /*reader*/,
                                       const fdds::LivelinessChangedStatus& status) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    alive_ = status.alive_count > 0 ? static_cast<std::size_t>(status.alive_count) : 0;
  }
  if (status.not_alive_count_change > 0) {
    PeerLost event;
    event.reason = PeerLost::Reason::kLivelinessLost;
    event.topic = topic_;
    event.peer = writer_guid(status.last_publication_handle);
    event.remaining = status.alive_count;
    report(event);
  }
}

void ReaderCore::on_requested_incompatible_qos(fdds::DataReader* /*reader*/,
                                               const fdds::RequestedIncompatibleQosStatus& status) {
  if (incompatible_qos_.fetch_add(1) != 0) return;
  report_warning(
      "dds: reader on '{}' found a writer with incompatible QoS (policy id {}; not matched, "
      "further ones only counted)",
      topic_, static_cast<int>(status.last_policy_id));
}

void ReaderCore::report(const PeerLost& event) {
  PeerLostCallback callback;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (reader_.load() == nullptr) return;  // detached: its owner may be gone
    callback = on_writer_lost_;
  }
  if (callback) {
    try {
      callback(event);
    } catch (const std::exception& error) {
      callback_errors_.fetch_add(1);
      log_callback_error(topic_, error.what());
    }
  }
}

}  // namespace detail
}  // namespace hil::common::dds
