#include "hil/campaign/runner.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "hil/common/process.hpp"
#include "hil/recorder/run_record.hpp"
#include "hil/scenario/scenario.hpp"
#include "hil/sim/in_process_runner.hpp"

extern char** environ;

namespace hil::campaign {

namespace fs = std::filesystem;

namespace {

constexpr const char* kCampaignCopy = "campaign.toml";

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string case_path(const std::string& out_dir, std::uint64_t index) {
  return out_dir + "/" + case_folder(index);
}

// A case's result from its folder: metrics.json (finished), else error.txt (could not run), else
// not finished.
CaseResult read_case_result(const Campaign& campaign, const std::string& case_dir,
                            std::uint64_t index) {
  std::optional<nlohmann::json> metrics;
  std::string error;
  std::error_code ec;
  if (fs::exists(case_dir + "/metrics.json", ec)) {
    try {
      metrics = nlohmann::json::parse(read_file(case_dir + "/metrics.json"));
    } catch (const std::exception& e) {
      error = "metrics.json: " + std::string(e.what());
    }
  } else if (fs::exists(case_dir + "/error.txt", ec)) {
    error = read_file(case_dir + "/error.txt");
    while (!error.empty() && (error.back() == '\n' || error.back() == '\r')) error.pop_back();
  }
  return make_case_result(campaign, index, std::move(metrics), std::move(error));
}

// Serialises the progress callback and counts the failures.
class Tally {
 public:
  Tally(const Campaign& campaign, const Progress& progress)
      : campaign_(campaign), progress_(progress) {}
  // Never throws (it runs in the workers): a result it cannot read counts as a failure.
  void add(const std::string& case_dir, std::uint64_t index) noexcept {
    bool pass = false;
    try {
      pass = read_case_result(campaign_, case_dir, index).verdict.pass;
    } catch (...) {
      pass = false;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    ++done_;
    failed_ += pass ? 0 : 1;
    try {
      if (progress_) progress_(done_, failed_);
    } catch (...) {
      // A progress line that could not be printed loses nothing.
    }
  }

 private:
  const Campaign& campaign_;
  const Progress& progress_;
  std::mutex mutex_;
  std::uint64_t done_ = 0, failed_ = 0;
};

// A child process in a process group of its own (a terminal's Ctrl-C reaches hil-campaign, which
// decides; not the child). stdout and stderr go into `log`, or, if `log` is empty, stdout is
// captured into `captured` and stderr into `captured_err` (if given; else discarded). Waits until
// it ends, polling `stop` (then SIGINT to the child, SIGKILL after 10 s) and `timeout_s` (> 0,
// the same). Returns the exit status (128 + signal if a signal ended it).
int run_child(const std::vector<std::string>& args, const std::string& log, std::string* captured,
              const std::atomic<bool>* stop = nullptr, double timeout_s = 0,
              std::string* captured_err = nullptr) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawnattr_t attributes;
  posix_spawnattr_init(&attributes);
  posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attributes, 0);
  int out_pipe[2] = {-1, -1}, err_pipe[2] = {-1, -1};
  auto close_all = [&] {
    for (int* p : {out_pipe, err_pipe}) {
      for (int i = 0; i < 2; ++i) {
        if (p[i] >= 0) close(p[i]);
        p[i] = -1;
      }
    }
  };
  if (!log.empty()) {
    posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
  } else {
    if (pipe2(out_pipe, O_CLOEXEC) != 0 || pipe2(err_pipe, O_CLOEXEC) != 0) {
      close_all();
      posix_spawn_file_actions_destroy(&actions);
      posix_spawnattr_destroy(&attributes);
      throw std::runtime_error("cannot create a pipe for " + args[0]);
    }
    posix_spawn_file_actions_adddup2(&actions, out_pipe[1], 1);  // dup2 clears O_CLOEXEC
    posix_spawn_file_actions_adddup2(&actions, err_pipe[1], 2);
  }
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, argv[0], &actions, &attributes, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attributes);
  for (int* p : {out_pipe, err_pipe}) {
    if (p[1] >= 0) close(p[1]);
    p[1] = -1;
  }
  if (rc != 0) {
    close_all();
    throw std::runtime_error("cannot start " + args[0] + ": " + std::strerror(rc));
  }
  for (int* p : {out_pipe, err_pipe}) {
    if (p[0] >= 0) fcntl(p[0], F_SETFL, O_NONBLOCK);
  }
  std::string ignored;
  auto drain = [&] {
    char buffer[4096];
    ssize_t n = 0;
    if (out_pipe[0] >= 0) {
      while ((n = read(out_pipe[0], buffer, sizeof buffer)) > 0) {
        (captured != nullptr ? *captured : ignored).append(buffer, static_cast<std::size_t>(n));
      }
    }
    if (err_pipe[0] >= 0) {
      while ((n = read(err_pipe[0], buffer, sizeof buffer)) > 0) {
        (captured_err != nullptr ? *captured_err : ignored)
            .append(buffer, static_cast<std::size_t>(n));
      }
    }
    ignored.clear();
  };
  const auto start = std::chrono::steady_clock::now();
  bool interrupted = false, killed = false;
  std::chrono::steady_clock::time_point interrupted_at;
  int status = 0;
  while (true) {
    drain();
    const pid_t done = waitpid(pid, &status, WNOHANG);
    if (done == pid) break;
    if (done < 0 && errno != EINTR) {
      close_all();
      throw std::runtime_error("waitpid for " + args[0] + ": " + std::strerror(errno));
    }
    const auto now = std::chrono::steady_clock::now();
    const bool timed_out =
        timeout_s > 0 && std::chrono::duration<double>(now - start).count() > timeout_s;
    if (!interrupted && ((stop != nullptr && stop->load()) || timed_out)) {
      kill(-pid, SIGINT);
      interrupted = true;
      interrupted_at = now;
    }
    if (interrupted && !killed && now - interrupted_at > std::chrono::seconds(10)) {
      kill(-pid, SIGKILL);
      killed = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  drain();
  close_all();
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return 255;
}

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  return s;
}

}  // namespace

std::vector<std::string> case_scenario_texts(const Campaign& campaign) {
  std::vector<std::string> texts;
  texts.reserve(campaign.runs);
  for (std::uint64_t i = 0; i < campaign.runs; ++i) {
    hil::common::Scenario scenario = case_scenario(campaign, i);
    char suffix[32];
    std::snprintf(suffix, sizeof suffix, "-case-%06llu", static_cast<unsigned long long>(i));
    scenario.name += suffix;
    texts.push_back(hil::common::to_toml(scenario));
  }
  return texts;
}

namespace {

// A metrics.json that parses as an object: a finished case. Anything else (cut short, emptied) is
// not, and is removed so the case runs again.
bool valid_metrics(const std::string& path) {
  try {
    return nlohmann::json::parse(read_file(path)).is_object();
  } catch (const std::exception&) {
    return false;
  }
}

// The case's result from its hil-run: the run's metrics.json if the run completed (exit 0), or if
// it ended because the plant diverged, which is a result of the case as in-process (its
// end_reason then reads as the in-process runner's, "diverged: ... at step k": the plant node
// names the same step). Any other end (a peer lost, a timeout, a fault of the machine) is not the
// case's result: nullopt and `error`, and the next invocation runs the case again.
std::optional<nlohmann::json> distributed_result(const std::string& dir, int status,
                                                 std::string& error) {
  const std::string path = dir + "/run/metrics.json";
  nlohmann::json m;
  try {
    m = nlohmann::json::parse(read_file(path));
  } catch (const std::exception&) {
    error = "hil-run exit " + std::to_string(status) + ", no readable " + path + " (see " + dir +
            "/hil-run.out)";
    return std::nullopt;
  }
  const std::string end = m.is_object() && m.contains("end_reason") && m["end_reason"].is_string()
                              ? m["end_reason"].get<std::string>()
                              : std::string();
  if (status == 0 && end == "completed") return m;
  static const std::string kPlantError = "plant reported an error: ";
  if (status == 1) {
    const auto at = end.find(kPlantError + "diverged: ");
    if (at != std::string::npos) {
      const auto from = at + kPlantError.size();
      const auto to = end.find(';', from);
      m["end_reason"] = end.substr(from, to == std::string::npos ? std::string::npos : to - from);
      return m;
    }
  }
  error = "hil-run exit " + std::to_string(status) + ": " + (end.empty() ? "no end_reason" : end) +
          " (not a result of the case: it runs again next time; see " + dir + "/hil-run.out)";
  return std::nullopt;
}

}  // namespace

Prepared prepare_campaign_folder(const Campaign& campaign, const std::string& out_dir,
                                 bool restart) {
  // Everything is checked before anything is written: every case's scenario (a draw the loader
  // rejects throws here, the folder untouched), the folder, the lock.
  const std::vector<std::string> texts = case_scenario_texts(campaign);
  const std::string campaign_text = read_file(campaign.file);
  const std::string copy = out_dir + "/" + kCampaignCopy;
  std::error_code ec;
  if (fs::exists(out_dir) && !fs::is_empty(out_dir, ec) && !fs::exists(copy)) {
    throw CampaignError(out_dir, 0, "--out",
                        "folder exists, is not empty and is not a campaign folder (no " +
                            std::string(kCampaignCopy) + ")");
  }
  if (fs::exists(copy) && read_file(copy) != campaign_text && !restart) {
    throw CampaignError(out_dir, 0, "--out",
                        "holds another campaign (its " + std::string(kCampaignCopy) +
                            " differs from " + campaign.file +
                            "): use another folder, or --restart to discard its results");
  }
  fs::create_directories(out_dir + "/cases", ec);
  if (ec) throw CampaignError(out_dir, 0, "--out", "cannot create the folder: " + ec.message());
  Prepared prepared;
  // One invocation at a time: two would run the same cases and write the same files.
  prepared.lock_fd = ::open((out_dir + "/.lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (prepared.lock_fd < 0 || ::flock(prepared.lock_fd, LOCK_EX | LOCK_NB) != 0) {
    if (prepared.lock_fd >= 0) ::close(prepared.lock_fd);
    throw CampaignError(out_dir, 0, "--out",
                        "another hil-campaign is using this folder (" + out_dir + "/.lock)");
  }
  if (restart) {
    for (const char* name : {"cases", "slurm", "cases.csv", "summary.json", "report.html"}) {
      fs::remove_all(out_dir + "/" + name, ec);
    }
    fs::create_directories(out_dir + "/cases", ec);
  }
  for (std::uint64_t i = 0; i < campaign.runs; ++i) {
    const std::string& text = texts[i];
    const std::string dir = case_path(out_dir, i);
    fs::create_directories(dir, ec);
    if (ec) throw CampaignError(dir, 0, "--out", "cannot create the folder: " + ec.message());
    const std::string scenario_file = dir + "/scenario.toml";
    const bool same = fs::exists(scenario_file) && read_file(scenario_file) == text;
    if (!same) {
      const bool had_results = fs::exists(dir + "/metrics.json") || fs::exists(dir + "/error.txt");
      for (const char* name : {"metrics.json", "error.txt", "run", "hil-run.out"}) {
        fs::remove_all(dir + "/" + name, ec);
      }
      prepared.restarted += had_results ? 1 : 0;
      hil::common::write_file_atomic(scenario_file, text);
    }
    const std::string metrics = dir + "/metrics.json";
    if (same && fs::exists(metrics) && valid_metrics(metrics)) {
      ++prepared.finished;
    } else {
      if (fs::exists(metrics)) {
        fs::remove(metrics, ec);
        ++prepared.invalid;
      }
      fs::remove(dir + "/error.txt", ec);  // a case that failed to run is tried again
      prepared.pending.push_back(i);
    }
  }
  hil::common::write_file_atomic(copy, campaign_text);  // last: a folder of this campaign now
  return prepared;
}

bool run_case_in_process(const std::string& case_dir, const std::atomic<bool>& stop,
                         std::string& error) {
  try {
    const hil::common::Scenario scenario =
        hil::common::load_scenario(case_dir + "/scenario.toml", {});
    hil::common::MetricsAccumulator metrics(scenario);
    const auto start = std::chrono::steady_clock::now();
    const hil::sim::RunOutcome outcome = hil::sim::run_in_process(
        scenario, [&](const hil::common::StepRecord& record) { metrics.add(record); },
        [&] { return stop.load(); });
    if (outcome.end_reason == "interrupted") {
      error = "interrupted";
      return false;
    }
    const double wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    hil::common::write_file_atomic(
        case_dir + "/metrics.json",
        metrics.finish(wall_s, outcome.complete, outcome.end_reason).dump(2) + "\n");
    return true;
  } catch (const std::exception& e) {
    error = e.what();
    return false;
  }
}

void run_local(const Campaign& campaign, const std::string& out_dir,
               const std::vector<std::uint64_t>& pending, unsigned threads,
               const std::atomic<bool>& stop, const Progress& progress) {
  Tally tally(campaign, progress);
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    while (!stop.load()) {
      const std::size_t k = next.fetch_add(1);
      if (k >= pending.size()) return;
      try {
        const std::string dir = case_path(out_dir, pending[k]);
        std::string error;
        if (!run_case_in_process(dir, stop, error)) {
          if (stop.load()) return;  // interrupted: left pending
          try {
            hil::common::write_file_atomic(dir + "/error.txt", error + "\n");
          } catch (const std::exception&) {
            // The case stays unfinished; gather reports it.
          }
        }
        tally.add(dir, pending[k]);
      } catch (...) {
        // Out of memory in this case's bookkeeping: it stays unfinished, the others go on.
      }
    }
  };
  std::vector<std::thread> pool;
  const unsigned n = std::max(
      1u,
      std::min<unsigned>(threads, static_cast<unsigned>(std::max<std::size_t>(1, pending.size()))));
  for (unsigned i = 0; i < n; ++i) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
}

void run_distributed(const Campaign& campaign, const std::string& out_dir,
                     const std::vector<std::uint64_t>& pending, const DistributedOptions& options,
                     const std::atomic<bool>& stop, const Progress& progress) {
  Tally tally(campaign, progress);
  for (const std::uint64_t index : pending) {
    if (stop.load()) return;
    const std::string dir = case_path(out_dir, index);
    std::error_code ec;
    fs::remove_all(dir + "/run", ec);
    std::vector<std::string> args = {options.hil_run, dir + "/scenario.toml", "--out",
                                     dir + "/run",    "--no-figures",         "--quiet"};
    if (options.domain >= 0) {
      args.push_back("--domain");
      args.push_back(std::to_string(options.domain));
    }
    args.insert(args.end(), options.extra_args.begin(), options.extra_args.end());
    int status = 0;
    std::string error;
    try {
      status = run_child(args, dir + "/hil-run.out", nullptr, &stop);
    } catch (const std::exception& e) {
      status = -1;
      error = e.what();
    }
    if (stop.load()) return;
    std::optional<nlohmann::json> metrics;
    if (error.empty()) metrics = distributed_result(dir, status, error);
    try {
      if (metrics) {
        hil::common::write_file_atomic(dir + "/metrics.json", metrics->dump(2) + "\n");
      } else {
        hil::common::write_file_atomic(dir + "/error.txt", error + "\n");
      }
    } catch (const std::exception&) {
      // Left unfinished; gather reports it.
    }
    tally.add(dir, index);
  }
}

void run_slurm(const Campaign& campaign, const std::string& out_dir,
               const std::vector<std::uint64_t>& pending, const SlurmOptions& options,
               const std::atomic<bool>& stop, const Progress& progress) {
  if (pending.empty()) return;
  const std::string slurm_dir = fs::absolute(out_dir + "/slurm").string();
  const std::string abs_out = fs::absolute(out_dir).string();
  std::error_code ec;
  fs::create_directories(slurm_dir, ec);
  const unsigned tasks =
      options.tasks > 0
          ? static_cast<unsigned>(std::min<std::size_t>(options.tasks, pending.size()))
          : static_cast<unsigned>(std::min<std::size_t>(64, pending.size()));
  const auto stamp = std::chrono::system_clock::now().time_since_epoch().count();
  const std::string list = slurm_dir + "/cases-" + std::to_string(stamp) + ".txt";
  std::string text;
  for (const auto i : pending) text += std::to_string(i) + "\n";
  hil::common::write_file_atomic(list, text);
  const std::string script = slurm_dir + "/job.sh";
  hil::common::write_file_atomic(
      script, "#!/bin/sh\n# One task of a hil-campaign job array (docs/campaigns.md).\nexec " +
                  hil::common::shell_quote(options.self) + " run-cases " +
                  hil::common::shell_quote(abs_out) + " --list " + hil::common::shell_quote(list) +
                  " --task \"$SLURM_ARRAY_TASK_ID\" --tasks " + std::to_string(tasks) + "\n");
  fs::permissions(script, fs::perms::owner_all | fs::perms::group_read | fs::perms::others_read);
  std::string output_dir = slurm_dir;  // sbatch expands % in --output: a literal one is %%
  for (std::size_t at = 0; (at = output_dir.find('%', at)) != std::string::npos; at += 2) {
    output_dir.insert(at, "%");
  }
  std::vector<std::string> args = {"sbatch",
                                   "--parsable",
                                   "--job-name=hil-campaign",
                                   "--array=0-" + std::to_string(tasks - 1),
                                   "--output=" + output_dir + "/%A_%a.out",
                                   "--chdir=" + abs_out};
  args.insert(args.end(), options.sbatch_args.begin(), options.sbatch_args.end());
  args.push_back(script);
  std::string out, err;
  const int status = run_child(args, "", &out, nullptr, 60, &err);
  // --parsable prints "JOBID" or "JOBID;CLUSTER" as the last line of stdout; site plugins may
  // print more (stderr is kept apart).
  std::string last;
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);) {
    if (!trim(line).empty()) last = trim(line);
  }
  const std::string job = last.substr(0, last.find(';'));
  if (status != 0 || job.empty() || job.find_first_not_of("0123456789") != std::string::npos) {
    throw std::runtime_error("sbatch failed (exit " + std::to_string(status) +
                             "): " + trim(err + out));
  }
  std::printf("hil-campaign: slurm job %s, %u array tasks, %zu cases\n", job.c_str(), tasks,
              pending.size());
  std::fflush(stdout);
  // Wait until the job has left the queue; count finished cases meanwhile for the progress.
  const auto start = std::chrono::steady_clock::now();
  std::vector<bool> seen(pending.size(), false);
  Tally tally(campaign, progress);
  auto poll_cases = [&] {
    for (std::size_t k = 0; k < pending.size(); ++k) {
      if (seen[k]) continue;
      const std::string dir = case_path(out_dir, pending[k]);
      std::error_code e1, e2;
      if (fs::exists(dir + "/metrics.json", e1) || fs::exists(dir + "/error.txt", e2)) {
        seen[k] = true;
        tally.add(dir, pending[k]);
      }
    }
  };
  // In the queue: true, false (gone: squeue lists nothing, or no longer knows the id), or an
  // error of squeue itself (the controller busy or restarting): asked again, within the bound.
  auto queued = [&](std::string& why) -> std::optional<bool> {
    std::string listed, problem;
    const int q =
        run_child({"squeue", "-h", "-j", job, "-o", "%i"}, "", &listed, nullptr, 60, &problem);
    if (q == 0) return !trim(listed).empty();
    if (problem.find("Invalid job id") != std::string::npos) return false;
    why = "squeue exit " + std::to_string(q) + ": " + trim(problem);
    return std::nullopt;
  };
  auto waited_s = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  std::string why;
  bool cancelled = false;
  while (true) {
    const std::optional<bool> in_queue = queued(why);
    poll_cases();
    if (in_queue && !*in_queue) break;
    const bool timed_out = options.timeout_s > 0 && waited_s() > options.timeout_s;
    if (stop.load() || timed_out) {
      std::string ignored;
      run_child({"scancel", job}, "", &ignored, nullptr, 60, &ignored);
      std::fprintf(stderr, "hil-campaign: slurm job %s cancelled (%s)%s\n", job.c_str(),
                   stop.load() ? "interrupted" : "--slurm-timeout-s reached",
                   why.empty() ? "" : ("; last squeue error: " + why).c_str());
      cancelled = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
  if (cancelled) {
    // Its tasks stop writing once they have left the queue (bounded: 30 s).
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (std::chrono::steady_clock::now() < until) {
      std::string ignored;
      const auto in_queue = queued(ignored);
      if (in_queue && !*in_queue) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
  }
  poll_cases();
}

std::uint64_t run_listed_cases(const std::string& out_dir, const std::string& list_file,
                               unsigned task, unsigned tasks) {
  std::ifstream in(list_file);
  if (!in) throw std::runtime_error(list_file + ": cannot open the case list");
  std::vector<std::uint64_t> cases;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty()) cases.push_back(std::stoull(line));
  }
  const std::atomic<bool> never{false};
  std::uint64_t failed = 0;
  for (std::size_t k = task; k < cases.size(); k += std::max(1u, tasks)) {
    const std::string dir = case_path(out_dir, cases[k]);
    std::string error;
    if (!run_case_in_process(dir, never, error)) {
      try {
        hil::common::write_file_atomic(dir + "/error.txt", error + "\n");
      } catch (const std::exception& e) {
        std::fprintf(stderr, "hil-campaign run-cases: %s\n", e.what());
      }
      ++failed;
    }
  }
  return failed;
}

std::vector<CaseResult> gather(const Campaign& campaign, const std::string& out_dir) {
  std::vector<CaseResult> results;
  for (std::uint64_t i = 0; i < campaign.runs; ++i) {
    results.push_back(read_case_result(campaign, case_path(out_dir, i), i));
  }
  return results;
}

}  // namespace hil::campaign
