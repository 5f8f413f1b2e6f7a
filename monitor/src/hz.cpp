// hil-monitor hz TOPIC: a topic's rate and inter-arrival jitter per window, and a summary over
// every sample counted, with what the samples' own source timestamps and steps say.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <thread>
#include <vector>

#include <spdlog/fmt/fmt.h>

#include "hil/monitor/observer.hpp"
#include "live_commands.hpp"

namespace hil::monitor {

using namespace hil::common;

// Rate and inter-arrival jitter per window; with --count, stops after N samples. At the end, a
// summary over every sample counted (from the first to the last arrival), with what the samples
// themselves say about the same stretch: their writer's source timestamps and their steps, so a
// caller can check the measured rate against the writer's own (tests/monitor/monitor_cli.sh).
int run_hz(const NodeOptions& options, const std::string& topic, double duration_s, double window_s,
           std::uint64_t count) {
  const TopicEntry* entry = find_topic(topic);
  if (entry == nullptr) return kExitUsage;
  auto participant = hil::monitor::make_observer_participant(options);
  std::mutex mutex;
  std::vector<std::int64_t> arrivals;  // of the current window
  std::uint64_t total = 0;
  SampleMeta first, last;
  auto reader = entry->subscribe(*participant, [&](const std::string&, const SampleMeta& meta) {
    std::lock_guard<std::mutex> lock(mutex);
    if (count != 0 && total >= count) return;  // the N samples are counted: the rest is not
    arrivals.push_back(meta.arrival_ns);
    if (total == 0) first = meta;
    last = meta;
    ++total;
  });
  using SteadyClock = std::chrono::steady_clock;
  const auto start = SteadyClock::now();
  auto window_start = start;
  const auto window = std::chrono::duration<double>(window_s);
  while (!Shutdown::requested()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    const auto now = SteadyClock::now();
    bool counted = false;
    std::vector<std::int64_t> samples;
    const bool window_done = now - window_start >= window;
    {
      std::lock_guard<std::mutex> lock(mutex);
      counted = count != 0 && total >= count;
      if (window_done) samples.swap(arrivals);
    }
    // With --count, the last (partial) window is not printed: its samples are in the total.
    if (counted) break;
    if (!window_done) continue;
    // The rate over the window's real length (a loaded machine wakes this thread late).
    const double length_s = std::chrono::duration<double>(now - window_start).count();
    window_start = now;
    if (samples.size() < 2) {
      std::printf("%s: %zu sample(s) in %.1f s\n", topic.c_str(), samples.size(), length_s);
    } else {
      double sum = 0, sum2 = 0, lo = 1e300, hi = 0;
      for (std::size_t i = 1; i < samples.size(); ++i) {
        const double gap = static_cast<double>(samples[i] - samples[i - 1]) * 1e-6;  // ms
        sum += gap;
        sum2 += gap * gap;
        lo = std::min(lo, gap);
        hi = std::max(hi, gap);
      }
      const double n = static_cast<double>(samples.size() - 1);
      const double mean = sum / n;
      const double sd = std::sqrt(std::max(0.0, sum2 / n - mean * mean));
      std::printf(
          "%s: %.1f Hz  inter-arrival mean %.3f ms  std %.3f ms  min %.3f ms  max %.3f ms  (%zu "
          "samples)\n",
          topic.c_str(), static_cast<double>(samples.size()) / length_s, mean, sd, lo, hi,
          samples.size());
    }
    std::fflush(stdout);
    if (duration_s > 0 && now - start >= std::chrono::duration<double>(duration_s)) break;
  }
  reader.reset();
  participant.reset();
  // The callback cannot run any more: the reader and its participant are gone.
  if (total == 0) {
    std::fprintf(stderr, "hil-monitor: no sample on %s (domain %d)\n", topic.c_str(),
                 options.common.domain_id);
    return kExitFailure;
  }
  if (total >= 2) {
    const double arrival_s = static_cast<double>(last.arrival_ns - first.arrival_ns) * 1e-9;
    const double source_s = static_cast<double>(last.source_ns - first.source_ns) * 1e-9;
    std::string steps;
    if (first.has_step) steps = fmt::format("; steps {} to {}", first.step, last.step);
    std::printf(
        "%s: total %llu samples in %.6f s (first to last arrival): %.1f Hz; their source "
        "timestamps %.6f s apart%s\n",
        topic.c_str(), static_cast<unsigned long long>(total), arrival_s,
        arrival_s > 0 ? static_cast<double>(total - 1) / arrival_s : 0.0, source_s, steps.c_str());
  } else {
    std::printf("%s: total 1 sample\n", topic.c_str());
  }
  std::fflush(stdout);
  if (count != 0 && total < count) {
    std::fprintf(stderr, "hil-monitor: %llu of %llu samples on %s (domain %d)\n",
                 static_cast<unsigned long long>(total), static_cast<unsigned long long>(count),
                 topic.c_str(), options.common.domain_id);
    return Shutdown::requested() ? kExitInterrupted : kExitFailure;
  }
  return Shutdown::requested() ? kExitInterrupted : kExitOk;
}

}  // namespace hil::monitor
