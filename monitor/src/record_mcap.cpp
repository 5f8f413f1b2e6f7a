// hil-monitor record's MCAP side (Recording, record_parts.hpp): each sample's CDR bytes written
// into its topic's channel, thread-safe, and the file closed properly.
#include <time.h>

#include <stdexcept>

#include "record_parts.hpp"

namespace hil::monitor {

namespace {

std::uint64_t realtime_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000ull +
         static_cast<std::uint64_t>(ts.tv_nsec);
}

}  // namespace

bool Recording::write(std::size_t index, const void* sample, const hdds::SampleInfo& info) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (writer_.closed() || !error_.empty()) return false;
  Channel& channel = *channels_[index];
  try {
    auto* type = channel.type_support.get();
    const std::uint32_t size = type->getSerializedSizeProvider(const_cast<void*>(sample))();
    if (channel.payload.max_size < size) channel.payload.reserve(size);
    channel.payload.length = 0;
    if (!type->serialize(const_cast<void*>(sample), &channel.payload)) {
      throw std::runtime_error("cannot serialize a " + channel.type + " sample of " +
                               channel.topic);
    }
    const std::int64_t source_ns = info.source_timestamp.to_ns();
    writer_.write_message(channel.id,
                          static_cast<std::uint32_t>(info.sample_identity.sequence_number().low),
                          realtime_ns(), source_ns > 0 ? static_cast<std::uint64_t>(source_ns) : 0,
                          channel.payload.data, channel.payload.length);
    return true;
  } catch (const std::exception& e) {
    error_ = e.what();
    return false;
  }
}

void Recording::close() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (writer_.closed()) return;
  try {
    writer_.close();
  } catch (const std::exception& e) {
    if (error_.empty()) error_ = e.what();
  }
}

std::string Recording::error() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return error_;
}

nlohmann::json Recording::samples_per_topic() const {
  std::lock_guard<std::mutex> lock(mutex_);
  nlohmann::json out = nlohmann::json::object();
  for (const auto& channel : channels_) {
    out[channel->topic] = writer_.channel_message_count(channel->id);
  }
  return out;
}

std::uint64_t Recording::messages() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return writer_.message_count();
}

std::uint64_t Recording::chunks() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return writer_.chunk_count();
}

mcap::WriterOptions Recording::options() {
  mcap::WriterOptions o;
  o.library = "hil-monitor record";
  return o;
}

}  // namespace hil::monitor
