// hil-monitor report RUN_DIR [RUN_DIR ...] (issue 6, docs/monitor-report.md): one self-contained
// HTML page with the runs' figures overlaid (paper Figures 1-5 style), the metrics table and the
// scenario keys in which the runs differ. Reads only the run folders: no DDS participant.
// Exit status: 0 written, 2 bad command line or bad input (the message names the file and line or
// key; nothing is written), 1 the page could not be written.
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>
#include <vector>

#include "hil/common/process.hpp"
#include "hil/monitor/commands.hpp"
#include "hil/monitor/report.hpp"
#include "hil/recorder/run_record.hpp"

namespace hil::monitor {
namespace {

struct ReportArgs {
  std::vector<std::string> dirs;
  std::string out, title;
  std::vector<std::string> labels;
  std::size_t max_points = 2000;
};

int run_report(const ReportArgs& args) {
  namespace r = hil::monitor::report;
  std::vector<r::Run> runs;
  std::string out = args.out;
  try {
    if (out.empty()) {
      // Several runs have no one folder the page belongs to: ask rather than guess.
      if (args.dirs.size() > 1) {
        std::fprintf(stderr, "hil-monitor report: %zu runs: give --out FILE for the page\n",
                     args.dirs.size());
        return common::kExitUsage;
      }
      out = args.dirs[0] + (args.dirs[0].back() == '/' ? "" : "/") + "report.html";
    }
    const auto parent = std::filesystem::path(out).parent_path();
    if (!parent.empty() && !std::filesystem::is_directory(parent)) {
      std::fprintf(stderr, "hil-monitor report: --out %s: folder %s does not exist\n", out.c_str(),
                   parent.c_str());
      return common::kExitUsage;
    }
    for (const std::string& dir : args.dirs) runs.push_back(r::load_run(dir));
    const auto labels = r::make_labels(runs, args.labels);
    for (std::size_t i = 0; i < runs.size(); ++i) runs[i].label = labels[i];
  } catch (const r::InputError& e) {
    std::fprintf(stderr, "hil-monitor report: %s\n", e.what());
    return common::kExitUsage;
  }
  for (const auto& run : runs) {
    for (const auto& w : run.warnings)
      std::fprintf(stderr, "hil-monitor report: warning: %s\n", w.c_str());
  }
  r::Options options;
  options.title = args.title;
  options.max_points = args.max_points;
  const std::string page = r::render_html(runs, options);
  try {
    common::write_file_atomic(out, page);  // temp file + rename: never a half page
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hil-monitor report: %s\n", e.what());
    return common::kExitFailure;
  }
  std::printf("report: %s (%zu run%s, %zu bytes)\n", out.c_str(), runs.size(),
              runs.size() == 1 ? "" : "s", page.size());
  return common::kExitOk;
}

}  // namespace

Command add_report_command(CLI::App& app) {
  auto args = std::make_shared<ReportArgs>();
  Command command;
  auto* sub = app.add_subcommand(
      "report", "one self-contained HTML page: figures (paper Figs. 1-5) and metrics of runs");
  sub->add_option("run_dirs", args->dirs, "run folders (hil-sim / hil-run output)")->required();
  sub->add_option("--out,-o", args->out,
                  "output file (default RUN_DIR/report.html; required with several runs)");
  sub->add_option("--title", args->title, "page title (default: from the run labels)");
  sub->add_option("--label", args->labels,
                  "legend label of a run, once per run in order (default: scenario and law)")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  add_bounded_option(sub, "--max-points", args->max_points, "points per curve after decimation", 16,
                     10000000);
  command.subcommand = sub;
  command.run = [args] { return run_report(*args); };
  return command;
}

}  // namespace hil::monitor
