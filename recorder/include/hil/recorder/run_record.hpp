// A run's outputs (docs/metrics.md): the folder every run writes, in-process or distributed.
//   scenario.toml    the canonical scenario as run
//   timeseries.csv   one row per step (StepRecord, the columns of record_fields.hpp), numbers in
//                    shortest round-trip form
//   metrics.json     documented keys (docs/metrics.md)
//   fig*.png         figures in the style of the paper's Figures 1-5 (gnuplot)
// Rows stream to disk as they come: memory stays bounded on long runs.
#pragma once

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hil/recorder/record_fields.hpp"
#include "hil/scenario/scenario.hpp"

namespace hil::common {

// StepRecord (everything recorded about step k) is declared by the table in record_fields.hpp.

// The CSV header line (without newline, kTimeseriesHeader), and one row formatted the same way by
// every writer: the columns of HIL_RECORD_FIELDS in order.
const char* timeseries_header();
void format_timeseries_row(const StepRecord& record, std::string& line);

// Streams StepRecords to timeseries.csv.
class TimeSeriesWriter {
 public:
  explicit TimeSeriesWriter(const std::string& path);  // throws std::runtime_error naming the path
  ~TimeSeriesWriter();
  TimeSeriesWriter(const TimeSeriesWriter&) = delete;
  TimeSeriesWriter& operator=(const TimeSeriesWriter&) = delete;
  void write(const StepRecord& record);
  void flush();

 private:
  std::FILE* file_ = nullptr;
  std::string line_;
};

// Online metrics over the scenario's evaluation window (docs/metrics.md lists every key).
class MetricsAccumulator {
 public:
  explicit MetricsAccumulator(const Scenario& scenario);
  void add(const StepRecord& record);
  // Timing and completion are known only to the runner.
  nlohmann::json finish(double wall_time_s, bool complete, const std::string& end_reason,
                        std::uint64_t overruns = 0) const;
  std::uint64_t steps() const { return steps_; }

 private:
  double dt_s_, eval_start_s_, eval_end_s_;
  std::string scenario_name_, law_;
  std::uint64_t steps_ = 0, window_steps_ = 0;
  double last_t_s_ = 0;
  double sum_e2_ = 0, max_e_ = 0, sum_u2_ = 0;
  double u_max_ = 0, delta_max_ = 0, delta_rate_max_ = 0, delta_variation_ = 0;
  double previous_delta_ = 0;
  bool have_previous_ = false;
  double zeta_max_ = 0, zeta_last_ = 0;
  std::uint64_t guard_steps_ = 0, guard_steps_total_ = 0, dead_band_steps_ = 0,
                backlash_hold_steps_ = 0, saturated_steps_ = 0, rate_limited_steps_ = 0;
};

// Writes the gnuplot script for the run folder's figures and runs gnuplot on it. Returns false (and
// says why in `error`) if gnuplot is missing or fails; the run folder is still valid without
// figures.
bool write_figures(const std::string& run_dir, const std::string& title, std::string& error);

// Writes text to a file atomically (temp file + rename): nothing half-written is ever left.
void write_file_atomic(const std::string& path, const std::string& text);

}  // namespace hil::common
