#include "hil/campaign/results.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numeric>
#include <set>
#include <stdexcept>

#include "hil/campaign/bound.hpp"
#include "hil/recorder/run_record.hpp"

namespace hil::campaign {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDefaultConfidence = 0.90;
constexpr std::size_t kWorstCount = 5;

std::string format_g17(double value) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  return buffer;
}

std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string quoted = "\"";
  for (const char c : text) {
    if (c == '"') quoted += '"';
    quoted += c;
  }
  return quoted + "\"";
}

std::string csv_value(const nlohmann::json& metrics, const std::string& key) {
  if (!metrics.is_object() || !metrics.contains(key)) return "";
  const auto& v = metrics[key];
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number_unsigned()) return std::to_string(v.get<std::uint64_t>());
  if (v.is_number_integer()) return std::to_string(v.get<std::int64_t>());
  if (v.is_number()) return format_g17(v.get<double>());
  if (v.is_string()) return csv_field(v.get<std::string>());
  return "";
}

// The metric as a number: NaN if missing, null or not a number.
double number_of(const nlohmann::json& metrics, const std::string& key) {
  if (!metrics.is_object() || !metrics.contains(key)) return kNaN;
  const auto& v = metrics[key];
  return v.is_number() ? v.get<double>() : kNaN;
}

std::vector<double> ranks(const std::vector<double>& v) {
  std::vector<std::size_t> order(v.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return v[a] < v[b]; });
  std::vector<double> r(v.size());
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i;
    while (j + 1 < order.size() && v[order[j + 1]] == v[order[i]]) ++j;
    const double mean_rank = 0.5 * static_cast<double>(i + j) + 1.0;  // ties: their mean rank
    for (std::size_t k = i; k <= j; ++k) r[order[k]] = mean_rank;
    i = j + 1;
  }
  return r;
}

nlohmann::json finite_or_null(double value) {
  return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(nullptr);
}

// How bad a value is for a criterion: larger is worse.
double badness(const Criterion& c, double value) {
  switch (c.op) {
    case Op::kLessEqual:
    case Op::kLess:
      return value;
    case Op::kGreaterEqual:
    case Op::kGreater:
      return -value;
    case Op::kEqual:
      return std::fabs(value - c.number);
  }
  return value;
}

}  // namespace

std::vector<std::string> result_metric_keys() {
  std::vector<std::string> keys;
  for (const auto& item : metrics_template().items()) {
    if (item.key() == "wall_time_s" || item.key() == "real_time_factor") continue;
    if (item.value().is_array() || item.value().is_object()) continue;
    keys.push_back(item.key());
  }
  return keys;
}

std::string case_folder(std::uint64_t index) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "cases/%06llu", static_cast<unsigned long long>(index));
  return buffer;
}

CaseResult make_case_result(const Campaign& campaign, std::uint64_t index,
                            std::optional<nlohmann::json> metrics, std::string error) {
  CaseResult r;
  r.index = index;
  r.values = case_values(campaign, index);
  r.error = std::move(error);
  if (!r.error.empty()) {
    r.verdict.pass = false;
    r.verdict.reasons.push_back("error: " + r.error);
  } else if (!metrics) {
    r.verdict.pass = false;
    r.verdict.reasons.push_back("not finished");
  } else {
    r.finished = true;
    r.metrics = std::move(*metrics);
    r.verdict = evaluate(campaign.criteria, r.metrics);
  }
  return r;
}

std::string cases_csv(const Campaign& campaign, const std::vector<CaseResult>& cases) {
  const auto keys = result_metric_keys();
  std::string out = "case,pass,failed";
  for (const auto& d : campaign.dispersions) out += "," + csv_field(d.key);
  for (const auto& k : keys) out += "," + k;
  out += "\n";
  for (const auto& c : cases) {
    std::string failed;
    for (const auto& reason : c.verdict.reasons) failed += (failed.empty() ? "" : "; ") + reason;
    out += std::to_string(c.index) + "," + (c.verdict.pass ? "true" : "false") + "," +
           csv_field(failed);
    for (const double v : c.values) out += "," + format_g17(v);
    for (const auto& k : keys) out += "," + csv_value(c.metrics, k);
    out += "\n";
  }
  return out;
}

double percentile(std::vector<double> values, double q) {
  values.erase(
      std::remove_if(values.begin(), values.end(), [](double v) { return !std::isfinite(v); }),
      values.end());
  if (values.empty()) return kNaN;
  std::sort(values.begin(), values.end());
  const double position = std::clamp(q, 0.0, 1.0) * static_cast<double>(values.size() - 1);
  const auto below = static_cast<std::size_t>(std::floor(position));
  const std::size_t above = std::min(below + 1, values.size() - 1);
  const double fraction = position - static_cast<double>(below);
  return values[below] + fraction * (values[above] - values[below]);
}

double spearman(const std::vector<double>& x, const std::vector<double>& y) {
  std::vector<double> a, b;
  for (std::size_t i = 0; i < std::min(x.size(), y.size()); ++i) {
    if (std::isfinite(x[i]) && std::isfinite(y[i])) {
      a.push_back(x[i]);
      b.push_back(y[i]);
    }
  }
  if (a.size() < 3) return kNaN;
  const auto ra = ranks(a), rb = ranks(b);
  const double n = static_cast<double>(ra.size());
  const double mean = (n + 1) / 2;
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < ra.size(); ++i) {
    sab += (ra[i] - mean) * (rb[i] - mean);
    saa += (ra[i] - mean) * (ra[i] - mean);
    sbb += (rb[i] - mean) * (rb[i] - mean);
  }
  if (saa == 0 || sbb == 0) return kNaN;
  return sab / std::sqrt(saa * sbb);
}

namespace {

// Per criterion: how many cases failed it; per numeric criterion, the kWorstCount worst cases.
void criteria_summary(const Campaign& campaign, const std::vector<CaseResult>& cases,
                      nlohmann::json& s) {
  nlohmann::json criteria = nlohmann::json::array();
  nlohmann::json worst = nlohmann::json::array();
  for (std::size_t i = 0; i < campaign.criteria.size(); ++i) {
    const Criterion& c = campaign.criteria[i];
    std::uint64_t failed = 0;
    for (const auto& r : cases) {
      failed += std::count(r.verdict.failed.begin(), r.verdict.failed.end(), i) > 0 ? 1 : 0;
    }
    criteria.push_back({{"criterion", c.describe()}, {"failures", failed}});
    if (c.type != Criterion::Type::kNumber) continue;
    std::vector<std::pair<double, const CaseResult*>> ranked;
    for (const auto& r : cases) {
      const double v = number_of(r.metrics, c.metric);
      if (r.finished && std::isfinite(v)) ranked.emplace_back(badness(c, v), &r);
    }
    std::stable_sort(ranked.begin(), ranked.end(),
                     [](const auto& a, const auto& b) { return a.first > b.first; });
    nlohmann::json list = nlohmann::json::array();
    for (std::size_t k = 0; k < std::min(kWorstCount, ranked.size()); ++k) {
      list.push_back({{"case", ranked[k].second->index},
                      {"value", number_of(ranked[k].second->metrics, c.metric)}});
    }
    worst.push_back({{"criterion", c.describe()}, {"cases", list}});
  }
  s["criteria"] = criteria;
  s["worst_cases"] = worst;
}

// Every result metric some finished case has: its percentiles and mean over the finished cases.
nlohmann::json metric_percentiles(const std::vector<CaseResult>& cases) {
  nlohmann::json percentiles = nlohmann::json::object();
  for (const auto& key : result_metric_keys()) {
    std::vector<double> v;
    for (const auto& r : cases) {
      if (r.finished) v.push_back(number_of(r.metrics, key));
    }
    if (std::none_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); })) continue;
    double sum = 0;
    std::size_t n = 0;
    for (const double x : v) {
      if (std::isfinite(x)) {
        sum += x;
        ++n;
      }
    }
    percentiles[key] = {{"min", percentile(v, 0)},
                        {"p5", percentile(v, 0.05)},
                        {"p50", percentile(v, 0.5)},
                        {"p95", percentile(v, 0.95)},
                        {"p99", percentile(v, 0.99)},
                        {"max", percentile(v, 1)},
                        {"mean", sum / static_cast<double>(n)}};
  }
  return percentiles;
}

// Per metric of a numeric criterion: the dispersed keys by the strength of their rank
// correlation (Spearman) with it, strongest first.
nlohmann::json dispersion_influence(const Campaign& campaign,
                                    const std::vector<CaseResult>& cases) {
  nlohmann::json influence = nlohmann::json::object();
  std::set<std::string> seen;
  for (const auto& c : campaign.criteria) {
    if (c.type != Criterion::Type::kNumber || !seen.insert(c.metric).second) continue;
    std::vector<double> y;
    for (const auto& r : cases) y.push_back(r.finished ? number_of(r.metrics, c.metric) : kNaN);
    std::vector<std::pair<double, std::string>> rows;
    for (std::size_t j = 0; j < campaign.dispersions.size(); ++j) {
      std::vector<double> x;
      for (const auto& r : cases) x.push_back(r.values[j]);
      rows.emplace_back(spearman(x, y), campaign.dispersions[j].key);
    }
    std::stable_sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) {
      const double fa = std::isfinite(a.first) ? std::fabs(a.first) : -1;
      const double fb = std::isfinite(b.first) ? std::fabs(b.first) : -1;
      return fa > fb;
    });
    nlohmann::json list = nlohmann::json::array();
    for (const auto& [rho, key] : rows)
      list.push_back({{"key", key}, {"spearman", finite_or_null(rho)}});
    influence[c.metric] = list;
  }
  return influence;
}

}  // namespace

nlohmann::json summarize(const Campaign& campaign, const std::vector<CaseResult>& cases) {
  std::uint64_t finished = 0, passes = 0, errors = 0;
  for (const auto& c : cases) {
    finished += c.finished ? 1 : 0;
    passes += c.verdict.pass ? 1 : 0;
    errors += c.error.empty() ? 0 : 1;
  }
  const std::uint64_t runs = cases.size();
  const std::uint64_t failures = runs - passes;
  const double confidence = campaign.target ? campaign.target->confidence : kDefaultConfidence;
  nlohmann::json s;
  s["campaign"] = campaign.file;
  s["base"] = campaign.base.name;
  s["law"] = campaign.base.law;
  s["seed"] = campaign.seed;
  s["runs"] = runs;
  s["finished"] = finished;
  s["errors"] = errors;
  s["passes"] = passes;
  s["failures"] = failures;
  s["complete"] = finished == runs;
  s["pass_rate"] = runs > 0 ? static_cast<double>(passes) / static_cast<double>(runs) : 0.0;
  s["confidence"] = confidence;
  s["pass_probability_lower_bound"] =
      runs > 0 ? pass_probability_lower_bound(runs, failures, confidence) : 0.0;
  if (campaign.target) {
    s["target"] = {{"pass_probability", campaign.target->pass_probability},
                   {"confidence", campaign.target->confidence},
                   {"met", finished == runs && s["pass_probability_lower_bound"].get<double>() >=
                                                   campaign.target->pass_probability}};
  } else {
    s["target"] = nullptr;
  }
  criteria_summary(campaign, cases, s);
  nlohmann::json failed_cases = nlohmann::json::array();
  for (const auto& r : cases) {
    if (!r.verdict.pass)
      failed_cases.push_back({{"case", r.index}, {"reasons", r.verdict.reasons}});
  }
  s["failed_cases"] = failed_cases;
  s["percentiles"] = metric_percentiles(cases);
  s["influence"] = dispersion_influence(campaign, cases);
  return s;
}

std::vector<double> CasesTable::numbers(const std::string& column) const {
  const auto it = std::find(header.begin(), header.end(), column);
  if (it == header.end()) return {};
  const auto j = static_cast<std::size_t>(it - header.begin());
  std::vector<double> out;
  for (const auto& row : rows) {
    double v = NAN;
    if (j < row.size() && !row[j].empty()) {
      char* end = nullptr;
      const double parsed = std::strtod(row[j].c_str(), &end);
      if (end != nullptr && *end == '\0') v = parsed;
    }
    out.push_back(v);
  }
  return out;
}

CasesTable parse_cases_csv(const std::string& text, const std::string& source) {
  CasesTable table;
  std::vector<std::string> row;
  std::string field;
  bool quoted = false, any = false;
  int line = 1;
  auto end_row = [&] {
    row.push_back(field);
    field.clear();
    if (table.header.empty()) {
      table.header = row;
    } else {
      if (row.size() != table.header.size()) {
        throw std::runtime_error(source + ":" + std::to_string(line) + ": " +
                                 std::to_string(row.size()) + " fields, the header has " +
                                 std::to_string(table.header.size()));
      }
      table.rows.push_back(row);
    }
    row.clear();
    any = false;
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        if (c == '\n') ++line;
        field += c;
      }
      continue;
    }
    any = true;
    if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      row.push_back(field);
      field.clear();
    } else if (c == '\n') {
      end_row();
      ++line;
    } else if (c != '\r') {
      field += c;
    }
  }
  if (quoted) throw std::runtime_error(source + ":" + std::to_string(line) + ": unclosed quote");
  if (any || !field.empty() || !row.empty()) end_row();
  if (table.header.empty()) throw std::runtime_error(source + ": empty (no header)");
  return table;
}

void check_summary(const nlohmann::json& summary, const std::string& source) {
  auto fail = [&](const std::string& key, const std::string& what) {
    throw std::runtime_error(source + ": key '" + key + "': " + what);
  };
  if (!summary.is_object()) fail("", "not a JSON object");
  for (const char* key : {"runs", "passes"}) {
    if (!summary.contains(key) || !summary[key].is_number_unsigned()) fail(key, "expected a count");
  }
  for (const char* key : {"pass_rate", "pass_probability_lower_bound", "confidence"}) {
    if (!summary.contains(key) || !summary[key].is_number()) fail(key, "expected a number");
  }
  for (const char* key : {"base", "law"}) {
    if (!summary.contains(key) || !summary[key].is_string()) fail(key, "expected a string");
  }
  if (!summary.contains("worst_cases") || !summary["worst_cases"].is_array()) {
    fail("worst_cases", "expected a list");
  }
  for (const auto& w : summary["worst_cases"]) {
    if (!w.is_object() || !w.contains("criterion") || !w["criterion"].is_string()) {
      fail("worst_cases", "expected entries with a string 'criterion'");
    }
  }
}

}  // namespace hil::campaign
