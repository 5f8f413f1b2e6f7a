// hil-cyclone-echo: a Cyclone DDS reader of the testbench's own topics, to show that what the
// Fast DDS processes publish is readable by another vendor. Subscribes to hil/participant/status
// and hil/controller/diagnostics, writes what it decoded (CSV) and a summary (JSON), and exits when
// the clock reports FINISHED or ERROR (or after --timeout-s: exit 1).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "hil/common/lifecycle.hpp"
#include "hil/cyclone/bind_guard.hpp"
#include "hil/cyclone/support.hpp"
#include "hil_c/ControllerDiagnostics.h"
#include "hil_c/ParticipantStatus.h"

namespace {

namespace hc = hil::cyclone;

// A state as the CSV and the summary name it: an unknown value is "INVALID" (the shared table by
// value, hil/common/lifecycle.hpp).
const char* state_name(hil_LifecycleState state) {
  return hil::common::lifecycle_state_name(static_cast<long>(state), "INVALID");
}

// The shortest text that reads back to the same double (what timeseries.csv uses).
std::string shortest(double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

// 64-bit ids as JSON strings: jq 1.6 reads numbers as doubles and would round them.
std::vector<std::string> as_strings(const std::set<std::uint64_t>& ids) {
  std::vector<std::string> out;
  for (const auto id : ids) out.push_back(std::to_string(id));
  return out;
}

struct PeerSummary {
  std::uint64_t samples = 0;
  std::set<std::string> states;
  std::set<std::uint64_t> run_ids;
  std::uint64_t last_heartbeat = 0, max_last_step = 0;
  bool heartbeat_increasing = true, last_step_nondecreasing = true;
  std::int32_t pid = 0;
  std::string host;
};

struct DiagnosticsSummary {
  std::uint64_t samples = 0, first_step = 0, last_step = 0, run_id = 0;
  bool strictly_increasing = true, finite = true, one_run = true;
};

struct EchoOptions {
  int domain_id = 0;
  std::string status_out, diagnostics_out, summary_out, log_level = "info";
  std::uint64_t every = 1000;
  double timeout_s = 300, linger_s = 0.5;
};

// The command line; -1 to go on, else the exit status (--help: 0, a bad flag: CLI11's).
int parse_options(int argc, char** argv, EchoOptions& o) {
  CLI::App app{"hil-cyclone-echo: read the testbench's status and diagnostics with Cyclone DDS"};
  app.add_option("--domain", o.domain_id, "DDS domain id")->check(CLI::Range(0, 232));
  app.add_option("--status-out", o.status_out, "CSV of every status sample decoded");
  app.add_option(
      "--diagnostics-out", o.diagnostics_out,
      "CSV (step, u_rad, gamma_d_rad, zeta; shortest round-trip text) of every --every-th step");
  app.add_option("--every", o.every, "diagnostics rows to write: steps divisible by this")
      ->check(CLI::Range(1, 1000000000));
  app.add_option("--summary", o.summary_out, "JSON summary written at exit");
  app.add_option("--timeout-s", o.timeout_s, "give up (exit 1) after this")
      ->check(CLI::Range(0.1, 3600.0));
  app.add_option("--linger-s", o.linger_s, "keep reading this long after the clock finished")
      ->check(CLI::Range(0.0, 60.0));
  app.add_option("--log-level", o.log_level, "log level")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}));
  CLI11_PARSE(app, argc, argv);
  return -1;
}

// What was read, and how reading ended.
struct Echo {
  std::map<std::string, PeerSummary> peers;
  DiagnosticsSummary diag;
  std::string end_reason = "timeout";
  int status = hc::kExitFailure;
  std::int64_t finish_at =
      0;  // monotonic ns at which to stop (the clock ended + --linger-s); 0: not yet
  std::FILE* status_csv = nullptr;
  std::FILE* diag_csv = nullptr;

  void on_status(const hil_ParticipantStatus& s, const EchoOptions& o) {
    PeerSummary& p = peers[s.participant];
    if (p.samples > 0 && s.heartbeat <= p.last_heartbeat) p.heartbeat_increasing = false;
    if (s.last_step < p.max_last_step) p.last_step_nondecreasing = false;
    ++p.samples;
    p.last_heartbeat = s.heartbeat;
    p.max_last_step = std::max(p.max_last_step, s.last_step);
    p.states.insert(state_name(s.state));
    p.run_ids.insert(s.run_id);
    p.pid = s.pid;
    p.host = s.host;
    if (status_csv) {
      std::fprintf(status_csv, "%s,%s,%llu,%llu,%llu,%d,%s\n", s.participant, state_name(s.state),
                   static_cast<unsigned long long>(s.run_id),
                   static_cast<unsigned long long>(s.last_step),
                   static_cast<unsigned long long>(s.heartbeat), s.pid, s.host);
    }
    const std::string who = s.participant;
    if (who == "clock" && finish_at == 0 &&
        (s.state == hil_STATE_FINISHED || s.state == hil_STATE_ERROR)) {
      end_reason = std::string("clock ") + state_name(s.state);
      finish_at = hc::monotonic_ns() + static_cast<std::int64_t>(o.linger_s * 1e9);
    }
  }

  void on_diagnostics(const hil_ControllerDiagnostics& d, const EchoOptions& o) {
    if (diag.samples == 0) {
      diag.first_step = d.stamp.step;
      diag.run_id = d.stamp.run_id;
    } else {
      if (d.stamp.step <= diag.last_step) diag.strictly_increasing = false;
      if (d.stamp.run_id != diag.run_id) diag.one_run = false;
    }
    if (!std::isfinite(d.u_rad) || !std::isfinite(d.gamma_d_rad)) diag.finite = false;
    ++diag.samples;
    diag.last_step = d.stamp.step;
    if (diag_csv && d.stamp.step % o.every == 0) {
      std::fprintf(diag_csv, "%llu,%s,%s,%s\n", static_cast<unsigned long long>(d.stamp.step),
                   shortest(d.u_rad).c_str(), shortest(d.gamma_d_rad).c_str(),
                   shortest(d.zeta).c_str());
    }
  }

  std::uint64_t status_samples() const {
    std::uint64_t n = 0;
    for (const auto& [name, p] : peers) n += p.samples;
    return n;
  }
};

// Reads both topics until the clock ended (then --linger-s more), a signal, or --timeout-s; the
// participant is deleted on return (bounded by exit_if_teardown_hangs).
void read_until_end(const EchoOptions& o, const hc::NetworkOptions& network, spdlog::logger& log,
                    Echo& echo) {
  hc::Domain domain(o.domain_id, network, "cyclone-echo");
  const dds_entity_t status_reader =
      domain.reader(hil_ParticipantStatus_desc, "hil/participant/status", hc::status_qos());
  const dds_entity_t diag_reader = domain.reader(
      hil_ControllerDiagnostics_desc, "hil/controller/diagnostics", hc::per_step_qos(64));
  const dds_entity_t waitset = hc::checked(dds_create_waitset(domain.participant()), "waitset");
  for (const dds_entity_t reader : {status_reader, diag_reader}) {
    const dds_entity_t condition =
        hc::checked(dds_create_readcondition(reader, DDS_ANY_STATE), "read condition");
    hc::checked(dds_waitset_attach(waitset, condition, reader), "attach");
  }
  log.info(
      "cyclone-echo: domain {}, reading hil/participant/status and "
      "hil/controller/diagnostics",
      o.domain_id);
  const std::int64_t deadline = hc::monotonic_ns() + static_cast<std::int64_t>(o.timeout_s * 1e9);
  for (;;) {
    const std::int64_t now = hc::monotonic_ns();
    if (hc::shutdown_requested()) {
      echo.end_reason = "signal";
      echo.status = hc::kExitInterrupted;
      break;
    }
    if (echo.finish_at != 0 && now >= echo.finish_at) {
      echo.status = hc::kExitOk;
      break;
    }
    if (now >= deadline) {
      log.error("the clock did not finish within {} s", o.timeout_s);
      break;
    }
    dds_waitset_wait(waitset, nullptr, 0, DDS_MSECS(20));
    hc::take_each<hil_ParticipantStatus>(
        status_reader,
        [&](const hil_ParticipantStatus& s, const dds_sample_info_t&) { echo.on_status(s, o); });
    hc::take_each<hil_ControllerDiagnostics>(
        diag_reader, [&](const hil_ControllerDiagnostics& d, const dds_sample_info_t&) {
          echo.on_diagnostics(d, o);
        });
  }
  hc::exit_if_teardown_hangs(echo.status);
}

nlohmann::json summary_of(const Echo& echo) {
  nlohmann::json summary;
  summary["end_reason"] = echo.end_reason;
  summary["rewritten_binds"] = hc::rewritten_binds();
  for (const auto& [name, p] : echo.peers) {
    summary["participants"][name] = {
        {"samples", p.samples},
        {"states", std::vector<std::string>(p.states.begin(), p.states.end())},
        {"run_ids", as_strings(p.run_ids)},
        {"max_last_step", p.max_last_step},
        {"heartbeat_increasing", p.heartbeat_increasing},
        {"last_step_nondecreasing", p.last_step_nondecreasing},
        {"pid", p.pid},
        {"host", p.host}};
  }
  const DiagnosticsSummary& diag = echo.diag;
  summary["diagnostics"] = {{"samples", diag.samples},
                            {"first_step", diag.first_step},
                            {"last_step", diag.last_step},
                            {"run_id", std::to_string(diag.run_id)},
                            {"strictly_increasing", diag.strictly_increasing},
                            {"one_run", diag.one_run},
                            {"finite", diag.finite}};
  return summary;
}

}  // namespace

int main(int argc, char** argv) {
  EchoOptions options;
  if (const int exit_status = parse_options(argc, argv, options); exit_status >= 0) {
    return exit_status;
  }
  auto log = hc::make_logger("cyclone-echo", options.log_level, "");
  hc::install_signal_handlers();
  hc::NetworkOptions network;
  hc::install_bind_guard(network.interface_address);

  Echo echo;
  if (!options.status_out.empty()) echo.status_csv = std::fopen(options.status_out.c_str(), "w");
  if (!options.diagnostics_out.empty()) {
    echo.diag_csv = std::fopen(options.diagnostics_out.c_str(), "w");
  }
  if ((!options.status_out.empty() && echo.status_csv == nullptr) ||
      (!options.diagnostics_out.empty() && echo.diag_csv == nullptr)) {
    log->error("cannot open an output file");
    return hc::kExitUsage;
  }
  if (echo.status_csv) {
    std::fputs("participant,state,run_id,last_step,heartbeat,pid,host\n", echo.status_csv);
  }
  if (echo.diag_csv) std::fputs("step,u_rad,gamma_d_rad,zeta\n", echo.diag_csv);

  read_until_end(options, network, *log, echo);
  if (echo.status_csv) std::fclose(echo.status_csv);
  if (echo.diag_csv) std::fclose(echo.diag_csv);

  const nlohmann::json summary = summary_of(echo);
  if (!options.summary_out.empty()) {
    std::ofstream(options.summary_out) << summary.dump(2) << "\n";
  } else {
    std::cout << summary.dump(2) << "\n";
  }
  log->info("{}: {} status samples from {} participants, {} diagnostics samples; exit {}",
            echo.end_reason, echo.status_samples(), echo.peers.size(), echo.diag.samples,
            echo.status);
  return echo.status;
}
