// Typed writer and reader handles over the fastddsgen-generated types. They are made by
// Participant::make_writer / make_reader, which owns the DDS entities; a handle is cheap to copy
// and becomes inert (write/take return false) once its Participant is destroyed.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "hil/common/trust.hpp"

#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

namespace hil::common::dds {

using SampleInfo = eprosima::fastdds::dds::SampleInfo;

// "01.0f.xx.xx.xx.xx.xx.xx.xx.xx.xx.xx|0.0.1.3": the full GUID of a DDS endpoint.
std::string guid_string(const eprosima::fastrtps::rtps::GUID_t& guid);
// "01.0f.xx.xx.xx.xx.xx.xx.xx.xx.xx.xx": the participant part of a GUID.
std::string guid_prefix_string(const eprosima::fastrtps::rtps::GUID_t& guid);
// The GUID of the writer of a received sample (for "rejected sample from writer X").
std::string writer_guid(const SampleInfo& info);
std::string writer_guid(const eprosima::fastrtps::rtps::InstanceHandle_t& publication_handle);
// The 16 bytes of a received sample's writer GUID: its participant's GUID prefix is the first 12.
std::array<std::uint8_t, 16> writer_guid_bytes(const SampleInfo& info);
// The GUID prefix of a received sample's writer: its DDS participant (hil/common/trust.hpp).
hil::common::GuidPrefix writer_prefix(const SampleInfo& info);

// A matched peer went away: reported on the reader (writer lost) or the writer (reader lost).
struct PeerLost {
  enum class Reason {
    kLivelinessLost,  // reader side: the writer's liveliness lease expired (process dead or stuck)
    kUnmatched,       // the peer endpoint was deleted or its participant's lease expired
  };
  Reason reason = Reason::kUnmatched;
  std::string topic;
  std::string peer;            // GUID of the endpoint that went away
  std::int32_t remaining = 0;  // matched peers (kUnmatched) or alive writers (kLivelinessLost) left
};
using PeerLostCallback = std::function<void(const PeerLost&)>;
std::string to_string(PeerLost::Reason reason);

// How Reader::wait_for_data is woken: a condition variable fed by the reader's listener, or a
// WaitSet on the reader's status condition. docs/latency.md compares the two.
enum class WakeMode { kListener, kWaitSet };

template <class T>
struct Received {
  T data;
  SampleInfo info;
};

// Samples this process received that did not deserialize (garbage from a foreign writer under a
// contract type's name, or another vendor's incompatible encoding): counted, never used.
std::uint64_t undecodable_samples();

namespace detail {

// Counts one undecodable sample; logs the first of each type (any thread, cannot fail).
void note_undecodable(const char* type_name) noexcept;

// The generated type support with a deserializer that cannot throw: fastcdr throws on some
// malformed input (a bool byte that is neither 0 nor 1, BadParamException) that the generated
// code does not catch, and an exception out of take_next_sample would end a Fast DDS thread, and
// the process. Such a sample is not taken as data (false: Fast DDS drops it).
template <class PubSubType>
class GuardedType final : public PubSubType {
 public:
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    try {
      if (PubSubType::deserialize(payload, data)) return true;
    } catch (...) {
    }
    note_undecodable(this->getName());
    return false;
  }
};

// Non-template state of a writer: its DDS entity, its listener, matched-reader bookkeeping.
class WriterCore final : public eprosima::fastdds::dds::DataWriterListener {
 public:
  explicit WriterCore(std::string topic);
  ~WriterCore() override = default;
  WriterCore(const WriterCore&) = delete;
  WriterCore& operator=(const WriterCore&) = delete;

  void attach(eprosima::fastdds::dds::DataWriter* writer);
  eprosima::fastdds::dds::DataWriter* detach();  // the Participant deletes the entity after this
  eprosima::fastdds::dds::DataWriter* writer() const { return writer_.load(); }
  const std::string& topic() const { return topic_; }

  bool write(void* sample);
  bool wait_for_matched(std::size_t count, std::chrono::milliseconds timeout);
  std::size_t matched_count() const;
  // Matched readers that asked for RELIABLE delivery (as their discovery data said). A best-effort
  // observer (hil-monitor) matches the writer too, and must not count as a consumer of the run.
  std::size_t matched_reliable_count() const;
  using IsReliableReader = std::function<bool(const eprosima::fastrtps::rtps::GUID_t&)>;
  void set_reliable_reader_lookup(IsReliableReader lookup);
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout);
  void set_on_reader_lost(PeerLostCallback callback);
  std::uint64_t liveliness_lost_count() const { return liveliness_lost_.load(); }
  std::uint64_t incompatible_qos_count() const { return incompatible_qos_.load(); }

  void on_publication_matched(
      eprosima::fastdds::dds::DataWriter* writer,
      const eprosima::fastdds::dds::PublicationMatchedStatus& info) override;
  void on_liveliness_lost(eprosima::fastdds::dds::DataWriter* writer,
                          const eprosima::fastdds::dds::LivelinessLostStatus& status) override;
  void on_offered_incompatible_qos(
      eprosima::fastdds::dds::DataWriter* writer,
      const eprosima::fastdds::dds::OfferedIncompatibleQosStatus& status) override;

 private:
  const std::string topic_;
  std::atomic<eprosima::fastdds::dds::DataWriter*> writer_{nullptr};
  mutable std::mutex mutex_;
  std::condition_variable matched_changed_;
  std::size_t matched_ = 0;
  std::set<eprosima::fastrtps::rtps::GUID_t> matched_readers_;
  IsReliableReader is_reliable_reader_;
  PeerLostCallback on_reader_lost_;
  std::atomic<std::uint64_t> liveliness_lost_{0};
  std::atomic<std::uint64_t> incompatible_qos_{0};
};

// Non-template state of a reader: its DDS entity, listener, wake-up machinery, matched and
// alive-writer bookkeeping. `on_data` (if set) runs in the listener thread and takes the samples.
class ReaderCore final : public eprosima::fastdds::dds::DataReaderListener {
 public:
  using DataHook = std::function<void(eprosima::fastdds::dds::DataReader*)>;
  ReaderCore(std::string topic, WakeMode wake, DataHook on_data);
  ~ReaderCore() override = default;
  ReaderCore(const ReaderCore&) = delete;
  ReaderCore& operator=(const ReaderCore&) = delete;

  // The listener mask the Participant must install with this core (no data_available in WaitSet
  // mode, so the status condition is left to the WaitSet).
  eprosima::fastdds::dds::StatusMask listener_mask() const;
  void attach(eprosima::fastdds::dds::DataReader* reader);
  eprosima::fastdds::dds::DataReader* detach();
  eprosima::fastdds::dds::DataReader* reader() const { return reader_.load(); }
  const std::string& topic() const { return topic_; }
  WakeMode wake_mode() const { return wake_; }

  bool wait_for_data(std::chrono::milliseconds timeout);
  bool wait_for_matched(std::size_t count, std::chrono::milliseconds timeout);
  std::size_t matched_count() const;
  std::size_t alive_writers() const;
  void set_on_writer_lost(PeerLostCallback callback);
  std::uint64_t callback_errors() const { return callback_errors_.load(); }
  std::uint64_t incompatible_qos_count() const { return incompatible_qos_.load(); }

  void on_data_available(eprosima::fastdds::dds::DataReader* reader) override;
  void on_subscription_matched(
      eprosima::fastdds::dds::DataReader* reader,
      const eprosima::fastdds::dds::SubscriptionMatchedStatus& info) override;
  void on_liveliness_changed(
      eprosima::fastdds::dds::DataReader* reader,
      const eprosima::fastdds::dds::LivelinessChangedStatus& status) override;
  void on_requested_incompatible_qos(
      eprosima::fastdds::dds::DataReader* reader,
      const eprosima::fastdds::dds::RequestedIncompatibleQosStatus& status) override;
  // A sample the reader will never get (Fast DDS gave up on it): logged with the topic, counted.
  void on_sample_lost(eprosima::fastdds::dds::DataReader* reader,
                      const eprosima::fastdds::dds::SampleLostStatus& status) override;
  std::uint64_t samples_lost() const { return samples_lost_.load(); }

 private:
  void report(const PeerLost& event);

  std::atomic<std::uint64_t> samples_lost_{0};
  const std::string topic_;
  const WakeMode wake_;
  const DataHook on_data_;
  std::atomic<eprosima::fastdds::dds::DataReader*> reader_{nullptr};
  std::unique_ptr<eprosima::fastdds::dds::WaitSet> wait_set_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::uint64_t data_generation_ = 0;
  std::size_t matched_ = 0;
  std::size_t alive_ = 0;
  PeerLostCallback on_writer_lost_;
  std::atomic<std::uint64_t> callback_errors_{0};
  std::atomic<std::uint64_t> incompatible_qos_{0};
};

void log_callback_error(const std::string& topic, const char* what) noexcept;

}  // namespace detail

template <class T, class PubSubType>
class Writer {
  static_assert(std::is_same_v<T, typename PubSubType::type>,
                "Writer<T, PubSubType>: PubSubType must be the generated type support of T");

 public:
  Writer() = default;
  explicit Writer(std::shared_ptr<detail::WriterCore> core) : core_(std::move(core)) {}

  // Publishes one sample (synchronously). False if the writer is gone or DDS refused it.
  bool write(const T& sample) {
    // DataWriter::write takes void*; it only serializes the sample.
    return core_ &&
           core_->write(const_cast<T*>(&sample));  // NOLINT(cppcoreguidelines-pro-type-const-cast)
  }
  // Bounded: true once at least `count` readers are matched.
  bool wait_for_matched(std::size_t count, std::chrono::milliseconds timeout) {
    return core_ && core_->wait_for_matched(count, timeout);
  }
  std::size_t matched_count() const { return core_ ? core_->matched_count() : 0; }
  // Matched readers that are reliable: the run's consumers, not best-effort observers.
  std::size_t matched_reliable_count() const { return core_ ? core_->matched_reliable_count() : 0; }
  // Bounded: true once every matched reliable reader acknowledged everything written.
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout) {
    return core_ && core_->wait_for_acknowledgments(timeout);
  }
  // Runs in the listener thread when a matched reader goes away.
  void set_on_reader_lost(PeerLostCallback callback) {
    if (core_) core_->set_on_reader_lost(std::move(callback));
  }
  std::string guid() const {
    return core_ && core_->writer() != nullptr ? guid_string(core_->writer()->guid()) : "";
  }
  const std::string& topic() const { return core_->topic(); }
  explicit operator bool() const { return core_ && core_->writer() != nullptr; }
  eprosima::fastdds::dds::DataWriter* native() const { return core_ ? core_->writer() : nullptr; }

 private:
  std::shared_ptr<detail::WriterCore> core_;
};

template <class T, class PubSubType>
class Reader {
  static_assert(std::is_same_v<T, typename PubSubType::type>,
                "Reader<T, PubSubType>: PubSubType must be the generated type support of T");

 public:
  // Runs in the Fast DDS listener thread for every valid sample (the fastest path); keep it short.
  using OnData = std::function<void(const T& sample, const SampleInfo& info)>;

  Reader() = default;
  explicit Reader(std::shared_ptr<detail::ReaderCore> core) : core_(std::move(core)) {}

  // Builds the hook the ReaderCore runs in on_data_available for an on_data callback.
  static detail::ReaderCore::DataHook hook_for(OnData on_data, std::string topic) {
    if (!on_data) {
      return {};
    }
    return [on_data = std::move(on_data),
            topic = std::move(topic)](eprosima::fastdds::dds::DataReader* reader) {
      // Nothing may escape into the Fast DDS thread: a sample a foreign writer made (garbage that
      // the generated code fails to read) or a failing callback is logged and dropped.
      try {
        T sample;
        SampleInfo info;
        while (reader->take_next_sample(&sample, &info) ==
               eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
          if (!info.valid_data) {
            continue;
          }
          try {
            on_data(sample, info);
          } catch (const std::exception& error) {
            detail::log_callback_error(topic, error.what());
          }
        }
      } catch (const std::exception& error) {
        detail::log_callback_error(topic, error.what());
      } catch (...) {
        detail::log_callback_error(topic, "unknown exception");
      }
    };
  }

  // Takes the next valid sample if there is one (non-blocking).
  bool take_next(T& sample, SampleInfo* info = nullptr) {
    auto* reader = core_ ? core_->reader() : nullptr;
    if (reader == nullptr) {
      return false;
    }
    SampleInfo local;
    SampleInfo& out = info != nullptr ? *info : local;
    try {
      while (reader->take_next_sample(&sample, &out) ==
             eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        if (out.valid_data) {
          return true;
        }
      }
    } catch (const std::exception& error) {
      detail::log_callback_error(topic(), error.what());
    }
    return false;
  }
  // Takes up to `max_samples` valid samples, oldest first (non-blocking).
  std::vector<Received<T>> take(std::size_t max_samples = 256) {
    std::vector<Received<T>> result;
    Received<T> next;
    while (result.size() < max_samples && take_next(next.data, &next.info)) {
      result.push_back(next);
    }
    return result;
  }
  // Bounded: true as soon as an unread sample is there, false after `timeout` without one.
  bool wait_for_data(std::chrono::milliseconds timeout) {
    return core_ && core_->wait_for_data(timeout);
  }
  // Bounded wait-and-take of one sample.
  bool take_next_within(T& sample, std::chrono::milliseconds timeout, SampleInfo* info = nullptr) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
      if (take_next(sample, info)) {
        return true;
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0 || !wait_for_data(left)) {
        return take_next(sample, info);
      }
    }
  }
  // Bounded: true once at least `count` writers are matched.
  bool wait_for_matched(std::size_t count, std::chrono::milliseconds timeout) {
    return core_ && core_->wait_for_matched(count, timeout);
  }
  std::size_t matched_count() const { return core_ ? core_->matched_count() : 0; }
  std::size_t alive_writers() const { return core_ ? core_->alive_writers() : 0; }
  // Runs in the listener thread when a matched writer dies (liveliness) or goes away (unmatched).
  void set_on_writer_lost(PeerLostCallback callback) {
    if (core_) core_->set_on_writer_lost(std::move(callback));
  }
  std::string guid() const {
    return core_ && core_->reader() != nullptr ? guid_string(core_->reader()->guid()) : "";
  }
  const std::string& topic() const { return core_->topic(); }
  std::uint64_t callback_errors() const { return core_ ? core_->callback_errors() : 0; }
  explicit operator bool() const { return core_ && core_->reader() != nullptr; }
  eprosima::fastdds::dds::DataReader* native() const { return core_ ? core_->reader() : nullptr; }

 private:
  std::shared_ptr<detail::ReaderCore> core_;
};

}  // namespace hil::common::dds
