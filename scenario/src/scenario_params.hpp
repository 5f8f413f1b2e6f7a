// The scenario loader's parameter table, private to hil_scenario: every numeric and boolean key
// with its unit, range and description (scenario_params.cpp), and the names a string key may take.
// The loader's parts all walk this one table, so a key added here is read (scenario_reader.cpp),
// written in the canonical text (scenario_canonical.cpp) and documented (scenario_doc.cpp) with no
// other change. Defaults are those of the Scenario struct (hil/scenario/scenario.hpp).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "hil/common/enum_names.hpp"
#include "hil/scenario/scenario.hpp"

namespace hil::common::scenario_detail {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;  // rad per degree

// Shortest text that reads back to the same double (round-trip), e.g. 0.35 not 0.34999999999999998.
std::string format_real(double value);
// "[lo, hi]" with format_real bounds, "-inf" / "inf" for infinite ones.
std::string format_range(double lo, double hi);
// The names separated by ", ".
std::string join(const std::vector<std::string>& names);

// A numeric parameter: the value in the file (in `unit`) times `scale` is the SI value stored.
struct RealParam {
  std::string key;  // dotted path
  std::string unit;
  double min, max;  // in file units, inclusive
  double scale;     // SI per file unit
  std::function<double&(Scenario&)> ref;
  std::string description;
};

struct IntParam {
  std::string key;
  std::int64_t min, max;
  std::function<int&(Scenario&)> ref;
  std::string description;
};

struct BoolParam {
  std::string key;
  std::function<bool&(Scenario&)> ref;
  std::string description;
};

// In the order of the canonical text (its tables follow the order of real_params()).
const std::vector<RealParam>& real_params();
const std::vector<IntParam>& int_params();
const std::vector<BoolParam>& bool_params();

inline const std::vector<std::string> kStageNames = {"general_form", "dead_zone",  "backlash",
                                                     "saturation",   "rate_limit", "lag"};
inline const std::vector<std::string> kLaws = {"scheme1", "scheme2", "pid", "cfdsc"};
// controller.cfdsc.inverse, in the order of controller::ActuatorInverse.
inline const std::vector<std::string> kInverses = {"none", "dead_zone", "backlash"};
inline const std::vector<std::string> kDisturbanceKinds = {"sinusoid", "constant", "step", "noise"};
// The kinds of kDisturbanceKinds as values, for the reader and the canonical writer.
inline constexpr EnumName<plant::DisturbanceComponent::Kind> kDisturbanceKindNames[] = {
    {plant::DisturbanceComponent::Kind::kSinusoid, "sinusoid"},
    {plant::DisturbanceComponent::Kind::kConstant, "constant"},
    {plant::DisturbanceComponent::Kind::kStep, "step"},
    {plant::DisturbanceComponent::Kind::kBandLimitedNoise, "noise"}};
inline const std::vector<std::string> kElevatorSigns = {"nose-up-positive",
                                                        "trailing-edge-down-positive"};

// Keys of one disturbance component table.
struct DisturbanceKey {
  const char* key;
  double min, max;
  const char* description;
};
inline const std::vector<DisturbanceKey> kDisturbanceReals = {
    {"amplitude", -10, 10, "rad/s for d_w, rad/s^2 for d_n (noise: RMS)"},
    {"frequency_radps", 0, 1e4, "sinusoid"},
    {"phase_rad", -100, 100, "sinusoid: amplitude sin(w t + phase)"},
    {"start_time_s", 0, 1e5, "step time"},
    {"bandwidth_hz", 1e-3, 1e4, "noise: flat spectrum in (0, bandwidth]"},
};

}  // namespace hil::common::scenario_detail
