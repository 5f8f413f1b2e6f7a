#include "hil/campaign/campaign.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include <toml++/toml.h>

#include "hil/campaign/bound.hpp"
#include "hil/common/enum_names.hpp"
#include "hil/recorder/run_record.hpp"

namespace hil::campaign {

using hil::common::ScenarioError;

namespace {

constexpr std::uint64_t kMaxRuns = 100000000;  // 1e8

std::string format_g17(double value) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  return buffer;
}

std::string format_short(double value) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.10g", value);
  return buffer;
}

int line_of(const toml::node& node) {
  return static_cast<int>(node.source().begin.line);
}

class Parser {
 public:
  Parser(std::string file, Campaign& campaign) : file_(std::move(file)), c_(campaign) {}

  void read(const toml::table& root) {
    for (const auto& [raw_key, node] : root) {
      const std::string key(raw_key.str());
      if (key != "campaign" && key != "dispersion" && key != "criterion") {
        fail(line_of(node), key,
             "unknown key (expected [campaign], [[dispersion]], [[criterion]])");
      }
    }
    const auto* campaign = root.get("campaign");
    if (campaign == nullptr) fail(0, "campaign", "missing [campaign] table");
    if (!campaign->is_table()) fail(line_of(*campaign), "campaign", "must be a table ([campaign])");
    read_campaign(*campaign->as_table());
    if (const auto* list = root.get("dispersion")) {
      for_each_table(*list, "dispersion", [&](const toml::table& t) { read_dispersion(t); });
    }
    if (const auto* list = root.get("criterion")) {
      for_each_table(*list, "criterion", [&](const toml::table& t) { read_criterion(t); });
    }
  }

 private:
  [[noreturn]] void fail(int line, const std::string& key, const std::string& message) const {
    throw ScenarioError(file_, line, key, message);
  }

  template <typename F>
  void for_each_table(const toml::node& node, const std::string& key, F&& f) {
    const auto* array = node.as_array();
    if (array == nullptr || !array->is_array_of_tables()) {
      fail(line_of(node), key, "must be a list of tables ([[" + key + "]])");
    }
    for (const auto& element : *array) f(*element.as_table());
  }

  static void check_keys(const toml::table& table, const std::string& prefix,
                         const std::set<std::string>& allowed, const Parser& self,
                         const std::string& context) {
    for (const auto& [raw_key, node] : table) {
      const std::string key(raw_key.str());
      if (allowed.count(key) == 0u) {
        self.fail(line_of(node), prefix + "." + key, "unknown key" + context);
      }
    }
  }

  double number(const toml::table& table, const std::string& prefix, const std::string& name,
                int table_line) const {
    const auto* node = table.get(name);
    if (node == nullptr) fail(table_line, prefix + "." + name, "missing");
    if (const auto* f = node->as_floating_point()) {
      if (!std::isfinite(f->get())) fail(line_of(*node), prefix + "." + name, "must be finite");
      return f->get();
    }
    if (const auto* i = node->as_integer()) return static_cast<double>(i->get());
    fail(line_of(*node), prefix + "." + name, "wrong type: expected a number");
  }

  std::string text(const toml::table& table, const std::string& prefix, const std::string& name,
                   int table_line) const {
    const auto* node = table.get(name);
    if (node == nullptr) fail(table_line, prefix + "." + name, "missing");
    if (!node->is_string())
      fail(line_of(*node), prefix + "." + name, "wrong type: expected a string");
    return node->as_string()->get();
  }

  void read_campaign(const toml::table& t) {
    const int line = line_of(t);
    check_keys(t, "campaign", {"base", "runs", "target", "seed", "name", "description"}, *this, "");
    for (const char* name : {"name", "description"}) {
      if (const auto* node = t.get(name); node != nullptr && !node->is_string()) {
        fail(line_of(*node), std::string("campaign.") + name, "wrong type: expected a string");
      }
    }
    // The base scenario, relative to this file.
    const std::string base = text(t, "campaign", "base", line);
    const int base_line = line_of(*t.get("base"));
    const std::filesystem::path dir = std::filesystem::path(file_).parent_path();
    c_.base_path = (dir / base).lexically_normal().string();
    try {
      c_.base = hil::common::load_scenario(c_.base_path);
    } catch (const ScenarioError& e) {
      fail(base_line, "campaign.base", std::string("the base scenario does not load: ") + e.what());
    }
    // The seed.
    const auto* seed = t.get("seed");
    if (seed == nullptr) fail(line, "campaign.seed", "missing");
    if (!seed->is_integer() || seed->as_integer()->get() < 0) {
      fail(line_of(*seed), "campaign.seed", "expected an integer >= 0");
    }
    c_.seed = static_cast<std::uint64_t>(seed->as_integer()->get());
    // runs, or the target they must show.
    const auto* runs = t.get("runs");
    const auto* target = t.get("target");
    if (runs != nullptr && target != nullptr) {
      fail(line_of(*target), "campaign.target", "give runs or target, not both");
    }
    if (runs == nullptr && target == nullptr) {
      fail(line, "campaign.runs", "missing (give runs = N or target = { ... })");
    }
    if (runs != nullptr) {
      if (!runs->is_integer() || runs->as_integer()->get() < 1 ||
          runs->as_integer()->get() > static_cast<std::int64_t>(kMaxRuns)) {
        fail(line_of(*runs), "campaign.runs", "expected an integer in [1, 1e8]");
      }
      c_.runs = static_cast<std::uint64_t>(runs->as_integer()->get());
    } else {
      const auto* table = target->as_table();
      if (table == nullptr) {
        fail(line_of(*target), "campaign.target",
             "expected a table { pass_probability = p, confidence = C }");
      }
      check_keys(*table, "campaign.target", {"pass_probability", "confidence"}, *this, "");
      Target goal;
      goal.pass_probability =
          number(*table, "campaign.target", "pass_probability", line_of(*target));
      goal.confidence = number(*table, "campaign.target", "confidence", line_of(*target));
      if (!(goal.pass_probability > 0 && goal.pass_probability < 1)) {
        fail(line_of(*table->get("pass_probability")), "campaign.target.pass_probability",
             "must be in (0, 1)");
      }
      if (!(goal.confidence > 0 && goal.confidence < 1)) {
        fail(line_of(*table->get("confidence")), "campaign.target.confidence", "must be in (0, 1)");
      }
      c_.target = goal;
      c_.runs = zero_failure_runs(goal.pass_probability, goal.confidence);
      if (c_.runs > kMaxRuns) {
        fail(line_of(*table->get("pass_probability")), "campaign.target.pass_probability",
             "needs " + std::to_string(c_.runs) + " runs, more than " + std::to_string(kMaxRuns));
      }
    }
  }

  // The base scenario's value of a numeric key, from its canonical text (every key explicit).
  double base_value(const std::string& key, int line) {
    if (!canonical_)
      canonical_ = toml::parse(hil::common::to_toml(c_.base), std::string("canonical"));
    // toml++'s paths read "a.b[0].c" as the dotted keys and array indices they are.
    const toml::node* node = canonical_->at_path(key).node();
    if (node != nullptr) {
      if (const auto* f = node->as_floating_point()) return f->get();
      if (const auto* i = node->as_integer()) return static_cast<double>(i->get());
    }
    fail(line, "dispersion.kind",
         "relative: the base scenario's value of '" + key + "' is not known");
  }

  void check_end(const Dispersion& d, double value, const std::string& parameter) {
    const double v = d.integer ? std::round(value) : value;
    const std::string assignment =
        d.key + "=" + (d.integer ? std::to_string(static_cast<long long>(v)) : format_g17(v));
    try {
      (void)hil::common::load_scenario(c_.base_path, {assignment});
    } catch (const ScenarioError& e) {
      fail(d.line, "dispersion." + parameter,
           "the dispersion of '" + d.key + "' reaches " + format_g17(v) +
               ", which the scenario loader rejects: " + e.what());
    }
  }

  void read_dispersion(const toml::table& t) {
    const int line = line_of(t);
    Dispersion d;
    d.line = line;
    const std::string key = text(t, "dispersion", "key", line);
    const std::string kind = text(t, "dispersion", "kind", line);
    const int key_line = line_of(*t.get("key"));
    // The key must be a numeric parameter of the scenario loader.
    // A component of a list of tables (disturbance.d_w[0].amplitude) is the parameter
    // disturbance.d_w[].amplitude of the table.
    const std::string generic = std::regex_replace(key, std::regex("\\[[0-9]+\\]"), "[]");
    const auto table = hil::common::parameter_table();
    const auto row =
        std::find_if(table.begin(), table.end(),
                     [&](const hil::common::ParameterInfo& p) { return p.key == generic; });
    if (generic != key && generic.find("[].") == std::string::npos) {
      fail(key_line, "dispersion.key", "'" + key + "': expected LIST[N].KEY");
    }
    if (row == table.end()) {
      fail(key_line, "dispersion.key",
           "'" + key + "' is not a scenario key (hil-sim --list-params lists them)");
    }
    if (row->type != "real" && row->type != "integer") {
      fail(key_line, "dispersion.key",
           "'" + key + "' is a " + row->type + " parameter; only real and integer keys disperse");
    }
    if (!seen_keys_.insert(key).second) {
      fail(key_line, "dispersion.key", "'" + key + "' is dispersed twice");
    }
    d.key = key;
    d.integer = row->type == "integer";
    std::set<std::string> allowed = {"key", "kind"};
    Distribution& dist = d.distribution;
    const std::string context = " of a " + kind + " dispersion";
    if (kind == "uniform") {
      dist.kind = DistributionKind::kUniform;
      allowed.insert({"min", "max"});
    } else if (kind == "normal") {
      dist.kind = DistributionKind::kNormal;
      allowed.insert({"mean", "sd"});
    } else if (kind == "truncated_normal") {
      dist.kind = DistributionKind::kTruncatedNormal;
      allowed.insert({"mean", "sd", "min", "max"});
    } else if (kind == "relative") {
      dist.kind = DistributionKind::kRelative;
      allowed.insert("fraction");
    } else {
      fail(line_of(*t.get("kind")), "dispersion.kind",
           "unknown kind '" + kind + "' (uniform, normal, truncated_normal, relative)");
    }
    check_keys(t, "dispersion", allowed, *this, context);
    auto line_at = [&](const char* name) { return line_of(*t.get(name)); };
    if (allowed.count("min") != 0u) {
      dist.min = number(t, "dispersion", "min", line);
      dist.max = number(t, "dispersion", "max", line);
      if (!(dist.min < dist.max)) fail(line_at("max"), "dispersion.max", "must be > min");
    }
    if (allowed.count("sd") != 0u) {
      dist.mean = number(t, "dispersion", "mean", line);
      dist.sd = number(t, "dispersion", "sd", line);
      if (!(dist.sd > 0)) fail(line_at("sd"), "dispersion.sd", "must be > 0");
    }
    if (dist.kind == DistributionKind::kTruncatedNormal) {
      const double lo = (dist.min - dist.mean) / dist.sd;
      const double hi = (dist.max - dist.mean) / dist.sd;
      const double mass =
          lo > 0 ? normal_cdf(-lo) - normal_cdf(-hi) : normal_cdf(hi) - normal_cdf(lo);
      if (!(mass > 1e-300)) {
        fail(line_at("min"), "dispersion.min",
             "[min, max] holds no probability mass of N(mean, sd)");
      }
    }
    if (dist.kind == DistributionKind::kRelative) {
      dist.fraction = number(t, "dispersion", "fraction", line);
      if (!(dist.fraction > 0)) fail(line_at("fraction"), "dispersion.fraction", "must be > 0");
      dist.base = base_value(key, line);
      if (dist.base == 0) {
        fail(line_at("fraction"), "dispersion.fraction",
             "'" + key + "' is 0 in the base scenario: a relative range around 0 is empty");
      }
    }
    // The ends of a bounded dispersion must be valid values of the key.
    switch (dist.kind) {
      case DistributionKind::kUniform:
      case DistributionKind::kTruncatedNormal:
        check_end(d, dist.min, "min");
        check_end(d, dist.max, "max");
        break;
      case DistributionKind::kRelative:
        check_end(d, dist.base * (1 - dist.fraction), "fraction");
        check_end(d, dist.base * (1 + dist.fraction), "fraction");
        break;
      case DistributionKind::kNormal:
        // Unbounded: each case's draw is checked when the case is made (hil-campaign --check
        // draws them all); the mean is checked here, so a key the base does not have (a missing
        // disturbance component) is reported at load like for the bounded kinds.
        check_end(d, dist.mean, "mean");
        break;
    }
    c_.dispersions.push_back(d);
  }

  void read_criterion(const toml::table& t) {
    const int line = line_of(t);
    check_keys(t, "criterion", {"metric", "op", "value"}, *this, "");
    Criterion c;
    c.line = line;
    c.metric = text(t, "criterion", "metric", line);
    if (metrics_.empty()) metrics_ = metric_keys();
    if (std::find(metrics_.begin(), metrics_.end(), c.metric) == metrics_.end()) {
      fail(line_of(*t.get("metric")), "criterion.metric",
           "'" + c.metric + "' is not a key of metrics.json");
    }
    const std::string op = text(t, "criterion", "op", line);
    const int op_line = line_of(*t.get("op"));
    static const std::pair<const char*, Op> kOps[] = {{"<=", Op::kLessEqual},
                                                      {"<", Op::kLess},
                                                      {">=", Op::kGreaterEqual},
                                                      {">", Op::kGreater},
                                                      {"==", Op::kEqual}};
    bool known = false;
    for (const auto& [name, value] : kOps) {
      if (op == name) {
        c.op = value;
        known = true;
      }
    }
    if (!known) fail(op_line, "criterion.op", "unknown op '" + op + "' (<=, <, >=, >, ==)");
    const auto* value = t.get("value");
    if (value == nullptr) fail(line, "criterion.value", "missing");
    if (value->is_string()) {
      c.type = Criterion::Type::kString;
      c.text = value->as_string()->get();
    } else if (value->is_boolean()) {
      c.type = Criterion::Type::kBool;
      c.boolean = value->as_boolean()->get();
    } else {
      c.number = number(t, "criterion", "value", line);
    }
    if (c.type != Criterion::Type::kNumber && c.op != Op::kEqual) {
      fail(op_line, "criterion.op", "a string or boolean value takes only ==");
    }
    // The value's type must be the metric's, or no case could ever pass.
    const auto& sample = metrics_template()[c.metric];
    const bool is_number = sample.is_number() || sample.is_null();  // null: a number not yet known
    const bool matches = (c.type == Criterion::Type::kNumber && is_number) ||
                         (c.type == Criterion::Type::kString && sample.is_string()) ||
                         (c.type == Criterion::Type::kBool && sample.is_boolean());
    if (!matches) {
      fail(line_of(*value), "criterion.value",
           "'" + c.metric + "' is " +
               (sample.is_boolean()  ? "a boolean"
                : sample.is_string() ? "a string"
                                     : "a number") +
               " in metrics.json; this value is " +
               (c.type == Criterion::Type::kBool     ? "a boolean"
                : c.type == Criterion::Type::kString ? "a string"
                                                     : "a number"));
    }
    c_.criteria.push_back(c);
  }

  std::string file_;
  Campaign& c_;
  std::optional<toml::table> canonical_;
  std::set<std::string> seen_keys_;
  std::vector<std::string> metrics_;
};

}  // namespace

const char* op_name(Op op) {
  static constexpr common::EnumName<Op> kNames[] = {{Op::kLessEqual, "<="},
                                                    {Op::kLess, "<"},
                                                    {Op::kGreaterEqual, ">="},
                                                    {Op::kGreater, ">"},
                                                    {Op::kEqual, "=="}};
  return common::name_of(op, kNames, "?");
}

std::string Criterion::describe() const {
  std::string value;
  switch (type) {
    case Type::kNumber:
      value = format_short(number);
      break;
    case Type::kString:
      value = "\"" + text + "\"";
      break;
    case Type::kBool:
      value = boolean ? "true" : "false";
      break;
  }
  return metric + " " + op_name(op) + " " + value;
}

Campaign parse_campaign(const std::string& toml_text, const std::string& source_name) {
  toml::table root;
  try {
    root = toml::parse(toml_text, source_name);
  } catch (const toml::parse_error& e) {
    throw ScenarioError(source_name, static_cast<int>(e.source().begin.line), "",
                        "malformed TOML: " + std::string(e.description()));
  }
  Campaign campaign;
  campaign.file = source_name;
  Parser(source_name, campaign).read(root);
  return campaign;
}

Campaign load_campaign(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ScenarioError(path, 0, "", "cannot open the campaign file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_campaign(text.str(), path);
}

std::vector<double> case_values(const Campaign& campaign, std::uint64_t case_index) {
  std::vector<double> values;
  values.reserve(campaign.dispersions.size());
  for (std::size_t j = 0; j < campaign.dispersions.size(); ++j) {
    auto generator = case_generator(campaign.seed, case_index, j);
    const Dispersion& d = campaign.dispersions[j];
    const double v = sample(d.distribution, generator);
    values.push_back(d.integer ? std::round(v) : v);
  }
  return values;
}

std::vector<std::string> case_overrides(const Campaign& campaign, std::uint64_t case_index) {
  const auto values = case_values(campaign, case_index);
  std::vector<std::string> out;
  out.reserve(values.size());
  for (std::size_t j = 0; j < values.size(); ++j) {
    const Dispersion& d = campaign.dispersions[j];
    out.push_back(
        d.key + "=" +
        (d.integer ? std::to_string(static_cast<long long>(values[j])) : format_g17(values[j])));
  }
  return out;
}

hil::common::Scenario case_scenario(const Campaign& campaign, std::uint64_t case_index) {
  const auto overrides = case_overrides(campaign, case_index);
  try {
    return hil::common::load_scenario(campaign.base_path, overrides);
  } catch (const ScenarioError& e) {
    const std::string prefix = "case " + std::to_string(case_index) + ": ";
    for (std::size_t j = 0; j < campaign.dispersions.size(); ++j) {
      if (campaign.dispersions[j].key == e.key()) {
        throw ScenarioError(campaign.file, campaign.dispersions[j].line, e.key(),
                            prefix + "drawn value " + overrides[j].substr(e.key().size() + 1) +
                                " is rejected by the scenario loader: " + e.what());
      }
    }
    std::string all;
    for (const auto& o : overrides) all += (all.empty() ? "" : ", ") + o;
    throw ScenarioError(
        campaign.file, 0, e.key(),
        prefix + "the drawn values (" + all + ") are rejected by the scenario loader: " + e.what());
  }
}

const nlohmann::json& metrics_template() {
  static const nlohmann::json kTemplate =
      hil::common::MetricsAccumulator(hil::common::Scenario{}).finish(0, false, "");
  return kTemplate;
}

std::vector<std::string> metric_keys() {
  std::vector<std::string> keys;
  for (const auto& item : metrics_template().items()) keys.push_back(item.key());
  return keys;
}

Verdict evaluate(const std::vector<Criterion>& criteria, const nlohmann::json& metrics) {
  Verdict verdict;
  for (std::size_t i = 0; i < criteria.size(); ++i) {
    const Criterion& c = criteria[i];
    std::string reason;
    const auto it = metrics.is_object() ? metrics.find(c.metric) : metrics.end();
    if (!metrics.is_object() || it == metrics.end()) {
      reason = "missing";
    } else if (it->is_null()) {
      reason = "null";
    } else if (c.type == Criterion::Type::kNumber) {
      if (!it->is_number()) {
        reason = "not a number: " + it->dump();
      } else {
        const double v = it->get<double>();
        bool ok = false;
        switch (c.op) {
          case Op::kLessEqual:
            ok = v <= c.number;
            break;
          case Op::kLess:
            ok = v < c.number;
            break;
          case Op::kGreaterEqual:
            ok = v >= c.number;
            break;
          case Op::kGreater:
            ok = v > c.number;
            break;
          case Op::kEqual:
            ok = v == c.number;
            break;
        }
        if (!ok) reason = format_short(v);
      }
    } else if (c.type == Criterion::Type::kString) {
      if (!it->is_string() || it->get<std::string>() != c.text) reason = it->dump();
    } else {
      if (!it->is_boolean() || it->get<bool>() != c.boolean) reason = it->dump();
    }
    if (!reason.empty()) {
      verdict.pass = false;
      verdict.failed.push_back(i);
      verdict.reasons.push_back(c.describe() + ": " + reason);
    }
  }
  return verdict;
}

}  // namespace hil::campaign
