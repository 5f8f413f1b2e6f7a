// Scenario files: every kind of bad input gives an error naming file, line and key; good files
// load, and the canonical text reads back to the same scenario.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "hil/controller/nussbaum.hpp"
#include "hil/recorder/run_record.hpp"
#include "hil/scenario/scenario.hpp"

namespace {

using hil::common::parse_scenario;
using hil::common::ScenarioError;

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// Expects parse to throw, and returns the error for further checks.
ScenarioError expect_error(const std::string& text) {
  try {
    parse_scenario(text, "test.toml");
  } catch (const ScenarioError& e) {
    return e;
  }
  ADD_FAILURE() << "no error for:\n" << text;
  return ScenarioError("", 0, "", "");
}

TEST(ScenarioLoad, EmptyFileGivesDocumentedDefaults) {
  const auto s = parse_scenario("", "empty.toml");
  EXPECT_EQ(s.name, "unnamed");
  EXPECT_EQ(s.run.dt_s, 0.001);
  EXPECT_EQ(s.steps(), 20000u);
  EXPECT_EQ(s.dt_ns(), 1000000);
  EXPECT_EQ(s.law, "scheme1");
  EXPECT_TRUE(s.actuator_chain.empty());
  // Controller nominal model values come from the aircraft (nose-up-positive: f3 > 0).
  EXPECT_NEAR(s.dsc.f5_nominal_per_s, 0.594, 0.01);
  EXPECT_GT(s.dsc.f3_nominal_per_s2, 0.0);
}

TEST(ScenarioLoad, UnitsAreConverted) {
  const auto s = parse_scenario(
      "[reference]\namplitude_deg = 3\n[actuator.saturation]\nmax_deg = 25\n[actuator.rate_limit]\n"
      "max_rate_degps = 60\n",
      "t.toml");
  EXPECT_DOUBLE_EQ(s.reference.amplitude_rad, 3 * kDeg);
  EXPECT_DOUBLE_EQ(s.saturation.max_rad, 25 * kDeg);
  EXPECT_DOUBLE_EQ(s.rate_limit.max_rate_radps, 60 * kDeg);
}

TEST(ScenarioErrors, MalformedTomlNamesFileAndLine) {
  const auto e = expect_error("name = \"x\"\n[run]\ndt_s = = 3\n");
  EXPECT_EQ(e.file(), "test.toml");
  EXPECT_EQ(e.line(), 3);
  EXPECT_NE(std::string(e.what()).find("malformed TOML"), std::string::npos) << e.what();
}

TEST(ScenarioErrors, UnknownKeyNamesKeyLineAndSuggestion) {
  const auto e = expect_error("[controller.dsc]\nk1 = 2\nkk3 = 4\n");
  EXPECT_EQ(e.line(), 3);
  EXPECT_EQ(e.key(), "controller.dsc.kk3");
  EXPECT_NE(std::string(e.what()).find("unknown key"), std::string::npos) << e.what();
  const auto top = expect_error("speed = 3\n");
  EXPECT_EQ(top.key(), "speed");
}

TEST(ScenarioErrors, WrongTypeNamesKey) {
  const auto e = expect_error("[run]\ndt_s = \"fast\"\n");
  EXPECT_EQ(e.key(), "run.dt_s");
  EXPECT_EQ(e.line(), 2);
  EXPECT_NE(std::string(e.what()).find("wrong type"), std::string::npos);
  EXPECT_EQ(expect_error("[run]\nrk4_substeps = 1.5\n").key(), "run.rk4_substeps");
  EXPECT_EQ(expect_error("[controller]\nlaw = 3\n").key(), "controller.law");
  EXPECT_EQ(expect_error("[initial]\ntrim = 1\n").key(), "initial.trim");
  EXPECT_EQ(expect_error("run = 3\n").key(), "run");
}

TEST(ScenarioErrors, OutOfRangeNamesKeyRangeAndUnit) {
  const auto e = expect_error("[actuator.saturation]\nmax_deg = 120\n");
  EXPECT_EQ(e.key(), "actuator.saturation.max_deg");
  EXPECT_EQ(e.line(), 2);
  const std::string what = e.what();
  EXPECT_NE(what.find("out of range [0.0, 90.0] deg"), std::string::npos) << what;
  EXPECT_EQ(expect_error("[run]\ndt_s = 0\n").key(), "run.dt_s");
  EXPECT_EQ(expect_error("[controller.dsc]\nk1 = -1\n").key(), "controller.dsc.k1");
  EXPECT_EQ(expect_error("[run]\nrk4_substeps = 0\n").key(), "run.rk4_substeps");
  EXPECT_EQ(expect_error("[run]\ndt_s = nan\n").key(), "run.dt_s");
}

TEST(ScenarioErrors, BadNamesInListsAndEnums) {
  EXPECT_EQ(expect_error("[actuator]\nchain = [\"dead_zone\", \"gearbox\"]\n").key(),
            "actuator.chain");
  EXPECT_EQ(expect_error("[actuator]\nchain = [\"lag\", \"lag\"]\n").key(), "actuator.chain");
  EXPECT_EQ(expect_error("[controller]\nlaw = \"mpc\"\n").key(), "controller.law");
  EXPECT_EQ(expect_error("[aircraft]\nelevator_sign = \"up\"\n").key(), "aircraft.elevator_sign");
}

TEST(ScenarioErrors, DisturbanceComponents) {
  EXPECT_EQ(expect_error("[[disturbance.d_w]]\namplitude = 1\n").key(), "disturbance.d_w[0].kind");
  EXPECT_EQ(expect_error(
                "[[disturbance.d_n]]\nkind = \"sinusoid\"\n[[disturbance.d_n]]\nkind = \"gust\"\n")
                .key(),
            "disturbance.d_n[1].kind");
  const auto e = expect_error("[[disturbance.d_w]]\nkind = \"noise\"\nseed = -1\n");
  EXPECT_EQ(e.key(), "disturbance.d_w[0].seed");
  EXPECT_EQ(e.line(), 3);
  EXPECT_EQ(expect_error("[[disturbance.d_w]]\nkind = \"step\"\nstart = 1\n").key(),
            "disturbance.d_w[0].start");
}

TEST(ScenarioErrors, Consistency) {
  EXPECT_EQ(expect_error("[run]\nduration_s = 10\neval_end_s = 12\n").key(), "run.eval_end_s");
  EXPECT_EQ(expect_error("[run]\neval_start_s = 8\neval_end_s = 6\n").key(), "run.eval_start_s");
  EXPECT_EQ(
      expect_error("[run]\ndt_s = 0.003\nduration_s = 0.01\neval_start_s = 0\neval_end_s = 0.01\n")
          .key(),
      "run.duration_s");
}

TEST(ScenarioLoad, CanonicalTextRoundTripsExactly) {
  for (const auto& entry : std::filesystem::directory_iterator(HIL_SCENARIO_DIR)) {
    if (entry.path().extension() != ".toml") continue;
    SCOPED_TRACE(entry.path().string());
    const auto s = hil::common::load_scenario(entry.path().string());
    const std::string canonical = hil::common::to_toml(s);
    const auto again = parse_scenario(canonical, "canonical.toml");
    EXPECT_EQ(hil::common::to_toml(again), canonical);
    EXPECT_EQ(hil::common::scenario_digest(again), hil::common::scenario_digest(s));
    EXPECT_EQ(again.d_w.size(), s.d_w.size());
    EXPECT_EQ(again.dsc.f3_nominal_per_s2, s.dsc.f3_nominal_per_s2);
  }
}

TEST(ScenarioLoad, DigestChangesWithAnyParameter) {
  const auto a = parse_scenario("", "a.toml");
  const auto b = parse_scenario("[controller.dsc]\nk1 = 2.5000000001\n", "b.toml");
  EXPECT_NE(hil::common::scenario_digest(a), hil::common::scenario_digest(b));
  EXPECT_EQ(hil::common::scenario_digest(a).size(), 16u);
}

class TempDir {
 public:
  TempDir()
      : path_(std::filesystem::temp_directory_path() /
              ("hil-scenario-" + std::to_string(::getpid()))) {
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(path_ / name) << text;
    return (path_ / name).string();
  }

 private:
  std::filesystem::path path_;
};

TEST(ScenarioLoad, BaseFilesAndOverrides) {
  TempDir dir;
  dir.write("base.toml",
            "name = \"base\"\n[controller.dsc]\nk1 = 7\nk2 = 8\n[actuator]\nchain = [\"lag\"]\n");
  const std::string child =
      dir.write("child.toml", "base = \"base.toml\"\nname = \"child\"\n[controller.dsc]\nk2 = 9\n");
  const auto s = hil::common::load_scenario(child, {"controller.law=pid", "controller.dsc.k1=11"});
  EXPECT_EQ(s.name, "child");
  EXPECT_EQ(s.dsc.k1, 11.0);
  EXPECT_EQ(s.dsc.k2, 9.0);
  EXPECT_EQ(s.law, "pid");
  ASSERT_EQ(s.actuator_chain.size(), 1u);
  // An error in the base file names the base file and its line.
  dir.write("bad-base.toml", "[run]\n\ndt_s = 7\n");
  const std::string bad_child = dir.write("bad-child.toml", "base = \"bad-base.toml\"\n");
  try {
    hil::common::load_scenario(bad_child);
    ADD_FAILURE() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_NE(e.file().find("bad-base.toml"), std::string::npos) << e.what();
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.key(), "run.dt_s");
  }
  // A missing base, a cycle, a bad override.
  const std::string missing = dir.write("missing.toml", "base = \"nowhere.toml\"\n");
  EXPECT_THROW(hil::common::load_scenario(missing), ScenarioError);
  const std::string cycle = dir.write("cycle.toml", "base = \"cycle.toml\"\n");
  EXPECT_THROW(hil::common::load_scenario(cycle), ScenarioError);
  EXPECT_THROW(hil::common::load_scenario(child, {"controller.dsc.k1=-3"}), ScenarioError);
  EXPECT_THROW(hil::common::load_scenario(child, {"novalue"}), ScenarioError);
  EXPECT_THROW(hil::common::load_scenario(dir.write("x", "") + ".absent"), ScenarioError);
}

TEST(ScenarioLoad, ParameterTableCoversEveryKeyWithUnitDefaultAndRange) {
  const auto rows = hil::common::parameter_table();
  EXPECT_GT(rows.size(), 100u);
  for (const auto& row : rows) {
    SCOPED_TRACE(row.key);
    EXPECT_FALSE(row.unit.empty());
    EXPECT_FALSE(row.default_value.empty());
    if (row.type == "real" || row.type == "integer") {
      EXPECT_FALSE(row.range.empty());
    }
  }
}

TEST(RunRecord, RowsRoundTripBitExactly) {
  hil::common::StepRecord r;
  r.step = 12345;
  r.t_s = 12.345;
  r.gamma_rad = 0.1 + 0.2;  // not exactly representable in short decimal
  r.u_rad = -1e-300;
  r.guard_flags = 3;
  std::string line;
  hil::common::format_timeseries_row(r, line);
  EXPECT_EQ(line.substr(0, 6), "12345,");
  EXPECT_NE(line.find("0.30000000000000004"), std::string::npos) << line;
  EXPECT_NE(line.find("-1e-300"), std::string::npos) << line;
  EXPECT_EQ(line.back(), '\n');
  // As many fields as header columns.
  const std::string header = hil::common::timeseries_header();
  EXPECT_EQ(std::count(line.begin(), line.end(), ','),
            std::count(header.begin(), header.end(), ','));
}

TEST(RunRecord, MetricsOverTheWindowOnly) {
  auto s = parse_scenario("[run]\ndt_s = 0.1\nduration_s = 4\neval_start_s = 1\neval_end_s = 2\n",
                          "m.toml");
  hil::common::MetricsAccumulator m(s);
  for (int k = 0; k < 40; ++k) {
    hil::common::StepRecord r;
    r.step = static_cast<std::uint64_t>(k);
    r.t_s = 0.1 * k;
    // Error 2 deg inside the window [1, 2] s (steps 10..20), 5 deg before it, 0 after.
    r.gamma_rad = k < 10 ? 5 * kDeg : (k <= 20 ? 2 * kDeg : 0.0);
    r.u_rad = 0.01 * k;
    m.add(r);
  }
  const auto j = m.finish(1.0, true, "completed");
  EXPECT_EQ(j["steps"].get<int>(), 40);
  EXPECT_EQ(j["eval_steps"].get<int>(), 11);
  EXPECT_NEAR(j["tracking_rms_deg"].get<double>(), 2.0, 1e-12);
  EXPECT_NEAR(j["tracking_max_deg"].get<double>(), 2.0, 1e-12);
  EXPECT_NEAR(j["u_max_abs"].get<double>(), 0.39, 1e-12);
  EXPECT_DOUBLE_EQ(j["real_time_factor"].get<double>(), 4.0);
}

// [aircraft.stabiliser]: trim = true computes the incidence that centres the elevator at trim;
// an incidence outside the travel, or one that disagrees with trim = true, names its key.
TEST(ScenarioStabiliser, TrimIncidenceRoundTripsAndIsChecked) {
  const auto s = parse_scenario("[aircraft.stabiliser]\ntrim = true\n", "trimmed.toml");
  EXPECT_NEAR(s.aircraft.stabiliser_incidence_rad / kDeg, 9.27, 0.01);
  EXPECT_NEAR(hil::plant::trim(hil::common::true_coefficients(s), 0.0).delta_rad, 0.0, 1e-15);
  // The PID's elevator feed-forward follows the trimmed aircraft (0, not 18.5 deg).
  EXPECT_NEAR(s.pid.elevator_trim_rad, 0.0, 1e-15);
  const auto again = parse_scenario(hil::common::to_toml(s), "canonical.toml");
  EXPECT_EQ(hil::common::to_toml(again), hil::common::to_toml(s));
  EXPECT_EQ(again.aircraft.stabiliser_incidence_rad, s.aircraft.stabiliser_incidence_rad);

  const auto fixed = parse_scenario("[aircraft.stabiliser]\nincidence_deg = 2.5\n", "fixed.toml");
  EXPECT_NEAR(fixed.aircraft.stabiliser_incidence_rad, 2.5 * kDeg, 1e-15);
  // No stabiliser key: the paper's plant, f0 unchanged.
  EXPECT_EQ(parse_scenario("", "plain.toml").aircraft.stabiliser_incidence_rad, 0.0);

  const auto outside = expect_error("[aircraft.stabiliser]\nincidence_deg = 14\n");
  EXPECT_EQ(outside.key(), "aircraft.stabiliser.incidence_deg");
  EXPECT_EQ(outside.line(), 2);
  EXPECT_NE(std::string(outside.what()).find("outside its travel"), std::string::npos);
  // Trim needs 9.27 deg: a 5 deg nose-up travel cannot reach it.
  EXPECT_EQ(expect_error("[aircraft.stabiliser]\ntrim = true\nmax_deg = 5\n").key(),
            "aircraft.stabiliser.trim");
  EXPECT_EQ(expect_error("[aircraft.stabiliser]\ntrim = true\nincidence_deg = 3\n").key(),
            "aircraft.stabiliser.incidence_deg");
  EXPECT_EQ(
      expect_error("[aircraft]\ncm_ih_per_rad = 0\n[aircraft.stabiliser]\ntrim = true\n").key(),
      "aircraft.stabiliser.trim");
  EXPECT_EQ(expect_error("[aircraft.stabiliser]\nmin_deg = 1\n").key(),
            "aircraft.stabiliser.min_deg");
}

// [cargo]: off by default; its keys round-trip; a cargo as heavy as the aircraft is refused by key.
TEST(ScenarioCargo, KeysRoundTripAndTheMassIsChecked) {
  EXPECT_FALSE(parse_scenario("", "plain.toml").cargo_enabled);
  const auto s = parse_scenario(
      "[cargo]\nenabled = true\nmass_kg = 12000\nrelease_time_s = 4\nfloor_depth_below_cg_m = 2\n",
      "cargo.toml");
  EXPECT_TRUE(s.cargo_enabled);
  EXPECT_EQ(s.cargo.cargo_mass_kg, 12000.0);
  EXPECT_EQ(s.cargo.release_time_s, 4.0);
  EXPECT_EQ(s.cargo.floor_depth_below_cg_m, 2.0);
  const auto again = parse_scenario(hil::common::to_toml(s), "canonical.toml");
  EXPECT_EQ(hil::common::to_toml(again), hil::common::to_toml(s));
  EXPECT_TRUE(hil::common::make_plant(s).cargo_extraction().has_value());
  EXPECT_FALSE(
      hil::common::make_plant(parse_scenario("", "x.toml")).cargo_extraction().has_value());

  const auto heavy = expect_error("[cargo]\nenabled = true\nmass_kg = 80000\n");
  EXPECT_EQ(heavy.key(), "cargo.mass_kg");
  EXPECT_EQ(heavy.line(), 3);
  EXPECT_EQ(expect_error("[cargo]\nfriction_coefficient = 2\n").key(),
            "cargo.friction_coefficient");
  EXPECT_EQ(expect_error("[cargo]\nenabled = 1\n").key(), "cargo.enabled");
}

TEST(ScenarioCfdsc, DefaultsAreTheTunedSetAndZeta0GivesTheNominalGain) {
  // A scenario's cfdsc defaults are the trimmed examples' tuning, not the class's paper gains.
  const auto s = parse_scenario("", "plain.toml");
  EXPECT_EQ(s.cfdsc.dsc.k1, 0.8);
  EXPECT_EQ(s.cfdsc.dsc.k3, 3.0);
  EXPECT_TRUE(s.cfdsc.dob_gamma);
  EXPECT_TRUE(s.cfdsc.dob_q);
  EXPECT_FALSE(hil::controller::CfdscParams{}.dob_gamma);  // the class keeps them off
  // zeta0 is the root in (1, 2) of N(zeta0) = -1/f3_nominal (N(1) = 0 would give no gain).
  const double f3 = s.cfdsc.dsc.f3_nominal_per_s2;
  ASSERT_GT(f3, 0.0);
  EXPECT_GT(s.cfdsc.dsc.zeta0, 1.0);
  EXPECT_LT(s.cfdsc.dsc.zeta0, 2.0);
  EXPECT_NEAR(hil::controller::nussbaum(s.cfdsc.dsc.zeta0), -1.0 / f3, 1e-12);
  // It follows the nominal aircraft, and a value in the file wins.
  const auto weak = parse_scenario("[aircraft]\ncm_delta_per_rad = -0.5\n", "weak.toml");
  EXPECT_NEAR(hil::controller::nussbaum(weak.cfdsc.dsc.zeta0),
              -1.0 / weak.cfdsc.dsc.f3_nominal_per_s2, 1e-12);
  EXPECT_GT(weak.cfdsc.dsc.zeta0, s.cfdsc.dsc.zeta0);  // a smaller f3 needs a larger |N|
  EXPECT_EQ(parse_scenario("[controller.cfdsc]\nzeta0 = 1.5\n", "z.toml").cfdsc.dsc.zeta0, 1.5);
  const auto again = parse_scenario(hil::common::to_toml(s), "canonical.toml");
  EXPECT_EQ(again.cfdsc.dsc.zeta0, s.cfdsc.dsc.zeta0);
}

}  // namespace

// --set LIST[N].KEY sets one key of one table of a list (a campaign disperses a disturbance
// component so); a plain --set of the list still replaces it whole.
TEST(ScenarioOverrides, IndexedComponentOfAListOfTables) {
  const std::string path = std::string(HIL_SCENARIO_DIR) + "/example9-deadzone.toml";
  const auto base = hil::common::load_scenario(path, {});
  ASSERT_EQ(base.d_w.size(), 1u);
  const auto s = hil::common::load_scenario(
      path, {"disturbance.d_w[0].amplitude=0.03", "disturbance.d_n[0].phase_rad=0.25"});
  ASSERT_EQ(s.d_w.size(), 1u);
  EXPECT_EQ(s.d_w[0].amplitude, 0.03);
  EXPECT_EQ(s.d_w[0].frequency_radps, base.d_w[0].frequency_radps);
  EXPECT_EQ(s.d_n[0].phase_rad, 0.25);
  EXPECT_EQ(s.d_n[0].amplitude, base.d_n[0].amplitude);
  for (const std::string bad :
       {"disturbance.d_w[1].amplitude=0.1", "disturbance.d_w[x].amplitude=1",
        "disturbance.d_w[0]=1", "run[0].dt_s=0.01"}) {
    EXPECT_THROW((void)hil::common::load_scenario(path, {bad}), hil::common::ScenarioError) << bad;
  }
  try {
    (void)hil::common::load_scenario(path, {"disturbance.d_w[2].amplitude=0.1"});
  } catch (const hil::common::ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("has 1 components, no [2]"), std::string::npos)
        << e.what();
  }
  // A value out of the key's range is the loader's usual error.
  EXPECT_THROW((void)hil::common::load_scenario(path, {"disturbance.d_w[0].amplitude=20"}),
               hil::common::ScenarioError);
}
