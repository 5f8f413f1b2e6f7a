#include "hil/common/protocol/watchdog.hpp"

#include <spdlog/fmt/fmt.h>

namespace hil::common::protocol {

std::string clock_lost(std::int64_t last_seen_ns, std::int64_t now_ns, std::int64_t peer_lost_ns,
                       bool in_run) {
  if (!in_run || last_seen_ns == 0) return "";
  const std::int64_t age_ns = now_ns - last_seen_ns;
  if (age_ns <= peer_lost_ns) return "";
  return "lost the clock: no heartbeat for " + std::to_string(age_ns / 1'000'000) + " ms";
}

void LatestInputWatchdog::arm(const char* topic, std::string writer, std::int64_t max_age_ns,
                              std::int64_t silence_ns) {
  topic_ = topic;
  writer_ = std::move(writer);
  max_age_ns_ = max_age_ns;
  silence_ns_ = silence_ns;
}

LatestInputWatchdog::Use LatestInputWatchdog::used(std::int64_t arrival_ns, std::int64_t now_ns) {
  Use use;
  use.age_ns = now_ns - arrival_ns;
  if (max_age_ns_ > 0 && use.age_ns > max_age_ns_) {
    use.stale = true;
    use.stale_count = stale_.fetch_add(1) + 1;
    const std::uint64_t n = use.stale_count;
    use.publish_now = n == 1;
    use.log = n <= 3 || (n & (n - 1)) == 0;  // the first few, then at powers of two
  }
  return use;
}

std::string LatestInputWatchdog::stale_message(const Use& use) const {
  return fmt::format("stale input: {} from {} was {} us old at use (limit {} us); {} stale step(s)",
                     topic(), writer_, use.age_ns / 1000, max_age_ns_ / 1000, use.stale_count);
}

std::string LatestInputWatchdog::silence(std::int64_t now_ns, bool running) const {
  if (topic_ == nullptr || silence_ns_ <= 0 || !running) return "";
  const std::int64_t from = std::max(arrival_ns_.load(), watch_from_ns_.load());
  if (from == 0) return "";
  const std::int64_t silent = now_ns - from;
  if (silent <= silence_ns_) return "";
  return "no new " + std::string(topic_) + " sample from the " + writer_ + " for " +
         std::to_string(silent / 1'000'000) + " ms (watchdog.rig_silence_s " +
         fmt::format("{:g}", static_cast<double>(silence_ns_) * 1e-9) + " s): the " + writer_ +
         " stopped or died";
}

}  // namespace hil::common::protocol
