// hil-monitor report's inputs: CSV reading, decimation, metrics.json, scenario.toml, labels.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <sstream>

#include <gtest/gtest.h>

#include "hil/monitor/report_data.hpp"

namespace r = hil::monitor::report;

namespace {

r::TimeSeries parse(const std::string& text, const std::vector<std::string>& required = {}) {
  std::istringstream in(text);
  return r::parse_timeseries(in, "run/timeseries.csv", required);
}

std::string error_of(const std::string& text, const std::vector<std::string>& required = {}) {
  try {
    parse(text, required);
  } catch (const r::InputError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST(ReportCsv, ReadsColumnsByName) {
  const auto ts = parse("step,t_s,gamma_rad\n0,0,0.5\n1,0.001,-1e-3\n2,0.002,2.5E+1\n");
  ASSERT_EQ(ts.names.size(), 3u);
  ASSERT_EQ(ts.rows(), 3u);
  ASSERT_NE(ts.column("gamma_rad"), nullptr);
  EXPECT_EQ((*ts.column("gamma_rad"))[1], -1e-3);
  EXPECT_EQ((*ts.column("gamma_rad"))[2], 25.0);
  EXPECT_EQ((*ts.column("t_s"))[1], 0.001);
  EXPECT_EQ(ts.column("nope"), nullptr);
}

TEST(ReportCsv, ShortestRoundTripNumbersReadBackExactly) {
  // What format_timeseries_row writes (std::to_chars shortest form) must read back bit for bit.
  const double v = 0.1 + 0.2;
  char buffer[32];
  const auto end = std::to_chars(buffer, buffer + sizeof buffer, v).ptr;
  const auto ts = parse("a\n" + std::string(buffer, end) + "\n");
  EXPECT_EQ((*ts.column("a"))[0], v);
}

TEST(ReportCsv, AcceptsCrLfTrailingBlankLinesAndNonFinite) {
  const auto ts = parse("a,b\r\n1,nan\r\n2,inf\r\n\n\n");
  ASSERT_EQ(ts.rows(), 2u);
  EXPECT_TRUE(std::isnan((*ts.column("b"))[0]));
  EXPECT_TRUE(std::isinf((*ts.column("b"))[1]));
}

TEST(ReportCsv, WrongColumnCountNamesFileAndLine) {
  EXPECT_EQ(error_of("a,b,c\n1,2,3\n4,5\n"), "run/timeseries.csv:3: 2 fields, the header has 3");
  EXPECT_EQ(error_of("a,b\n1,2,3\n"), "run/timeseries.csv:2: 3 fields, the header has 2");
}

TEST(ReportCsv, NonNumberNamesLineAndColumn) {
  EXPECT_EQ(error_of("a,b\n1,2\n3,x4\n"), "run/timeseries.csv:3: column 'b': 'x4' is not a number");
  EXPECT_EQ(error_of("a,b\n1,\n"), "run/timeseries.csv:2: column 'b': '' is not a number");
  EXPECT_EQ(error_of("a,b\n1, 2\n"), "run/timeseries.csv:2: column 'b': ' 2' is not a number");
  EXPECT_EQ(error_of("a\n1.5.2\n"), "run/timeseries.csv:2: column 'a': '1.5.2' is not a number");
}

TEST(ReportCsv, HeaderProblems) {
  EXPECT_EQ(error_of(""), "run/timeseries.csv: empty file (expected the header line)");
  EXPECT_EQ(error_of("a,b\n"), "run/timeseries.csv:2: no data rows after the header");
  EXPECT_EQ(error_of("a,a\n1,2\n"), "run/timeseries.csv:1: column 'a' appears twice");
  EXPECT_EQ(error_of("a,b\n1,2\n", {"t_s"}), "run/timeseries.csv:1: no column 't_s' in the header");
  EXPECT_EQ(error_of("a\n1\n\n2\n"), "run/timeseries.csv:3: empty row");
}

TEST(ReportCsv, MissingFile) {
  try {
    r::read_timeseries("/nonexistent-hil/timeseries.csv");
    FAIL();
  } catch (const r::InputError& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent-hil/timeseries.csv: cannot open (missing)");
  }
}

TEST(ReportDecimate, ShortCurveUnchanged) {
  const std::vector<double> x = {0, 1, 2}, y = {5, 6, 7};
  const auto c = r::decimate_min_max(x, y, 10);
  EXPECT_EQ(c.x, x);
  EXPECT_EQ(c.y, y);
}

TEST(ReportDecimate, BoundedAndKeepsOneSampleSpikes) {
  const std::size_t n = 100000;  // a 100 s run at 1 kHz
  std::vector<double> x(n), y(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = static_cast<double>(i) * 1e-3;
    y[i] = std::sin(x[i]);
  }
  y[12345] = 50.0;  // one-sample spikes, up and down
  y[77777] = -40.0;
  const auto c = r::decimate_min_max(x, y, 1000);
  EXPECT_LE(c.x.size(), 1000u);
  EXPECT_GE(c.x.size(), 900u);
  EXPECT_EQ(*std::max_element(c.y.begin(), c.y.end()), 50.0);
  EXPECT_EQ(*std::min_element(c.y.begin(), c.y.end()), -40.0);
  // Time order kept, and the spike sits at its own time.
  EXPECT_TRUE(std::is_sorted(c.x.begin(), c.x.end()));
  const auto at = std::find(c.y.begin(), c.y.end(), 50.0) - c.y.begin();
  EXPECT_EQ(c.x[static_cast<std::size_t>(at)], x[12345]);
  // Every kept sample is an original one.
  for (std::size_t i = 0; i < c.x.size(); ++i) {
    const auto k = static_cast<std::size_t>(std::llround(c.x[i] * 1e3));
    EXPECT_EQ(c.y[i], y[k]);
  }
}

TEST(ReportDecimate, NonFiniteBecomesABreak) {
  std::vector<double> x(1000), y(1000, 1.0);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = static_cast<double>(i);
  y[500] = std::numeric_limits<double>::quiet_NaN();
  const auto c = r::decimate_min_max(x, y, 100);
  EXPECT_LE(c.x.size(), 100u);
  EXPECT_EQ(std::count_if(c.y.begin(), c.y.end(), [](double v) { return std::isnan(v); }), 1);
}

TEST(ReportDecimate, OddLimitNeverExceeded) {
  std::vector<double> x(10001), y(10001);
  for (std::size_t i = 0; i < x.size(); ++i) {
    x[i] = static_cast<double>(i);
    y[i] = static_cast<double>((i * 7919) % 101);
  }
  for (const std::size_t limit : {2u, 3u, 17u, 999u}) {
    EXPECT_LE(r::decimate_min_max(x, y, limit).x.size(), limit);
  }
}

TEST(ReportMetrics, MalformedJsonNamesTheLine) {
  try {
    r::parse_metrics("{\n  \"steps\": 10,\n  \"law\": scheme1\n}\n", "run/metrics.json");
    FAIL();
  } catch (const r::InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("run/metrics.json:3: malformed JSON: ", 0), 0u)
        << e.what();
  }
}

TEST(ReportMetrics, WrongTypeNamesTheKey) {
  try {
    r::parse_metrics(R"({"tracking_rms_deg": "small"})", "m.json");
    FAIL();
  } catch (const r::InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "m.json: key 'tracking_rms_deg': expected a number or null, got string \"small\"");
  }
  EXPECT_THROW(r::parse_metrics("[1, 2]", "m.json"), r::InputError);
  EXPECT_THROW(r::parse_metrics(R"({"realtime": {"tick_jitter_ns": {"p99": true}}})", "m.json"),
               r::InputError);
  // null is allowed for a number (a run that ended before the window).
  EXPECT_NO_THROW(r::parse_metrics(R"({"tracking_rms_deg": null, "steps": 3})", "m.json"));
}

TEST(ReportMetrics, FindDottedKey) {
  const auto m = nlohmann::json::parse(R"({"a": {"b": {"c": 4}}, "d": 1})");
  ASSERT_NE(r::find_key(m, "a.b.c"), nullptr);
  EXPECT_EQ(*r::find_key(m, "a.b.c"), 4);
  EXPECT_EQ(r::find_key(m, "a.x"), nullptr);
  EXPECT_EQ(r::find_key(m, "d.e"), nullptr);
}

TEST(ReportScenario, FlattensTablesArraysOfTablesAndLists) {
  const auto s = r::parse_scenario(R"(name = "ex"
[run]
dt_s = 0.001
[actuator]
chain = ["dead_zone", "saturation"]
[[disturbance.d_w]]
kind = "sinusoid"
amplitude = 0.02
[controller]
law = "scheme2"
)",
                                   "s.toml");
  EXPECT_EQ(s.at("name"), "ex");
  EXPECT_EQ(s.at("run.dt_s"), "0.001");
  EXPECT_EQ(s.at("actuator.chain"), "[dead_zone, saturation]");
  EXPECT_EQ(s.at("disturbance.d_w[0].amplitude"), "0.02");
  EXPECT_EQ(s.at("controller.law"), "scheme2");
}

TEST(ReportScenario, MalformedTomlNamesTheLine) {
  try {
    r::parse_scenario("name = \"a\"\n[run]\ndt_s = = 1\n", "s.toml");
    FAIL();
  } catch (const r::InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("s.toml:3: malformed TOML: ", 0), 0u) << e.what();
  }
}

TEST(ReportLabels, FromMetricsThenFolderToSeparate) {
  std::vector<r::Run> runs(3);
  runs[0].dir = "runs/a/";
  runs[0].metrics = nlohmann::json{{"scenario", "ex9"}, {"law", "scheme1"}};
  runs[1].dir = "runs/b";
  runs[1].metrics = nlohmann::json{{"scenario", "ex9"}, {"law", "scheme1"}};
  runs[2].dir = "runs/c";
  runs[2].scenario = {{"name", "ex9"}, {"controller.law", "scheme2"}};
  const auto labels = r::make_labels(runs, {});
  EXPECT_EQ(labels,
            (std::vector<std::string>{"ex9 scheme1 (a)", "ex9 scheme1 (b)", "ex9 scheme2"}));
  EXPECT_EQ(r::make_labels(runs, {"x", "y", "z"}), (std::vector<std::string>{"x", "y", "z"}));
  EXPECT_THROW(r::make_labels(runs, {"x"}), r::InputError);
  // Same folder name twice (x/run, y/run): numbered.
  std::vector<r::Run> same(2);
  same[0].dir = "x/run";
  same[1].dir = "y/run";
  EXPECT_EQ(r::make_labels(same, {}), (std::vector<std::string>{"run (run) #1", "run (run) #2"}));
}

TEST(ReportCsv, UnterminatedLastLineIsLeftOutWithAWarning) {
  // A live run streams rows: the last one may be half written.
  const auto ts = parse("a,b\n1,2\n3,");
  EXPECT_EQ(ts.rows(), 1u);
  EXPECT_EQ(ts.warning,
            "run/timeseries.csv:3: last line has no newline (run still writing, or cut off): left "
            "out");
  EXPECT_TRUE(parse("a,b\n1,2\n").warning.empty());
  EXPECT_EQ(error_of("a,b\n1"), "run/timeseries.csv:2: no data rows after the header");
}
