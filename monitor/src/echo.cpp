// hil-monitor echo TOPIC: the samples of a topic as text with units, until --count or --timeout-s.
#include <chrono>
#include <cstdio>
#include <mutex>
#include <thread>

#include "hil/monitor/observer.hpp"
#include "live_commands.hpp"

namespace hil::monitor {

using namespace hil::common;

int run_echo(const NodeOptions& options, const std::string& topic, std::uint64_t count,
             double timeout_s) {
  const TopicEntry* entry = find_topic(topic);
  if (entry == nullptr) return kExitUsage;
  auto participant = hil::monitor::make_observer_participant(options);
  std::mutex mutex;
  std::uint64_t printed = 0;
  auto reader = entry->subscribe(*participant, [&](const std::string& text, const SampleMeta&) {
    std::lock_guard<std::mutex> lock(mutex);
    if (count != 0 && printed >= count) return;
    std::printf("%s: %s\n", topic.c_str(), text.c_str());
    std::fflush(stdout);
    ++printed;
  });
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<long>(timeout_s * 1000));
  while (!Shutdown::requested()) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (count != 0 && printed >= count) break;
    }
    if (timeout_s > 0 && std::chrono::steady_clock::now() >= deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  reader.reset();
  participant.reset();
  if (printed == 0) {
    std::fprintf(stderr, "hil-monitor: no sample on %s within %g s (domain %d)\n", topic.c_str(),
                 timeout_s, options.common.domain_id);
    return kExitFailure;
  }
  return Shutdown::requested() ? kExitInterrupted : kExitOk;
}

}  // namespace hil::monitor
