// hil-campaign: a robustness campaign, i.e. a base scenario run many times with dispersed
// parameters and judged by pass criteria (docs/campaigns.md).
//   hil-campaign CAMPAIGN.toml --out DIR [--backend local|distributed|slurm] ...
//   hil-campaign compare DIR... --out FILE.html                   (campaigns side by side)
//   hil-campaign run-cases DIR --list FILE --task T --tasks N     (one Slurm array task)
#include <unistd.h>  // isatty

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "hil/campaign/campaign.hpp"
#include "hil/campaign/results.hpp"
#include "hil/campaign/runner.hpp"
#include "hil/common/process.hpp"
#include "hil/recorder/run_record.hpp"

namespace {

// Cases done, failures so far, rate and ETA: on a terminal one line rewritten at most 5 times a
// second; otherwise a line at every tenth of the cases.
class ProgressLine {
 public:
  ProgressLine(std::uint64_t total) : total_(total), tty_(isatty(STDERR_FILENO) == 1) {}
  void update(std::uint64_t done, std::uint64_t failed) {
    const auto now = std::chrono::steady_clock::now();
    const bool last = done == total_;
    if (tty_) {
      if (!last && now - shown_ < std::chrono::milliseconds(200)) return;
    } else {
      const std::uint64_t tenth = total_ >= 10 ? total_ / 10 : 1;
      if (!last && done % tenth != 0) return;
    }
    shown_ = now;
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const double rate = elapsed > 0 ? static_cast<double>(done) / elapsed : 0;
    const double eta = rate > 0 ? static_cast<double>(total_ - done) / rate : 0;
    std::fprintf(stderr, "%scases %llu/%llu, failures %llu, %.1f cases/s, ETA %.0f s%s",
                 tty_ ? "\r" : "", static_cast<unsigned long long>(done),
                 static_cast<unsigned long long>(total_), static_cast<unsigned long long>(failed),
                 rate, eta, tty_ ? (last ? "\n" : "   ") : "\n");
    std::fflush(stderr);
  }

 private:
  const std::uint64_t total_;
  const bool tty_;
  const std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point shown_{};
};

// The command line: the campaign run itself and its two subcommands.
struct Cli {
  std::string campaign_file, out_dir, backend = "local";
  unsigned threads = std::max(1u, std::thread::hardware_concurrency());
  int domain = -1;
  bool check_only = false, restart = false;
  hil::campaign::SlurmOptions slurm;
  // run-cases
  CLI::App* run_cases = nullptr;
  std::string run_dir, list_file;
  unsigned task = 0, tasks = 1;
  // compare
  CLI::App* compare = nullptr;
  std::vector<std::string> compare_dirs;
  std::string compare_out;
};

void add_options(CLI::App& app, Cli& cli) {
  app.add_option("campaign", cli.campaign_file, "campaign file (TOML)");
  app.add_option("--out,-o", cli.out_dir, "campaign folder to write (or to complete)");
  app.add_option("--backend", cli.backend, "local | distributed | slurm")
      ->check(CLI::IsMember({"local", "distributed", "slurm"}))
      ->capture_default_str();
  app.add_option("--threads", cli.threads, "local: worker threads (default: the cores)")
      ->check(CLI::Range(1u, 1024u));
  app.add_option("--domain", cli.domain, "distributed: the DDS domain of the runs")
      ->check(CLI::Range(0, 232));
  app.add_option("--slurm-tasks", cli.slurm.tasks, "slurm: array tasks (default: min(cases, 64))");
  cli.slurm.timeout_s = 86400;
  app.add_option("--slurm-timeout-s", cli.slurm.timeout_s,
                 "slurm: cancel the job (scancel) if it is still queued or running after this long")
      ->check(CLI::Range(1.0, 30.0 * 86400))
      ->capture_default_str();
  app.add_option("--sbatch-arg", cli.slurm.sbatch_args,
                 "slurm: an extra sbatch argument (repeatable)");
  app.add_flag("--check", cli.check_only,
               "load and check the campaign file and every case's scenario, print it, and exit");
  app.add_flag("--restart", cli.restart,
               "--out holds another campaign (or this one): remove its results and start again");
  cli.run_cases = app.add_subcommand("run-cases", "run listed cases (a Slurm array task)");
  cli.run_cases->add_option("dir", cli.run_dir, "campaign folder")->required();
  cli.run_cases->add_option("--list", cli.list_file, "file of case indices")->required();
  cli.run_cases->add_option("--task", cli.task, "this task's index")->required();
  cli.run_cases->add_option("--tasks", cli.tasks, "number of tasks")
      ->required()
      ->check(CLI::Range(1u, 100000u));
  cli.compare = app.add_subcommand("compare", "campaign folders side by side in one page");
  cli.compare->add_option("dirs", cli.compare_dirs, "campaign folders (one law each)")->required();
  cli.compare->add_option("--out,-o", cli.compare_out, "the HTML page to write")->required();
}

// A finished campaign folder's summary.json and cases.csv; throws with the file at fault.
hil::campaign::CampaignView read_campaign_view(const std::string& dir) {
  hil::campaign::CampaignView v;
  v.folder = dir;
  std::ifstream summary(dir + "/summary.json");
  if (!summary)
    throw std::runtime_error(dir + "/summary.json: cannot open (not a campaign folder?)");
  try {
    v.summary = nlohmann::json::parse(summary);
  } catch (const std::exception& e) {
    throw std::runtime_error(dir + "/summary.json: " + e.what());
  }
  hil::campaign::check_summary(v.summary, dir + "/summary.json");
  std::ifstream csv(dir + "/cases.csv");
  if (!csv) throw std::runtime_error(dir + "/cases.csv: cannot open");
  std::stringstream text;
  text << csv.rdbuf();
  v.cases = hil::campaign::parse_cases_csv(text.str(), dir + "/cases.csv");
  return v;
}

// hil-campaign compare DIR... --out FILE.html
int run_compare(const Cli& cli) {
  using namespace hil;
  std::vector<campaign::CampaignView> views;
  for (const auto& dir : cli.compare_dirs) {
    try {
      views.push_back(read_campaign_view(dir));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "hil-campaign compare: %s\n", e.what());
      return common::kExitUsage;
    }
  }
  try {
    common::write_file_atomic(cli.compare_out, campaign::compare_html(views));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hil-campaign compare: %s\n", e.what());
    return common::kExitFailure;
  }
  std::printf("hil-campaign compare: %s\n", cli.compare_out.c_str());
  return common::kExitOk;
}

// hil-campaign run-cases DIR --list FILE --task T --tasks N
int run_array_task(const Cli& cli) {
  using namespace hil;
  try {
    const auto failed = campaign::run_listed_cases(cli.run_dir, cli.list_file, cli.task, cli.tasks);
    return failed == 0 ? common::kExitOk : common::kExitFailure;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hil-campaign run-cases: %s\n", e.what());
    return common::kExitFailure;
  }
}

// --check: every case's scenario loads; the campaign printed.
int check_campaign(const hil::campaign::Campaign& c) {
  using namespace hil;
  try {
    (void)campaign::case_scenario_texts(c);  // every case's draws through the scenario loader
  } catch (const common::ScenarioError& e) {
    std::fprintf(stderr, "hil-campaign: %s\n", e.what());
    return common::kExitUsage;
  }
  std::printf("campaign %s: base %s (law %s), %llu runs, seed %llu\n", c.file.c_str(),
              c.base_path.c_str(), c.base.law.c_str(), static_cast<unsigned long long>(c.runs),
              static_cast<unsigned long long>(c.seed));
  for (const auto& d : c.dispersions) {
    std::printf("  dispersion %-40s %s\n", d.key.c_str(), campaign::kind_name(d.distribution.kind));
  }
  for (const auto& k : c.criteria) std::printf("  criterion  %s\n", k.describe().c_str());
  return common::kExitOk;
}

// What the folder holds already and what is left to run, in a line or three on stdout.
void print_plan(const Cli& cli, const hil::campaign::Campaign& c,
                const hil::campaign::Prepared& prepared) {
  std::printf(
      "hil-campaign: %llu cases (%s, law %s): %llu done earlier, %llu to run on the %s "
      "backend%s\n",
      static_cast<unsigned long long>(c.runs), c.base.name.c_str(), c.base.law.c_str(),
      static_cast<unsigned long long>(prepared.finished),
      static_cast<unsigned long long>(prepared.pending.size()), cli.backend.c_str(),
      cli.backend == "local" ? (" (" + std::to_string(cli.threads) + " threads)").c_str() : "");
  if (prepared.restarted > 0) {
    std::printf("hil-campaign: %llu cases whose scenario changed: their results removed\n",
                static_cast<unsigned long long>(prepared.restarted));
  }
  if (prepared.invalid > 0) {
    std::printf("hil-campaign: %llu unreadable metrics.json removed: those cases run again\n",
                static_cast<unsigned long long>(prepared.invalid));
  }
  std::fflush(stdout);
}

// Runs the pending cases on the chosen backend until done or ^C (`stop`). Returns the exit status
// of the backend and the wall time it took.
int run_pending(Cli& cli, const hil::campaign::Campaign& c, const hil::campaign::Prepared& prepared,
                std::atomic<bool>& stop, double& wall_s) {
  using namespace hil;
  common::Shutdown::install();
  std::atomic<bool> finished{false};
  std::thread watcher([&] {
    while (!finished.load()) {
      if (common::Shutdown::requested()) stop.store(true);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });
  ProgressLine line(prepared.pending.size());
  const campaign::Progress progress = [&](std::uint64_t done, std::uint64_t failed) {
    line.update(done, failed);
  };
  const auto start = std::chrono::steady_clock::now();
  int status = common::kExitOk;
  try {
    if (cli.backend == "local") {
      campaign::run_local(c, cli.out_dir, prepared.pending, cli.threads, stop, progress);
    } else if (cli.backend == "distributed") {
      campaign::DistributedOptions options;
      options.hil_run = common::executable_dir() + "/hil-run";
      options.domain = cli.domain;
      campaign::run_distributed(c, cli.out_dir, prepared.pending, options, stop, progress);
    } else {
      cli.slurm.self = common::executable_path();
      campaign::run_slurm(c, cli.out_dir, prepared.pending, cli.slurm, stop, progress);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hil-campaign: %s\n", e.what());
    status = common::kExitFailure;
  }
  finished.store(true);
  watcher.join();
  wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return status;
}

// The campaign's results from every case folder: cases.csv, summary.json, report.html. Throws.
nlohmann::json write_results(const Cli& cli, const hil::campaign::Campaign& c,
                             const hil::campaign::Prepared& prepared, double wall_s) {
  using namespace hil;
  const std::vector<campaign::CaseResult> results = campaign::gather(c, cli.out_dir);
  nlohmann::json summary = campaign::summarize(c, results);
  summary["last_invocation"] = {{"backend", cli.backend},
                                {"threads", cli.backend == "local" ? cli.threads : 1u},
                                {"cases_run", prepared.pending.size()},
                                {"wall_time_s", wall_s}};
  common::write_file_atomic(cli.out_dir + "/cases.csv", campaign::cases_csv(c, results));
  common::write_file_atomic(cli.out_dir + "/summary.json", summary.dump(2) + "\n");
  common::write_file_atomic(cli.out_dir + "/report.html",
                            campaign::report_html(c, results, summary, cli.out_dir));
  return summary;
}

// The outcome on stdout, what is left undone on stderr; the exit status.
int report_outcome(const Cli& cli, const nlohmann::json& summary, std::size_t cases_run,
                   double wall_s, bool stopped, int status) {
  using namespace hil;
  const auto unfinished =
      summary["runs"].get<std::uint64_t>() - summary["finished"].get<std::uint64_t>();
  std::printf(
      "hil-campaign: %llu runs, %llu passes, %llu failures: pass rate %.4f, >= %.4f at %.0f %% "
      "confidence%s; %.1f s wall for %zu cases\n",
      static_cast<unsigned long long>(summary["runs"].get<std::uint64_t>()),
      static_cast<unsigned long long>(summary["passes"].get<std::uint64_t>()),
      static_cast<unsigned long long>(summary["failures"].get<std::uint64_t>()),
      summary["pass_rate"].get<double>(), summary["pass_probability_lower_bound"].get<double>(),
      100 * summary["confidence"].get<double>(),
      summary["target"].is_null()
          ? ""
          : (summary["target"]["met"].get<bool>() ? " (target met)" : " (target NOT met)"),
      wall_s, cases_run);
  std::printf("hil-campaign: %s/cases.csv, summary.json, report.html\n", cli.out_dir.c_str());
  if (stopped && unfinished > 0) {
    std::fprintf(stderr,
                 "hil-campaign: interrupted with %llu cases unfinished: run the same command again "
                 "to complete the campaign\n",
                 static_cast<unsigned long long>(unfinished));
    return common::kExitInterrupted;
  }
  if (unfinished > 0) {
    std::fprintf(stderr,
                 "hil-campaign: %llu cases unfinished (see the errors above and their "
                 "cases/NNNNNN/error.txt): run the same command again to complete the campaign\n",
                 static_cast<unsigned long long>(unfinished));
    return common::kExitFailure;
  }
  return status;
}

// hil-campaign CAMPAIGN.toml --out DIR: load, prepare the folder, run what is pending, summarize.
int run_campaign(Cli& cli) {
  using namespace hil;
  if (cli.campaign_file.empty()) {
    std::fprintf(stderr, "hil-campaign: no campaign file given (see --help)\n");
    return common::kExitUsage;
  }
  campaign::Campaign c;
  try {
    c = campaign::load_campaign(cli.campaign_file);
  } catch (const common::ScenarioError& e) {
    std::fprintf(stderr, "hil-campaign: %s\n", e.what());
    return common::kExitUsage;
  }
  if (cli.check_only) return check_campaign(c);
  if (cli.out_dir.empty()) {
    std::fprintf(stderr, "hil-campaign: --out is required\n");
    return common::kExitUsage;
  }
  campaign::Prepared prepared;
  try {
    prepared = campaign::prepare_campaign_folder(c, cli.out_dir, cli.restart);
  } catch (const common::ScenarioError& e) {
    std::fprintf(stderr, "hil-campaign: %s\n", e.what());
    return common::kExitUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hil-campaign: %s: %s\n", cli.out_dir.c_str(), e.what());
    return common::kExitFailure;
  }
  print_plan(cli, c, prepared);
  std::atomic<bool> stop{false};
  double wall_s = 0;
  const int status = run_pending(cli, c, prepared, stop, wall_s);
  nlohmann::json summary;
  try {
    summary = write_results(cli, c, prepared, wall_s);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hil-campaign: %s\n", e.what());
    return common::kExitFailure;
  }
  return report_outcome(cli, summary, prepared.pending.size(), wall_s, stop.load(), status);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hil-campaign: run a robustness campaign (docs/campaigns.md)"};
  Cli cli;
  add_options(app, cli);
  if (const int status = hil::common::parse_command_line(app, argc, argv); status >= 0) {
    return status;
  }
  if (*cli.compare) return run_compare(cli);
  if (*cli.run_cases) return run_array_task(cli);
  return run_campaign(cli);
}
