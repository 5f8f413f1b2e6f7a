// hil-run: starts a scenario's processes on this machine (hil-clock, hil-plant, hil-actuator,
// hil-controller), records the run in-process as participant "recorder", waits, and collects the
// run folder (the same format as hil-sim's). docs/running-distributed.md. This file is the wiring:
// the plan is run_plan.hpp, the supervision run_supervisor.hpp, the dashboard dashboard.hpp, the
// outcome and metrics outcome.hpp, the summary summary.hpp.
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <spdlog/sinks/sink.h>
#include <spdlog/spdlog.h>

#include "hil/common/dds/domain.hpp"
#include "hil/common/process.hpp"
#include "hil/framework/node.hpp"
#include "hil/launcher/dashboard.hpp"
#include "hil/launcher/keystore.hpp"
#include "hil/launcher/outcome.hpp"
#include "hil/launcher/progress.hpp"
#include "hil/launcher/run_plan.hpp"
#include "hil/launcher/run_supervisor.hpp"
#include "hil/launcher/summary.hpp"
#include "hil/launcher/supervisor.hpp"
#include "hil/recorder/recorder.hpp"
#include "hil/recorder/run_record.hpp"
#include "hil/scenario/scenario.hpp"

#ifndef HIL_DEFAULT_SCENARIO
#define HIL_DEFAULT_SCENARIO "scenarios/example9-deadzone.toml"
#endif

namespace {

using namespace hil;
namespace fs = std::filesystem;
using launcher::RunOptions;
using launcher::RunPlan;
constexpr std::int64_t kSecond = 1'000'000'000;

// SIGUSR1 / SIGUSR2 to hil-run: forwarded to hil-clock (pause / resume).
std::atomic<int> g_pause_request{0};  // +1 pause, -1 resume
extern "C" void on_pause_signal(int signal_number) {
  g_pause_request.store(signal_number == SIGUSR1 ? 1 : -1);
}

std::string default_scenario() {
  if (fs::exists(HIL_DEFAULT_SCENARIO)) return HIL_DEFAULT_SCENARIO;
  return "scenarios/example9-deadzone.toml";
}

// The recorder participant in this process, on its own thread.
struct InProcessRecorder {
  std::unique_ptr<common::NodeRuntime> runtime;
  std::unique_ptr<recorder::Recorder> recorder;
  int status = -1;
  std::string error;
  std::atomic<bool> done{false};
  std::thread thread;

  void start(const RunPlan& plan, const RunOptions& opt, const common::Scenario& scenario,
             spdlog::logger& log) {
    const common::NodeOptions node_options = launcher::recorder_node_options(plan, opt);
    auto recorder_log =
        common::make_logger("recorder", opt.log_level, node_options.common.log_file);
    recorder_log->sinks().front()->set_level(spdlog::level::warn);
    try {
      runtime = std::make_unique<common::NodeRuntime>(common::names::kRecorder, node_options,
                                                      recorder_log, launcher::recorder_timing(opt));
      recorder = std::make_unique<recorder::Recorder>(*runtime, scenario, plan.run_dir);
      thread = std::thread([this] {
        status = recorder->run(error);
        done.store(true);
      });
    } catch (const std::exception& e) {
      log.error("recorder: {}", e.what());
      error = e.what();
      status = common::kExitFailure;
      done.store(true);
    }
  }

  // Closes the recording, then deletes the recorder's DDS entities (or retires them over UDP: the
  // process then ends with _Exit); what the "processes" block says of it.
  launcher::RecorderFacts close(spdlog::logger& log, launcher::Peers& peers,
                                std::uint64_t& run_id) {
    launcher::RecorderFacts facts;
    facts.status = status;
    facts.error = error;
    if (recorder) {
      if (!recorder->complete()) {
        if (const std::string pending = recorder->describe_pending(); !pending.empty()) {
          log.warn("{}", pending);
        }
      }
      recorder->close();
      peers = recorder->peers();
      facts.rejected = recorder->rejected();
    }
    if (runtime) {
      const auto counts = runtime->rejections().by_reason();
      for (std::size_t i = 0; i < counts.size(); ++i) {
        if (counts[i] != 0) {
          facts.rejected_by_reason[common::to_string(static_cast<common::RejectReason>(i))] =
              counts[i];
        }
      }
      facts.foreign_writers = runtime->rejections().foreign_writers();
      facts.incompatible_qos = runtime->participant().incompatible_qos_count();
      if (const std::uint64_t undecodable = common::dds::undecodable_samples(); undecodable > 0) {
        facts.rejected_by_reason["undecodable"] = undecodable;
      }
    }
    run_id = runtime ? runtime->run_id() : 0;
    runtime.reset();  // deleted, or retired over UDP (the process then ends with _Exit)
    facts.pid = ::getpid();
    facts.max_rss_kb = common::peak_rss_kb();
    // hil-run's own threads (the recorder, the supervision): the recorder's wake-ups, roughly.
    rusage usage{};
    ::getrusage(RUSAGE_SELF, &usage);
    facts.voluntary_switches = usage.ru_nvcsw;
    facts.involuntary_switches = usage.ru_nivcsw;
    return facts;
  }
};

// hil-run's children and recorder as the supervisor drives them, with the reports of each round.
class LocalRun final : public launcher::SupervisedRun {
 public:
  LocalRun(std::vector<launcher::Child>& children, InProcessRecorder& rec, spdlog::logger& log,
           const RunOptions& opt, const RunPlan& plan, const common::Scenario& scenario,
           std::int64_t start_ns, bool show_progress)
      : children_(children),
        rec_(rec),
        log_(log),
        opt_(opt),
        plan_(plan),
        show_progress_(show_progress),
        next_wait_report_ns_(start_ns + kSecond),
        progress_(scenario.steps(), static_cast<double>(scenario.dt_ns()) * 1e-9) {}

  std::int64_t now_ns() override { return common::monotonic_ns(); }
  void wait_a_round() override { std::this_thread::sleep_for(std::chrono::milliseconds(5)); }
  std::vector<launcher::ChildExit> reap() override {
    std::vector<launcher::ChildExit> exits;
    for (auto& child : children_) {
      if (launcher::poll(child)) {
        exits.push_back({child.name, child.exit_status, launcher::describe_exit(child)});
      }
    }
    return exits;
  }
  bool any_running() override {
    bool any = false;
    for (const auto& child : children_) any = any || child.running;
    return any;
  }
  void signal_all(int signal_number) override {
    for (auto& child : children_) launcher::signal_group(child, signal_number);
  }
  bool recorder_done() override { return rec_.done.load(); }
  int recorder_status() override { return rec_.status; }
  void nudge_recorder(const std::string& why) override {
    if (rec_.runtime) rec_.runtime->fail(why);
  }
  bool shutdown_requested() override { return common::Shutdown::requested(); }
  int shutdown_signal() override { return common::Shutdown::signal_number(); }
  // Taken only once the clock publishes its status: before that it may not have installed its
  // handlers yet (SIGUSR1's default action would kill it), and between fork and exec the signal
  // would meet this process's handler in the child and be lost. Until then it waits.
  int take_pause_request() override {
    const bool clock_up = rec_.recorder && g_pause_request.load() != 0 &&
                          rec_.recorder->peers().count(common::names::kClock) != 0;
    return clock_up ? g_pause_request.exchange(0) : 0;
  }
  bool forward_pause(int request) override {
    if (children_.empty() || !children_.front().running) return false;
    const launcher::Child& clock = children_.front();
    ::kill(clock.pid, request > 0 ? SIGUSR1 : SIGUSR2);
    log_.info("{} the run (signal forwarded to hil-clock, pid {})",
              request > 0 ? "pausing" : "resuming", clock.pid);
    return true;
  }
  void after_round(std::int64_t now, const launcher::SupervisorState& state) override {
    if (!rec_.recorder) return;
    // What the run is waiting for (before step 0).
    if (rec_.recorder->tick0_ns() == 0 && now >= next_wait_report_ns_ && !state.interrupted &&
        state.failure_ns == 0) {
      next_wait_report_ns_ = now + kSecond;
      const std::string report =
          launcher::waiting_report(rec_.recorder->peers(),
                                   std::vector<std::string>(std::begin(launcher::kNodeNames),
                                                            std::end(launcher::kNodeNames)),
                                   opt_.expect, plan_.external, plan_.domain);
      if (!report.empty()) log_.info("{}", report);
    }
    if (now >= next_flush_ns_) {
      rec_.recorder->flush();
      next_flush_ns_ = now + kSecond / 5;
    }
    if (show_progress_ && rec_.recorder->tick0_ns() != 0 && now >= next_progress_ns_) {
      next_progress_ns_ = now + kSecond / 4;
      const std::string line = progress_.update(rec_.recorder->steps_recorded(), now);
      std::fprintf(stderr, "\r\033[K%s", line.c_str());
      std::fflush(stderr);
    }
  }

 private:
  std::vector<launcher::Child>& children_;
  InProcessRecorder& rec_;
  spdlog::logger& log_;
  const RunOptions& opt_;
  const RunPlan& plan_;
  const bool show_progress_;
  std::int64_t next_wait_report_ns_, next_progress_ns_ = 0, next_flush_ns_ = 0;
  launcher::ProgressLine progress_;
};

// The command line into `opt`: the exit status if it ended the program, else -1.
int parse_options(int argc, char** argv, RunOptions& opt) {
  CLI::App app{
      "hil-run: run a scenario distributed over DDS (hil-clock, hil-plant, hil-actuator, "
      "hil-controller and a recorder), and write its run folder"};
  auto* rtf_option = launcher::add_run_options(app, opt, default_scenario());
  if (const int status = common::parse_command_line(app, argc, argv); status >= 0) return status;
  // UDP only: the recorder's participant is retired, not deleted, and the process ends without
  // announcing its removal (hil::common::exit_skipping_teardown says why).
  common::dds::retire_participants_on_destroy();
  opt.rtf_given = rtf_option->count() > 0;
  if (const std::string error = common::check_realtime_options(opt.realtime, opt.rtf_given);
      !error.empty()) {
    std::fprintf(stderr, "hil-run: %s\n", error.c_str());
    return common::kExitUsage;
  }
  if (opt.scenario_path.empty()) opt.scenario_path = default_scenario();
  return -1;
}

// Loads the scenario before anything is started: a bad file starts nothing.
bool load(const RunOptions& opt, spdlog::logger& log, common::Scenario& scenario) {
  try {
    scenario = common::load_scenario(opt.scenario_path, opt.overrides);
    return true;
  } catch (const common::ScenarioError& e) {
    log.error("{}", e.what());
  } catch (const std::exception& e) {
    log.error("{}: {}", opt.scenario_path, e.what());
  }
  return false;
}

// The run folder, emptied of an earlier run's outputs, with the run's scenario.toml: its absolute
// path, or "" after logging why it cannot be made.
std::string prepare_run_folder(RunOptions& opt, const common::Scenario& scenario,
                               spdlog::logger& log) {
  if (opt.out_dir.empty()) opt.out_dir = "runs/" + scenario.name;
  std::error_code ec;
  fs::create_directories(opt.out_dir, ec);
  if (ec) {
    log.error("{}: cannot create the run folder: {}", opt.out_dir, ec.message());
    return "";
  }
  const std::string run_dir = fs::absolute(opt.out_dir).lexically_normal().string();
  launcher::remove_previous_outputs(run_dir);
  common::write_file_atomic(run_dir + "/scenario.toml", common::to_toml(scenario));
  return run_dir;
}

// SIGINT/SIGTERM end the run, SIGUSR1/SIGUSR2 pause and resume it, a closed pipe is not fatal.
void install_signal_handlers() {
  common::Shutdown::install();
  ::signal(SIGPIPE, SIG_IGN);
  struct sigaction action {};
  action.sa_handler = on_pause_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGUSR1, &action, nullptr);
  sigaction(SIGUSR2, &action, nullptr);
}

// Every child's executable is there: else nothing is started.
bool check_executables(const std::vector<launcher::Child>& children, spdlog::logger& log) {
  for (const auto& child : children) {
    if (::access(child.argv[0].c_str(), X_OK) != 0) {
      log.error(
          "{}: not found or not executable (hil-run starts the processes found next to itself)",
          child.argv[0]);
      return false;
    }
  }
  return true;
}

// Starts every child, the clock first; if one cannot be started, kills those that were and waits
// for them (false).
bool start_children(std::vector<launcher::Child>& children, spdlog::logger& log) {
  for (auto& child : children) {
    try {
      launcher::spawn(child);
      log.debug("started {} (pid {}): {}", child.name, child.pid, common::join_command(child.argv));
      log.info("started {} (pid {})", child.name, child.pid);
    } catch (const std::exception& e) {
      log.error("{}", e.what());
      for (auto& started : children) launcher::signal_group(started, SIGKILL);
      for (auto& started : children) {
        while (started.running) {
          launcher::poll(started);
          std::this_thread::sleep_for(std::chrono::milliseconds(1));
        }
      }
      return false;
    }
  }
  return true;
}

// The run folder's last words: metrics.json, the figures, the failure lines, the summary.
int finish_run(const RunOptions& opt, const RunPlan& plan, const common::Scenario& scenario,
               std::vector<launcher::Child>& children, InProcessRecorder& rec,
               const launcher::SupervisorState& state, const std::set<std::string>& shm_before,
               std::int64_t launcher_start_ns, spdlog::logger& log) {
  launcher::Peers peers;
  launcher::RunFacts facts;
  const launcher::RecorderFacts recorder_facts = rec.close(log, peers, facts.run_id);
  const auto removed = launcher::remove_stale_dds_shm(shm_before);
  if (!removed.empty()) {
    log.info("removed {} Fast DDS shared-memory file(s) left by killed processes", removed.size());
  }
  const recorder::Recorder* recorder = rec.recorder.get();
  const bool complete = recorder && recorder->complete();
  const launcher::RunOutcome outcome =
      launcher::judge_outcome(complete, state.interrupted, children, state.exit_order, peers,
                              plan.external, recorder_facts);
  facts.launcher_start_ns = launcher_start_ns;
  facts.tick0_ns = recorder ? recorder->tick0_ns() : 0;
  const std::int64_t last = recorder ? recorder->last_step_ns() : 0;
  facts.wall_time_s = facts.tick0_ns != 0 && last > facts.tick0_ns
                          ? static_cast<double>(last - facts.tick0_ns) * 1e-9
                          : 0.0;
  facts.steps_done = recorder ? recorder->steps_recorded() : 0;
  facts.stale_fraction_warn = scenario.watchdog.stale_fraction_warn;
  nlohmann::json m =
      recorder ? recorder->metrics().finish(facts.wall_time_s, complete, outcome.end_reason)
               : common::MetricsAccumulator(scenario).finish(0, false, outcome.end_reason);
  launcher::add_run_metrics(m, opt, plan, children, peers, recorder_facts, facts, log);
  common::write_file_atomic(plan.run_dir + "/metrics.json", m.dump(2) + "\n");
  if (!opt.no_figures && facts.steps_done > 1) {
    std::string error;
    if (!common::write_figures(plan.run_dir, scenario.name + " (" + scenario.law + ", distributed)",
                               error)) {
      log.warn("{}", error);
    }
  }
  if (outcome.exit_status == common::kExitFailure) {
    launcher::log_failure(outcome, children, plan.run_dir, log);
  }
  launcher::print_summary(m);
  std::printf("%-28s %s\n", "run folder", plan.run_dir.c_str());
  std::fflush(stdout);
  return outcome.exit_status;
}

// The run from its plan on: the dashboard, the children, the recorder, the supervision, the
// outcome. Returns hil-run's exit status.
int run(RunOptions& opt, const RunPlan& plan, const common::Scenario& scenario,
        const std::set<std::string>& shm_before, std::int64_t launcher_start_ns,
        spdlog::logger& log) {
  const std::string bin = common::executable_dir();
  launcher::DashboardHook dashboard;
  if (opt.dashboard) {
    const std::string address =
        dashboard.start(bin, plan.transport_args, opt.dashboard_port, plan.run_dir, log);
    if (address.empty()) {
      launcher::remove_stale_dds_shm(shm_before);
      return common::kExitFailure;
    }
    log.info("dashboard: {} (hil-monitor serve, pid {})", address, dashboard.child().pid);
    if (!opt.quiet) std::fprintf(stderr, "hil-run: dashboard at %s\n", address.c_str());
  }
  std::vector<launcher::Child> children = plan.children;
  if (!start_children(children, log)) {
    dashboard.stop(false, opt.dashboard_linger_s, log);
    launcher::remove_stale_dds_shm(shm_before);
    return common::kExitFailure;
  }
  std::fputs(launcher::external_instructions(plan, opt, bin).c_str(), stderr);

  InProcessRecorder rec;
  rec.start(plan, opt, scenario, log);
  const bool show_progress = !opt.quiet && (opt.progress || ::isatty(STDERR_FILENO) != 0);
  LocalRun local(children, rec, log, opt, plan, scenario, launcher_start_ns, show_progress);
  launcher::RunSupervisor supervisor(local, log,
                                     launcher::run_deadline_ns(opt, scenario, launcher_start_ns));
  const launcher::SupervisorState& state = supervisor.supervise();
  if (show_progress) std::fprintf(stderr, "\r\033[K");
  if (rec.thread.joinable()) rec.thread.join();
  dashboard.stop(true, opt.dashboard_linger_s, log);
  const int exit_status =
      finish_run(opt, plan, scenario, children, rec, state, shm_before, launcher_start_ns, log);
  // Over UDP the recorder's participant was retired: the process ends here, before any destructor
  // (the recorder's included) runs (hil::common::exit_skipping_teardown says why).
  if (common::dds::participants_retired()) common::exit_skipping_teardown(exit_status);
  return exit_status;
}

}  // namespace

int main(int argc, char** argv) {
  const std::int64_t launcher_start_ns = common::monotonic_ns();
  RunOptions opt;
  if (const int status = parse_options(argc, argv, opt); status >= 0) return status;

  auto log = common::make_logger("hil-run", opt.log_level);
  common::Scenario scenario;
  if (!load(opt, *log, scenario)) return common::kExitUsage;
  const std::string run_dir = prepare_run_folder(opt, scenario, *log);
  if (run_dir.empty()) return common::kExitFailure;

  // The launcher's own log: terminal and RUN/hil-run.log.
  spdlog::drop("hil-run");
  log = common::make_logger("hil-run", opt.log_level, run_dir + "/hil-run.log");
  log->flush_on(spdlog::level::info);
  if (opt.quiet) log->sinks().front()->set_level(spdlog::level::warn);
  install_signal_handlers();

  const std::set<std::string> shm_before = launcher::dds_shm_files();
  const int domain =
      opt.domain >= 0
          ? opt.domain
          : launcher::pick_free_domain(static_cast<std::uint64_t>(::getpid()) ^
                                       static_cast<std::uint64_t>(launcher_start_ns / 1000));
  if (!opt.security.empty()) {
    opt.security =
        launcher::prepare_keystore(opt.security, run_dir, common::executable_dir(), *log);
    if (opt.security.empty()) return common::kExitFailure;
  }
  const RunPlan plan = launcher::make_run_plan(opt, run_dir, domain, common::executable_dir());
  if (!check_executables(plan.children, *log)) return common::kExitFailure;
  log->info("scenario {} ({}), law {}, {} steps of {} ns; domain {}; run folder {}", scenario.name,
            opt.scenario_path, scenario.law, scenario.steps(), scenario.dt_ns(), domain, run_dir);

  return run(opt, plan, scenario, shm_before, launcher_start_ns, *log);
}
