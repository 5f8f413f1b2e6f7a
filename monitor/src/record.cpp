// hil-monitor record (docs/monitor-record.md): a live run into a run folder in hil-sim's format
// (scenario.toml, timeseries.csv, metrics.json) plus recording.mcap, every topic of the contract
// with its IDL schema and each sample's CDR bytes, so the recording opens in Foxglove.
//   --barrier: in the lockstep barrier as participant NAME (the run must expect it: hil-run
//              --expect NAME): reliable readers, step k acknowledged only once its row and every
//              per-step sample of k are written; nothing is lost at full lockstep speed.
//   otherwise: an observer outside the barrier with best-effort readers (a reliable observer can
//              stall the loop, docs/monitor.md): a step whose samples did not all arrive is left
//              out of timeseries.csv and counted (steps_missing), never guessed.
// The rows come from hil-run's recorder (hil::recorder::Recorder), so they are assembled exactly as
// hil-sim's and hil-run's.
#include <memory>

#include "hil/monitor/commands.hpp"
#include "record_parts.hpp"

namespace hil::monitor {
namespace {

int run_record(const common::NodeOptions& cli, const RecordOptions& ro) {
  RecordSession session(cli, ro);
  if (auto exit = session.open_output()) return *exit;
  if (auto exit = session.join_run()) return *exit;
  if (auto exit = session.wait_for_peers()) return *exit;
  if (auto exit = session.open_recording()) return *exit;
  session.add_channels();
  if (auto exit = session.create_recorder()) return *exit;
  session.create_readers();
  session.wait_for_writers();
  session.record();
  session.drain();
  const int exit_status = session.finish();
  common::exit_if_teardown_hangs(exit_status);
  session.close();
  return exit_status;
}

}  // namespace

Command add_record_command(CLI::App& app, const common::NodeOptions& options) {
  auto ro = std::make_shared<RecordOptions>();
  Command command;
  auto* sub = app.add_subcommand(
      "record",
      "record a live run: a run folder in hil-sim's format and an MCAP file with the IDL schemas "
      "(docs/monitor-record.md)");
  sub->add_option("--out,-o", ro->out, "run folder to write (created; must be empty or new)")
      ->required();
  sub->add_flag("--barrier", ro->barrier,
                "take part in the lockstep barrier (start the run with hil-run --expect NAME): "
                "nothing is lost; otherwise best effort, and missing steps are counted");
  sub->add_option("--name", ro->name, "participant name in the barrier")
      ->check([](const std::string& name) -> std::string {
        if (name.empty() || name.size() > 31) return "a participant name has 1 to 31 characters";
        return "";
      })
      ->capture_default_str();
  add_bounded_option(sub, "--duration-s", ro->duration_s,
                     "stop after this long (0 = at the end of the run); in the barrier, leaving "
                     "early ends the run",
                     0.0, 1e7, ShowDefault::kNo);
  add_bounded_option(sub, "--wait-s", ro->wait_s, "how long to wait for a run (its configuration)",
                     0.1, 3600.0);
  sub->add_flag("--force", ro->force, "record into an existing non-empty folder");
  command.subcommand = sub;
  command.run = [&options, ro] { return run_record(options, *ro); };
  return command;
}

}  // namespace hil::monitor
