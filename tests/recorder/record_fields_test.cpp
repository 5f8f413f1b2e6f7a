// The table of recorded quantities (hil/recorder/record_fields.hpp) against what the run folder
// held before there was a table: the same header, the same row bytes, the same figure script, and
// the recorder's sources as the MCAP check and the dashboard read them. timeseries.csv is compared
// byte for byte between hil-sim and the distributed run, and with older runs by users, so none of
// it may drift when the table is edited by mistake.
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include <unistd.h>

#include "hil/recorder/record_fields.hpp"
#include "hil/recorder/run_record.hpp"

namespace {

using hil::common::kRecordFields;
using hil::common::RecordSource;
using hil::common::StepRecord;

std::string read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// The row as it was written before the table, field by field: the reference the table must match.
std::string reference_row(const StepRecord& r) {
  std::string line;
  auto put = [&line](auto value) {
    char buffer[32];
    line.append(buffer, std::to_chars(buffer, buffer + sizeof buffer, value).ptr);
  };
  put(r.step);
  for (const double v : {r.t_s,       r.gamma_d_rad, r.gamma_rad,    r.theta_rad,   r.q_radps,
                         r.alpha_rad, r.u_rad,       r.delta_rad,    r.e1_rad,      r.e2_rad,
                         r.e3_radps,  r.alpha1_rad,  r.alpha2_radps, r.alpha2f_rad, r.alpha3f_radps,
                         r.zeta,      r.nussbaum,    r.delta_hat1,   r.delta_hat2,  r.delta_hat3,
                         r.w1_norm,   r.w2_norm,     r.w3_norm,      r.d_w_radps,   r.d_n_radps2}) {
    line.push_back(',');
    put(v);
  }
  line.push_back(',');
  put(r.guard_flags);
  line.push_back(',');
  put(r.actuator_status);
  line.push_back('\n');
  return line;
}

TEST(RecordFields, HeaderIsTheOneOfEveryEarlierRun) {
  EXPECT_STREQ(hil::common::timeseries_header(),
               "step,t_s,gamma_d_rad,gamma_rad,theta_rad,q_radps,alpha_rad,u_rad,delta_rad,e1_rad,"
               "e2_rad,e3_radps,alpha1_rad,alpha2_radps,alpha2f_rad,alpha3f_radps,zeta,nussbaum,"
               "delta_hat1,delta_hat2,delta_hat3,w1_norm,w2_norm,w3_norm,d_w_radps,d_n_radps2,"
               "guard_flags,actuator_status");
  std::string joined;
  for (const auto& f : kRecordFields) joined += (joined.empty() ? "" : ",") + std::string(f.column);
  EXPECT_EQ(joined, hil::common::kTimeseriesHeader);
}

TEST(RecordFields, RowsAreByteIdenticalToTheFieldByFieldWriter) {
  std::mt19937_64 random(18);
  std::uniform_real_distribution<double> angle(-2.0, 2.0);
  const double specials[] = {0.0,
                             -0.0,
                             0.1,
                             1e-300,
                             std::numeric_limits<double>::denorm_min(),
                             std::numeric_limits<double>::max(),
                             std::numeric_limits<double>::quiet_NaN(),
                             std::numeric_limits<double>::infinity(),
                             -std::numeric_limits<double>::infinity()};
  std::string line;
  for (int trial = 0; trial < 200; ++trial) {
    StepRecord r;
    r.step = random();
    double* reals[] = {
        &r.t_s,       &r.gamma_d_rad, &r.gamma_rad,    &r.theta_rad,   &r.q_radps,
        &r.alpha_rad, &r.u_rad,       &r.delta_rad,    &r.e1_rad,      &r.e2_rad,
        &r.e3_radps,  &r.alpha1_rad,  &r.alpha2_radps, &r.alpha2f_rad, &r.alpha3f_radps,
        &r.zeta,      &r.nussbaum,    &r.delta_hat1,   &r.delta_hat2,  &r.delta_hat3,
        &r.w1_norm,   &r.w2_norm,     &r.w3_norm,      &r.d_w_radps,   &r.d_n_radps2};
    for (std::size_t i = 0; i < std::size(reals); ++i) {
      *reals[i] = trial < 9 ? specials[(static_cast<std::size_t>(trial) + i) % std::size(specials)]
                            : angle(random);
    }
    r.guard_flags = static_cast<std::uint32_t>(random());
    r.actuator_status = static_cast<std::uint32_t>(random());
    hil::common::format_timeseries_row(r, line);
    ASSERT_EQ(line, reference_row(r)) << "trial " << trial;
  }
}

TEST(RecordFields, EveryColumnOnceWithItsKindAndUnit) {
  std::set<std::string> seen;
  for (const auto& f : kRecordFields) {
    EXPECT_TRUE(seen.insert(f.column).second) << f.column;
    EXPECT_NE(std::string(f.unit), "") << f.column;
    EXPECT_NE(std::string(f.description), "") << f.column;
    const std::string where = f.in_process;
    EXPECT_TRUE(where == "law" || where == "plant" || where == "runner") << f.column;
  }
  EXPECT_EQ(hil::common::kRecordFieldCount, 28u);
  for (const auto& f : kRecordFields) {
    const std::string column = f.column;
    const bool integer = column == "step" || column == "guard_flags" || column == "actuator_status";
    EXPECT_EQ(f.integer, integer) << column;
  }
  EXPECT_EQ(hil::common::find_record_field("nope"), nullptr);
  EXPECT_EQ(hil::common::record_column_number("step"), 1u);
  EXPECT_EQ(hil::common::record_column_number("delta_hat1"), 19u);
  EXPECT_EQ(hil::common::record_column_number("actuator_status"), 28u);
  EXPECT_EQ(hil::common::record_column_number("nope"), 0u);
  static_assert(hil::common::record_column_number("t_s") == 2, "usable in constant expressions");
}

// The recorder's sources as they were written out in recorder/src/recorder.cpp and in
// tests/monitor/mcap-check/check.js before the table.
TEST(RecordFields, SourcesAreTheRecorders) {
  const std::map<std::string, std::string> expected = {
      {"gamma_rad", "hil/plant/state.gamma_rad"},
      {"theta_rad", "hil/plant/state.theta_rad"},
      {"q_radps", "hil/plant/state.q_radps"},
      {"alpha_rad", "hil/plant/state.alpha_rad"},
      {"d_w_radps", "hil/plant/state.d_w_radps"},
      {"d_n_radps2", "hil/plant/state.d_n_radps2"},
      {"delta_rad", "hil/actuator/output.delta_rad"},
      {"actuator_status", "hil/actuator/output.status"},
      {"gamma_d_rad", "hil/controller/diagnostics.gamma_d_rad"},
      {"u_rad", "hil/controller/diagnostics.u_rad"},
      {"e1_rad", "hil/controller/diagnostics.e1_rad"},
      {"e2_rad", "hil/controller/diagnostics.e2_rad"},
      {"e3_radps", "hil/controller/diagnostics.e3_radps"},
      {"alpha1_rad", "hil/controller/diagnostics.alpha1_rad"},
      {"alpha2_radps", "hil/controller/diagnostics.alpha2_radps"},
      {"alpha2f_rad", "hil/controller/diagnostics.alpha2f_rad"},
      {"alpha3f_radps", "hil/controller/diagnostics.alpha3f_radps"},
      {"zeta", "hil/controller/diagnostics.zeta"},
      {"nussbaum", "hil/controller/diagnostics.nussbaum"},
      {"delta_hat1", "hil/controller/diagnostics.delta_hat1"},
      {"delta_hat2", "hil/controller/diagnostics.delta_hat2"},
      {"delta_hat3", "hil/controller/diagnostics.delta_hat3"},
      {"w1_norm", "hil/controller/diagnostics.w1_norm"},
      {"w2_norm", "hil/controller/diagnostics.w2_norm"},
      {"w3_norm", "hil/controller/diagnostics.w3_norm"},
      {"guard_flags", "hil/controller/diagnostics.guard_flags"},
  };
  std::map<std::string, std::string> got;
  for (const auto& f : kRecordFields) {
    if (f.source == RecordSource::kStamp) {
      EXPECT_TRUE(std::string(f.column) == "step" || std::string(f.column) == "t_s") << f.column;
      continue;
    }
    got[f.column] = std::string(hil::common::source_topic(f.source)) + "." + f.field;
  }
  EXPECT_EQ(got, expected);
}

TEST(RecordFields, FigureScriptIsTheOneOfEveryEarlierRun) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("hil-record-fields-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::string error;
  hil::common::write_figures(dir.string(), "golden run", error);  // gnuplot may be missing: no data
  EXPECT_EQ(read((dir / "figures.gp").string()),
            read(std::string(HIL_TEST_DATA_DIR) + "/figures_golden.gp"));
  std::filesystem::remove_all(dir);
}

// Every column the dashboard plots is one the server sends (the table's names; e_rad is
// gamma_rad - gamma_d_rad, computed by the server).
TEST(RecordFields, DashboardReadsColumnsOfTheTable) {
  const std::string script = read(std::string(HIL_SOURCE_DIR) + "/monitor/web/dashboard.js");
  const std::regex use(R"(\bc\.([a-z_0-9]+)\[i\])");
  std::size_t uses = 0;
  for (auto it = std::sregex_iterator(script.begin(), script.end(), use);
       it != std::sregex_iterator(); ++it, ++uses) {
    const std::string column = (*it)[1];
    if (column == "e_rad") continue;
    EXPECT_NE(hil::common::find_record_field(column), nullptr) << column;
  }
  EXPECT_GE(uses, 10u);
}

}  // namespace
