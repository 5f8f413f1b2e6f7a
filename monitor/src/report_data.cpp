#include "hil/monitor/report_data.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <set>
#include <sstream>

#include <toml++/toml.h>

#include "hil/recorder/record_fields.hpp"

namespace hil::monitor::report {
namespace {

namespace fs = std::filesystem;

std::string at_line(const std::string& path, std::size_t line) {
  return path + ":" + std::to_string(line) + ": ";
}

void split(const std::string& line, std::vector<std::string_view>& fields) {
  fields.clear();
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    if (comma == std::string::npos) {
      fields.emplace_back(line.data() + start, line.size() - start);
      return;
    }
    fields.emplace_back(line.data() + start, comma - start);
    start = comma + 1;
  }
}

bool parse_number(std::string_view text, double& value) {
  if (text.empty()) return false;
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (*first == '+') ++first;  // from_chars refuses a leading '+'; other writers may use one
  const auto result = std::from_chars(first, last, value);
  return result.ec == std::errc() && result.ptr == last;
}

std::string kind_name(const nlohmann::json& v) {
  return v.is_null() ? "null" : v.type_name();
}

std::string folder_name(const std::string& dir) {
  std::string d = dir;
  while (d.size() > 1 && d.back() == '/') d.pop_back();
  const std::string name = fs::path(d).filename().string();
  return name.empty() ? d : name;
}

void flatten(const toml::node& node, const std::string& prefix,
             std::map<std::string, std::string>& out);

std::string value_text(const toml::node& node) {
  if (const auto* s = node.as_string()) return s->get();
  if (const auto* i = node.as_integer()) return std::to_string(i->get());
  if (const auto* b = node.as_boolean()) return b->get() ? "true" : "false";
  if (const auto* f = node.as_floating_point()) {
    char buffer[32];
    const auto r = std::to_chars(buffer, buffer + sizeof buffer, f->get());
    return std::string(buffer, r.ptr);
  }
  std::ostringstream text;  // dates and times: toml++'s own form
  node.visit([&](const auto& n) { text << n; });
  return text.str();
}

void flatten(const toml::node& node, const std::string& prefix,
             std::map<std::string, std::string>& out) {
  if (const auto* table = node.as_table()) {
    for (const auto& [key, child] : *table) {
      flatten(child,
              prefix.empty() ? std::string(key.str()) : prefix + "." + std::string(key.str()), out);
    }
    return;
  }
  if (const auto* array = node.as_array()) {
    if (array->is_array_of_tables() && !array->empty()) {
      for (std::size_t i = 0; i < array->size(); ++i) {
        flatten(*array->get(i), prefix + "[" + std::to_string(i) + "]", out);
      }
    } else {
      std::string text = "[";
      for (std::size_t i = 0; i < array->size(); ++i) {
        text += (i ? ", " : "") + value_text(*array->get(i));
      }
      out[prefix] = text + "]";
    }
    return;
  }
  out[prefix] = value_text(node);
}

void check_metrics(const nlohmann::json& m, const std::string& path) {
  for (const MetricRow& row : metric_rows()) {
    const nlohmann::json* v = find_key(m, row.key);
    if (v == nullptr) continue;
    bool ok = false;
    const char* expected = "";
    switch (row.kind) {
      case MetricKind::kNumber:
        ok = v->is_number() || v->is_null();
        expected = "a number or null";
        break;
      case MetricKind::kInteger:
        ok = v->is_number_integer() || v->is_null();
        expected = "an integer";
        break;
      case MetricKind::kString:
        ok = v->is_string();
        expected = "a string";
        break;
      case MetricKind::kBool:
        ok = v->is_boolean();
        expected = "true or false";
        break;
      case MetricKind::kWindow:
        ok = v->is_array() && v->size() == 2 && (*v)[0].is_number() && (*v)[1].is_number();
        expected = "[start, end] in seconds";
        break;
    }
    if (!ok) {
      throw InputError(path + ": key '" + row.key + "': expected " + expected + ", got " +
                       kind_name(*v) + " " + v->dump());
    }
  }
}

}  // namespace

const std::vector<double>* TimeSeries::column(const std::string& name) const {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return &columns[i];
  }
  return nullptr;
}

TimeSeries parse_timeseries(std::istream& in, const std::string& path,
                            const std::vector<std::string>& required) {
  TimeSeries ts;
  ts.path = path;
  std::string line;
  std::vector<std::string_view> fields;
  std::size_t line_no = 0;
  std::size_t blank_line = 0;  // a blank line is only allowed at the end
  while (std::getline(in, line)) {
    ++line_no;
    if (in.eof() && line_no > 1) {  // no newline after it: not a finished row
      if (!line.empty()) {
        ts.warning = at_line(path, line_no) + "last line has no newline (run still writing, or " +
                     "cut off): left out";
      }
      break;
    }
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line_no == 1) {
      if (line.empty()) throw InputError(at_line(path, 1) + "empty header line");
      split(line, fields);
      std::set<std::string> seen;
      for (const auto f : fields) {
        std::string name(f);
        if (name.empty()) throw InputError(at_line(path, 1) + "empty column name in the header");
        if (!seen.insert(name).second) {
          throw InputError(at_line(path, 1) + "column '" + name + "' appears twice");
        }
        ts.names.push_back(name);
      }
      for (const std::string& r : required) {
        if (!seen.count(r))
          throw InputError(at_line(path, 1) + "no column '" + r + "' in the header");
      }
      ts.columns.resize(ts.names.size());
      continue;
    }
    if (line.empty()) {
      if (blank_line == 0) blank_line = line_no;
      continue;
    }
    if (blank_line != 0) throw InputError(at_line(path, blank_line) + "empty row");
    split(line, fields);
    if (fields.size() != ts.names.size()) {
      throw InputError(at_line(path, line_no) + std::to_string(fields.size()) +
                       " fields, the header has " + std::to_string(ts.names.size()));
    }
    for (std::size_t c = 0; c < fields.size(); ++c) {
      double value = 0;
      if (!parse_number(fields[c], value)) {
        throw InputError(at_line(path, line_no) + "column '" + ts.names[c] + "': '" +
                         std::string(fields[c]) + "' is not a number");
      }
      ts.columns[c].push_back(value);
    }
  }
  if (in.bad()) throw InputError(path + ": read error");
  if (line_no == 0) throw InputError(path + ": empty file (expected the header line)");
  if (ts.rows() == 0) throw InputError(at_line(path, 2) + "no data rows after the header");
  return ts;
}

TimeSeries read_timeseries(const std::string& path, const std::vector<std::string>& required) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw InputError(path + ": cannot open (" + (fs::exists(path) ? "unreadable" : "missing") +
                     ")");
  return parse_timeseries(in, path, required);
}

Curve decimate_min_max(const std::vector<double>& x, const std::vector<double>& y,
                       std::size_t max_points) {
  const std::size_t n = std::min(x.size(), y.size());
  Curve out;
  max_points = std::max<std::size_t>(max_points, 2);
  if (n <= max_points) {
    out.x.assign(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(n));
    out.y.assign(y.begin(), y.begin() + static_cast<std::ptrdiff_t>(n));
    return out;
  }
  const std::size_t buckets = max_points / 2;
  out.x.reserve(2 * buckets);
  out.y.reserve(2 * buckets);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t b = 0; b < buckets; ++b) {
    const std::size_t begin = b * n / buckets, end = (b + 1) * n / buckets;
    std::size_t lo = end, hi = end, first_bad = end;
    for (std::size_t i = begin; i < end; ++i) {
      if (!std::isfinite(y[i])) {
        if (first_bad == end) first_bad = i;
        continue;
      }
      if (lo == end || y[i] < y[lo]) lo = i;
      if (hi == end || y[i] > y[hi]) hi = i;
    }
    if (first_bad != end) {
      for (std::size_t i = begin; i < end; ++i) {
        if (std::isfinite(y[i])) {
          out.x.push_back(x[i]);
          out.y.push_back(y[i]);
          break;
        }
      }
      out.x.push_back(x[first_bad]);
      out.y.push_back(nan);
      continue;
    }
    const std::size_t a = std::min(lo, hi), c = std::max(lo, hi);
    out.x.push_back(x[a]);
    out.y.push_back(y[a]);
    if (c != a) {
      out.x.push_back(x[c]);
      out.y.push_back(y[c]);
    }
  }
  return out;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw InputError(path + ": cannot open (" + (fs::exists(path) ? "unreadable" : "missing") +
                     ")");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

nlohmann::json parse_metrics(const std::string& text, const std::string& path) {
  nlohmann::json m;
  try {
    m = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte is 1-based; the line is what an editor shows.
    const std::size_t upto = std::min<std::size_t>(e.byte > 0 ? e.byte - 1 : 0, text.size());
    const std::size_t line =
        1 + static_cast<std::size_t>(
                std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(upto), '\n'));
    std::string what = e.what();
    if (const auto close = what.find("] ");
        what.rfind("[json.exception", 0) == 0 && close != std::string::npos) {
      what = what.substr(close + 2);
    }
    throw InputError(at_line(path, line) + "malformed JSON: " + what);
  }
  if (!m.is_object())
    throw InputError(at_line(path, 1) + "expected a JSON object, got " + kind_name(m));
  check_metrics(m, path);
  return m;
}

nlohmann::json read_metrics(const std::string& path) {
  return parse_metrics(read_text(path), path);
}

std::map<std::string, std::string> parse_scenario(const std::string& text,
                                                  const std::string& path) {
  std::map<std::string, std::string> out;
  try {
    const toml::table table = toml::parse(text, path);
    flatten(table, "", out);
  } catch (const toml::parse_error& e) {
    throw InputError(at_line(path, e.source().begin.line) +
                     "malformed TOML: " + std::string(e.description()));
  }
  return out;
}

const std::vector<std::string>& required_columns() {
  // Columns of the table (record_fields.hpp), checked when compiled.
  using common::record_column;
  static constexpr const char* kRequired[] = {
      record_column("t_s"),       record_column("gamma_d_rad"), record_column("gamma_rad"),
      record_column("theta_rad"), record_column("q_radps"),     record_column("u_rad"),
      record_column("delta_rad")};
  static const std::vector<std::string> columns(std::begin(kRequired), std::end(kRequired));
  return columns;
}

Run load_run(const std::string& dir) {
  Run run;
  run.dir = dir;
  if (!fs::exists(dir)) throw InputError(dir + ": no such run folder");
  if (!fs::is_directory(dir)) throw InputError(dir + ": not a folder (expected a run folder)");
  const std::string base = dir + (dir.empty() || dir.back() == '/' ? "" : "/");
  const std::string csv = base + "timeseries.csv";
  if (!fs::exists(csv)) throw InputError(csv + ": missing (is " + dir + " a run folder?)");
  run.series = read_timeseries(csv, required_columns());
  if (!run.series.warning.empty()) run.warnings.push_back(run.series.warning);
  const std::string metrics = base + "metrics.json";
  if (fs::exists(metrics)) {
    run.metrics = read_metrics(metrics);
  } else {
    run.warnings.push_back(metrics + ": missing, the metrics table shows nothing for this run");
  }
  const std::string scenario = base + "scenario.toml";
  if (fs::exists(scenario)) {
    run.scenario_text = read_text(scenario);
    run.scenario = parse_scenario(run.scenario_text, scenario);
  } else {
    run.warnings.push_back(scenario + ": missing, no scenario keys for this run");
  }
  return run;
}

std::vector<std::string> make_labels(const std::vector<Run>& runs,
                                     const std::vector<std::string>& given) {
  if (!given.empty()) {
    if (given.size() != runs.size()) {
      throw InputError("--label given " + std::to_string(given.size()) + " time(s) for " +
                       std::to_string(runs.size()) + " run(s): give one per run, in order");
    }
    return given;
  }
  std::vector<std::string> labels;
  for (const Run& run : runs) {
    std::string name, law;
    if (run.metrics) {
      if (const auto* v = find_key(*run.metrics, "scenario"); v && v->is_string()) name = *v;
      if (const auto* v = find_key(*run.metrics, "law"); v && v->is_string()) law = *v;
    }
    if (name.empty() && run.scenario.count("name")) name = run.scenario.at("name");
    if (law.empty() && run.scenario.count("controller.law"))
      law = run.scenario.at("controller.law");
    if (name.empty()) name = folder_name(run.dir);
    labels.push_back(law.empty() ? name : name + " " + law);
  }
  const auto collide = [&](std::size_t i) {
    return std::count(labels.begin(), labels.end(), labels[i]) > 1;
  };
  std::vector<bool> again(labels.size());
  for (std::size_t i = 0; i < labels.size(); ++i) again[i] = collide(i);
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (again[i]) labels[i] += " (" + folder_name(runs[i].dir) + ")";
  }
  for (std::size_t i = 0; i < labels.size(); ++i) again[i] = collide(i);
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (again[i]) labels[i] += " #" + std::to_string(i + 1);
  }
  return labels;
}

const nlohmann::json* find_key(const nlohmann::json& object, const std::string& dotted) {
  const nlohmann::json* at = &object;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = dotted.find('.', start);
    const std::string part =
        dotted.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (!at->is_object()) return nullptr;
    const auto it = at->find(part);
    if (it == at->end()) return nullptr;
    at = &*it;
    if (dot == std::string::npos) return at;
    start = dot + 1;
  }
}

const std::vector<MetricRow>& metric_rows() {
  using K = MetricKind;
  static const std::vector<MetricRow> rows = {
      {"run", "scenario", "scenario", "-", K::kString},
      {"run", "law", "control law", "-", K::kString},
      {"run", "complete", "completed", "-", K::kBool},
      {"run", "end_reason", "end reason", "-", K::kString},
      {"run", "mode", "mode", "-", K::kString},
      {"run", "clock_mode", "clock mode", "-", K::kString},
      {"run", "transport", "transport", "-", K::kString},
      {"run", "steps", "steps", "-", K::kInteger},
      {"run", "dt_s", "step dt", "s", K::kNumber},
      {"run", "sim_time_s", "simulated time", "s", K::kNumber},
      {"run", "wall_time_s", "wall time", "s", K::kNumber},
      {"run", "real_time_factor", "real-time factor", "-", K::kNumber},
      {"run", "steps_per_s", "step rate", "steps/s", K::kNumber},
      {"run", "startup_s", "start-up (launcher to tick 0)", "s", K::kNumber},
      {"run", "overruns", "overruns", "-", K::kInteger},
      {"tracking", "eval_window_s", "evaluation window", "s", K::kWindow},
      {"tracking", "eval_steps", "steps in the window", "-", K::kInteger},
      {"tracking", "tracking_rms_deg", "tracking error RMS", "deg", K::kNumber},
      {"tracking", "tracking_max_deg", "tracking error max |e|", "deg", K::kNumber},
      {"effort", "u_rms_deg", "command RMS (control effort)", "deg", K::kNumber},
      {"effort", "u_max_abs_deg", "command max |u| (whole run)", "deg", K::kNumber},
      {"effort", "delta_max_abs_deg", "deflection max |δ| (whole run)", "deg", K::kNumber},
      {"effort", "delta_rate_max_degps", "deflection rate max |δ̇| (whole run)", "deg/s",
       K::kNumber},
      {"effort", "delta_total_variation_deg", "deflection total variation Σ|Δδ|", "deg",
       K::kNumber},
      {"actuator", "dead_band_fraction", "inside the dead band", "fraction", K::kNumber},
      {"actuator", "backlash_hold_fraction", "backlash crossing its play", "fraction", K::kNumber},
      {"actuator", "saturated_fraction", "at a deflection limit", "fraction", K::kNumber},
      {"actuator", "rate_limited_fraction", "at the rate limit", "fraction", K::kNumber},
      {"adaptive", "zeta_max", "Nussbaum argument ζ max", "-", K::kNumber},
      {"adaptive", "zeta_final", "ζ at the end", "-", K::kNumber},
      {"adaptive", "guard_steps", "guard steps in the window", "-", K::kInteger},
      {"adaptive", "guard_steps_total", "guard steps, whole run", "-", K::kInteger},
      {"realtime", "realtime.overruns.total", "real-time overruns", "-", K::kInteger},
      {"realtime", "realtime.tick_jitter_ns.p50", "tick jitter p50", "ns", K::kNumber},
      {"realtime", "realtime.tick_jitter_ns.p99", "tick jitter p99", "ns", K::kNumber},
      {"realtime", "realtime.tick_jitter_ns.max", "tick jitter max", "ns", K::kNumber},
      {"realtime", "realtime.state_to_delta_ns.p99", "state-to-δ latency p99", "ns", K::kNumber},
  };
  return rows;
}

}  // namespace hil::monitor::report
