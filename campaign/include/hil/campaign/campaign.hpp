// Campaign files (docs/campaigns.md): a base scenario, the number of runs (or the target pass
// probability and confidence they must show), a seed, dispersions of scenario keys and pass
// criteria on metrics.json keys.
//
//   [campaign]
//   base = "../example9-deadzone-realistic.toml"   # relative to the campaign file
//   runs = 852                # or: target = { pass_probability = 0.9973, confidence = 0.90 }
//   seed = 1
//
//   [[dispersion]]
//   key = "aircraft.scale.cm_delta"   # any real or integer key (hil-sim --list-params), or a
//                                     # component of a list: "disturbance.d_w[0].amplitude"
//   kind = "relative"                 # uniform | normal | truncated_normal | relative
//   fraction = 0.2                    # relative: fraction; uniform: min, max;
//                                     # normal: mean, sd; truncated_normal: all four
//   [[criterion]]
//   metric = "tracking_rms_deg"                    # a key of metrics.json
//   op = "<="                                      # <=, <, >=, >, ==
//   value = 0.8                                    # a number, or a string / boolean with ==
//
// Every problem raises hil::common::ScenarioError ("FILE:LINE: key 'KEY': MESSAGE"), the scenario
// loader's error, so executables handle both the same way (exit status 2).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hil/campaign/distribution.hpp"
#include "hil/scenario/scenario.hpp"

namespace hil::campaign {

using CampaignError = hil::common::ScenarioError;

struct Dispersion {
  std::string key;       // scenario key, e.g. "actuator.lag.time_constant_s"
  bool integer = false;  // an integer key: the draw is rounded to the nearest integer
  Distribution distribution;
  int line = 0;  // of its [[dispersion]] table in the campaign file
};

enum class Op { kLessEqual, kLess, kGreaterEqual, kGreater, kEqual };
const char* op_name(Op op);

struct Criterion {
  std::string metric;
  Op op = Op::kLessEqual;
  enum class Type { kNumber, kString, kBool } type = Type::kNumber;
  double number = 0;
  std::string text;
  bool boolean = false;
  int line = 0;
  std::string describe() const;  // e.g. "tracking_rms_deg <= 0.8"
};

struct Target {
  double pass_probability = 0;
  double confidence = 0;
};

struct Campaign {
  std::string file;       // the campaign file
  std::string base_path;  // the base scenario, resolved against the campaign file's folder
  hil::common::Scenario base;
  std::uint64_t runs = 0;
  std::optional<Target> target;  // set: runs = zero_failure_runs(target)
  std::uint64_t seed = 0;
  std::vector<Dispersion> dispersions;
  std::vector<Criterion> criteria;
};

// Loads and checks a campaign file, and its base scenario. Checks: known keys only; runs xor
// target; seed given; each dispersion's key is a real or integer scenario parameter, its kind
// known, its parameters present, numeric and consistent (min < max, sd > 0, fraction > 0, a
// relative dispersion of a key whose base value is nonzero); the ends of a bounded dispersion
// (uniform, truncated normal, relative) are accepted by the scenario loader; each criterion's
// metric is a key of metrics.json, its op in the list, a string or boolean value only with ==.
Campaign load_campaign(const std::string& path);
// The same from text; `source_name` is the file name the errors give and `base` is relative to.
Campaign parse_campaign(const std::string& toml_text, const std::string& source_name);

// The drawn values of case `case_index`, one per dispersion, in file order.
std::vector<double> case_values(const Campaign& campaign, std::uint64_t case_index);
// The same as "KEY=VALUE" assignments for load_scenario (values with %.17g: they round-trip).
std::vector<std::string> case_overrides(const Campaign& campaign, std::uint64_t case_index);
// The scenario of case `case_index`: load_scenario(base_path, case_overrides(...)). A drawn value
// the scenario loader rejects raises CampaignError at the dispersion's line and key, naming the
// case, the value and the loader's reason.
hil::common::Scenario case_scenario(const Campaign& campaign, std::uint64_t case_index);

// What a metrics.json holds: common::MetricsAccumulator::finish of an empty run (every key, each of
// its type; numbers not yet known are null).
const nlohmann::json& metrics_template();
// Its keys.
std::vector<std::string> metric_keys();

struct Verdict {
  bool pass = true;
  std::vector<std::size_t> failed;   // indices into the criteria, in order
  std::vector<std::string> reasons;  // one per failed criterion, e.g. "tracking_rms_deg <= 0.8:
                                     // 0.93" or "...: missing" / "...: null"
};
// Every criterion is checked; a missing or null metric, or one of the wrong type, fails it.
Verdict evaluate(const std::vector<Criterion>& criteria, const nlohmann::json& metrics);

}  // namespace hil::campaign
