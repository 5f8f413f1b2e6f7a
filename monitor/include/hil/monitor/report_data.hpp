// The inputs of hil-monitor report (docs/monitor-report.md): a run folder's timeseries.csv,
// metrics.json and scenario.toml, read strictly. Every error names the file and the line (or the
// key); the command turns it into exit status 2 without writing anything. Pure: no DDS.
#pragma once

#include <cstddef>
#include <istream>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace hil::monitor::report {

// A bad input: the message starts with "FILE:LINE: " or "FILE: key 'K': ".
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// timeseries.csv (docs/metrics.md): a header naming the columns, then one row of numbers per step.
struct TimeSeries {
  std::string path;
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;  // columns[c][row]
  std::string warning;                       // set if an unterminated last line was left out
  std::size_t rows() const { return columns.empty() ? 0 : columns.front().size(); }
  // nullptr if there is no such column.
  const std::vector<double>* column(const std::string& name) const;
};

// Parses the CSV text of `path` (used in messages). Every row must have the header's column count
// and every field must be a number (to_chars' shortest form, or any decimal/exponent form; "nan",
// "inf" are accepted because a diverging run may write them). `required` columns must exist.
// Throws InputError "path:LINE: ..." on the first bad row. A last line without its newline is a
// row still being written (a live run: rows stream to disk) or cut off by a kill: it is left out
// and `warning` says so, instead of failing the report of a run in progress.
TimeSeries parse_timeseries(std::istream& in, const std::string& path,
                            const std::vector<std::string>& required = {});
TimeSeries read_timeseries(const std::string& path, const std::vector<std::string>& required = {});

// min/max-per-bucket decimation: the rows are cut into max_points / 2 buckets of consecutive
// samples and each bucket contributes its minimum and its maximum (in time order), so a spike of
// one sample survives in the plot, unlike taking every n-th sample. A bucket holding a non-finite
// y gives its first finite sample and a NaN (a break in the curve). Returns the input unchanged if
// it has at most max_points samples. The result never has more than max(max_points, 2) samples.
struct Curve {
  std::vector<double> x, y;
};
Curve decimate_min_max(const std::vector<double>& x, const std::vector<double>& y,
                       std::size_t max_points);

// metrics.json: an object. Throws InputError "path:LINE: ..." for malformed JSON (the line of the
// byte where parsing stopped) or a top level that is not an object.
nlohmann::json parse_metrics(const std::string& text, const std::string& path);
nlohmann::json read_metrics(const std::string& path);

// scenario.toml flattened to dotted keys -> value text ("controller.law" -> "scheme1",
// "disturbance.d_w[0].amplitude" -> "0.02", "actuator.chain" -> "[dead_zone]"). Throws InputError
// "path:LINE: ..." on malformed TOML.
std::map<std::string, std::string> parse_scenario(const std::string& text, const std::string& path);

// Reads a whole file; throws InputError "path: cannot open" if it cannot.
std::string read_text(const std::string& path);

// One run folder, loaded and checked.
struct Run {
  std::string dir;    // as given
  std::string label;  // legend and table header
  TimeSeries series;
  std::optional<nlohmann::json> metrics;        // absent if the folder has no metrics.json
  std::map<std::string, std::string> scenario;  // flattened; empty if no scenario.toml
  std::string scenario_text;                    // the canonical file, for the appendix
  std::vector<std::string> warnings;            // what was missing but not fatal
};

// The columns the figures cannot do without.
const std::vector<std::string>& required_columns();

// Loads RUN_DIR: timeseries.csv is required; metrics.json and scenario.toml are optional (a run
// killed hard may lack them) but must be well formed if present. Throws InputError.
Run load_run(const std::string& dir);

// Labels: `given` if not empty (one per run, else InputError), otherwise "<scenario> <law>" from
// metrics.json (or scenario.toml); runs whose labels collide get their folder's name appended,
// then, if still equal, their position.
std::vector<std::string> make_labels(const std::vector<Run>& runs,
                                     const std::vector<std::string>& given);

}  // namespace hil::monitor::report

namespace hil::monitor::report {

// The metrics.json keys the report shows (docs/metrics.md), in table order. `key` is dotted for
// nested objects ("realtime.tick_jitter_ns.p99"). A key that is present must have its kind (a
// number key may also be null: "the run ended before the window"), else InputError names it.
enum class MetricKind { kNumber, kInteger, kString, kBool, kWindow };
struct MetricRow {
  const char* group;
  const char* key;
  const char* label;
  const char* unit;
  MetricKind kind;
};
const std::vector<MetricRow>& metric_rows();

// The value at a dotted key, or nullptr.
const nlohmann::json* find_key(const nlohmann::json& object, const std::string& dotted);

}  // namespace hil::monitor::report
