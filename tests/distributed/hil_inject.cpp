// hil-inject: a test tool that joins a running lockstep run as a stray writer of hil/plant/state
// and publishes bad samples at chosen steps: a non-finite state, a sample of another run, a sample
// of another step. The run's consumers must reject them (log the topic and this writer's GUID) and
// never use them. Prints "writer <GUID>" once its writer exists.
//
//   hil-inject --domain D --at 200:nan --at 400:run --at 600:step [--timeout-s 30]
// On tick k = STEP it publishes a PlantState for step k + 1 (the step the controller computes next)
// with gamma = NaN (nan), with run id + 1 (run), or for step k + 5 (step).
//   hil-inject --domain D --now STEP
// Publishes one valid PlantState of this run for STEP (finite, in range: a second plant) as soon as
// its writer is matched, e.g. into a paused run whose controller waits for STEP.
//   --readers N: publish only once N reliable readers of hil/plant/state are matched (default 2:
// the controller's and hil-run's recorder). A reader matched after a write never gets it (the
// writer is volatile: Fast DDS sends a late reader a GAP), so "some reader" is not enough: the
// recorder's match alone once let a --now sample go out before the controller's reader existed
// for this writer, and the controller never saw it.
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <mutex>
#include <string>
#include <thread>

#include "hil/ClockTickPubSubTypes.h"
#include "hil/PlantStatePubSubTypes.h"
#include "hil/RunConfigPubSubTypes.h"
#include "hil/common/dds/all.hpp"
#include "hil/common/process.hpp"
#include "hil/framework/node.hpp"

namespace hdds = hil::common::dds;
using namespace hil::common;

namespace {

using PlantStateWriter = hdds::Writer<hil::PlantState, hil::PlantStatePubSubType>;
using Clock = std::chrono::steady_clock;

hil::PlantState plant_state(std::uint64_t run, std::uint64_t step, std::int64_t dt_ns,
                            double gamma) {
  hil::PlantState s;
  s.stamp().run_id(run);
  s.stamp().step(step);
  s.stamp().t_ns(static_cast<std::int64_t>(step) * dt_ns);
  s.gamma_rad(gamma);
  s.theta_rad(0.02);
  s.q_radps(0.0);
  s.alpha_rad(0.01);
  return s;
}

bool acknowledged(PlantStateWriter& writer, const std::shared_ptr<spdlog::logger>& log) {
  if (writer.wait_for_acknowledgments(std::chrono::milliseconds(5000))) return true;
  log->error("the sample(s) were not acknowledged by every matched reader within 5 s");
  return false;
}

// --now: one valid sample of this run per step, at once.
int publish_now(PlantStateWriter& writer, const hil::RunConfig& config,
                const std::vector<std::uint64_t>& steps,
                const std::shared_ptr<spdlog::logger>& log) {
  for (const std::uint64_t step : steps) {
    writer.write(plant_state(config.run_id(), step, config.dt_ns(), 0.01));
    log->info("published a valid sample for step {}", step);
  }
  return acknowledged(writer, log) ? kExitOk : kExitFailure;
}

// --at: on tick k = STEP, the planned bad sample for step k + 1 (or k + 5).
int publish_on_ticks(hdds::Participant& participant, PlantStateWriter& writer,
                     const hil::RunConfig& config, std::map<std::uint64_t, std::string> plan,
                     Clock::time_point deadline, const std::shared_ptr<spdlog::logger>& log) {
  std::mutex mutex;
  std::size_t done = 0;
  // The tick callback uses this function's locals: no callback may run once it returns.
  struct CloseReaders {
    hdds::Participant& participant;
    ~CloseReaders() { participant.close_readers(); }
  } close_readers{participant};
  auto tick_reader = participant.make_reader<hil::ClockTick, hil::ClockTickPubSubType>(
      topics::kTick, hdds::per_step_qos(32),
      [&](const hil::ClockTick& tick, const hdds::SampleInfo&) {
        if (tick.kind() != hil::TICK_STEP || tick.stamp().run_id() != config.run_id()) return;
        std::lock_guard<std::mutex> lock(mutex);
        const auto it = plan.find(tick.stamp().step());
        if (it == plan.end()) return;
        const std::uint64_t k = tick.stamp().step();
        std::uint64_t step = k + 1;
        std::uint64_t run = config.run_id();
        double gamma = 0.01;
        if (it->second == "nan") gamma = std::numeric_limits<double>::quiet_NaN();
        if (it->second == "run") run += 1;
        if (it->second == "step") step = k + 5;
        writer.write(plant_state(run, step, config.dt_ns(), gamma));
        log->info("on tick {}: published {} sample (run {}, step {})", k, it->second, run, step);
        plan.erase(it);
        ++done;
      });
  while (true) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (plan.empty()) break;
    }
    if (Shutdown::requested() || Clock::now() > deadline) {
      std::lock_guard<std::mutex> lock(mutex);
      log->error("gave up with {} sample(s) not injected", plan.size());
      return kExitFailure;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (!acknowledged(writer, log)) return kExitFailure;
  log->info("injected {} sample(s)", done);
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "hil-inject: publish bad PlantState samples into a running lockstep run (a test tool)"};
  CommonOptions options;
  hdds::TransportExtras extras;
  std::vector<std::string> at;
  double timeout_s = 30;
  std::size_t readers = 2;
  add_common_options(app, options, kDdsOptions | kLogOptions);
  hdds::add_transport_extra_options(app, extras);
  std::vector<std::uint64_t> now_steps;
  auto* at_option = app.add_option("--at", at, "STEP:KIND with KIND nan | run | step (repeatable)");
  app.add_option("--now", now_steps, "publish a valid sample for STEP at once (repeatable)")
      ->excludes(at_option);
  app.add_option("--timeout-s", timeout_s, "give up after this long")->capture_default_str();
  app.add_option("--readers", readers,
                 "publish once this many reliable readers of hil/plant/state are matched")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  if (const int status = parse_command_line(app, argc, argv); status >= 0) return status;
  auto log = make_logger("inject", options.log_level, options.log_file);

  std::map<std::uint64_t, std::string> plan;
  for (const auto& item : at) {
    const auto colon = item.find(':');
    const std::string kind = colon == std::string::npos ? "" : item.substr(colon + 1);
    if (kind != "nan" && kind != "run" && kind != "step") {
      log->error("--at {}: expected STEP:nan|run|step", item);
      return kExitUsage;
    }
    plan[std::stoull(item.substr(0, colon))] = kind;
  }
  if (plan.empty() && now_steps.empty()) {
    log->error("nothing to inject: give --at or --now");
    return kExitUsage;
  }
  Shutdown::install();
  hdds::Participant participant(transport_from(options, extras), options.domain_id, "inject");
  auto config_reader = participant.make_reader<hil::RunConfig, hil::RunConfigPubSubType>(
      topics::kRunConfig, hdds::durable_qos());
  auto writer = participant.make_writer<hil::PlantState, hil::PlantStatePubSubType>(
      topics::kPlantState, hdds::per_step_qos());
  std::printf("writer %s\n", writer.guid().c_str());
  std::fflush(stdout);

  const auto deadline =
      Clock::now() + std::chrono::milliseconds(static_cast<std::int64_t>(timeout_s * 1000));
  hil::RunConfig config;
  bool have_config = false;
  while (!have_config) {
    if (Shutdown::requested() || Clock::now() > deadline) {
      log->error("no run configuration on domain {}", options.domain_id);
      return kExitFailure;
    }
    config_reader.wait_for_data(std::chrono::milliseconds(50));
    while (config_reader.take_next(config)) have_config = true;
  }
  log->info("run {}: injecting {} sample(s)", config.run_id(), plan.size() + now_steps.size());
  while (writer.matched_reliable_count() < readers) {
    if (Shutdown::requested() || Clock::now() > deadline) {
      log->error("{} of {} reliable reader(s) of {} matched", writer.matched_reliable_count(),
                 readers, topics::kPlantState);
      return kExitFailure;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (!now_steps.empty()) return publish_now(writer, config, now_steps, log);
  return publish_on_ticks(participant, writer, config, std::move(plan), deadline, log);
}
