// hil-monitor report's page: figures, legends, metrics table, scenario differences.
#include <cmath>

#include <gtest/gtest.h>

#include "hil/monitor/report.hpp"

namespace r = hil::monitor::report;

namespace {

r::Run make_run(const std::string& label, const std::string& law, double gain) {
  r::Run run;
  run.dir = "runs/" + label;
  run.label = label;
  run.series.names = {"t_s",        "gamma_d_rad", "gamma_rad", "theta_rad", "q_radps",
                      "u_rad",      "delta_rad",   "zeta",      "nussbaum",  "delta_hat1",
                      "delta_hat2", "delta_hat3",  "w1_norm",   "w2_norm",   "w3_norm"};
  run.series.columns.assign(run.series.names.size(), {});
  for (int k = 0; k <= 5000; ++k) {
    const double t = k * 1e-3;
    const double gd = 0.0523 * std::sin(t);
    const double row[] = {t,    gd,  gd * gain, 0.1,  0.01, 0.3, 0.2, 1.0,
                          -2.0, 0.0, 0.0,       0.01, 0.1,  0.2, 0.3};
    for (std::size_t c = 0; c < run.series.names.size(); ++c)
      run.series.columns[c].push_back(row[c]);
  }
  run.metrics = nlohmann::json{{"scenario", "ex9"},
                               {"law", law},
                               {"complete", true},
                               {"steps", 5001},
                               {"tracking_rms_deg", 0.4331},
                               {"tracking_max_deg", nullptr},
                               {"eval_window_s", {1.0, 5.0}},
                               {"wall_time_s", 1.23456789}};
  run.scenario = {{"name", "ex9"}, {"controller.law", law}, {"run.dt_s", "0.001"}};
  run.scenario_text = "name = \"ex9\"\n";
  return run;
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

}  // namespace

TEST(ReportFormat, Values) {
  EXPECT_EQ(r::format_value(nlohmann::json(20000)), "20000");
  EXPECT_EQ(r::format_value(nlohmann::json(20.0)), "20");
  EXPECT_EQ(r::format_value(nlohmann::json(0.43312)), "0.4331");
  EXPECT_EQ(r::format_value(nlohmann::json(53712.5)), "5.371e+04");
  EXPECT_EQ(r::format_value(nlohmann::json(nullptr)), "n/a");
  EXPECT_EQ(r::format_value(nlohmann::json(true)), "yes");
  EXPECT_EQ(r::format_value(nlohmann::json::parse("[5.0, 20.0]")), "5 – 20");
  EXPECT_EQ(r::format_value(nlohmann::json("completed")), "completed");
}

TEST(ReportPage, TwoRunsOverlaid) {
  const std::vector<r::Run> runs = {make_run("one", "scheme1", 1.0),
                                    make_run("two", "scheme2", 0.9)};
  r::Options options;
  options.max_points = 500;
  const std::string page = r::render_html(runs, options);
  EXPECT_EQ(page.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_EQ(count(page, "<svg"), 4u);
  EXPECT_EQ(count(page, "<script"), 0u);
  EXPECT_EQ(count(page, "http"), 0u);
  EXPECT_EQ(count(page, "src="), 0u);
  EXPECT_EQ(count(page, "href="), 0u);
  // Legends: every panel (2 + 2 + 2 + 4) names both runs.
  EXPECT_EQ(count(page, "<text class=\"legend\" "),
            count(page, " — one</text>") + count(page, " — two</text>") + 1);  // + γ_d
  EXPECT_GE(count(page, " — one</text>"), 10u);
  EXPECT_GE(count(page, " — two</text>"), 10u);
  // Metrics: the values, with the exact one in data-value.
  EXPECT_NE(page.find("data-key=\"tracking_rms_deg\" data-run=\"1\" data-value=\"0.4331\""),
            std::string::npos);
  EXPECT_NE(page.find("data-value=\"1.23456789\" title=\"1.23456789\">1.235</td>"),
            std::string::npos);
  EXPECT_NE(page.find(">n/a</td>"), std::string::npos);
  // The scenario difference: the law only.
  EXPECT_EQ(r::differing_keys(runs), (std::vector<std::string>{"controller.law"}));
  EXPECT_NE(page.find("<table class=\"differences\">"), std::string::npos);
  // Decimated: no polyline has more than max_points points.
  for (auto at = page.find("points=\""); at != std::string::npos;
       at = page.find("points=\"", at + 1)) {
    const auto end = page.find('"', at + 8);
    EXPECT_LE(static_cast<std::size_t>(std::count(page.begin() + static_cast<long>(at),
                                                  page.begin() + static_cast<long>(end), ' ')) +
                  1,
              500u);
  }
}

TEST(ReportPage, OneRunHasNoDifferenceTable) {
  const std::vector<r::Run> runs = {make_run("one", "scheme1", 1.0)};
  const std::string page = r::render_html(runs, {});
  EXPECT_EQ(count(page, "<svg"), 4u);
  EXPECT_EQ(page.find("<table class=\"differences\">"), std::string::npos);
  EXPECT_NE(page.find("<title>Run report: one</title>"), std::string::npos);
}

TEST(ReportFigures, CommandDrawnOnceWhenShared) {
  const std::vector<r::Run> runs = {make_run("one", "scheme1", 1.0),
                                    make_run("two", "scheme2", 0.9)};
  const auto figures = r::make_figures(runs, 1000);
  ASSERT_EQ(figures.size(), 4u);
  const auto& top = figures[0].plot.panels[0];
  ASSERT_EQ(top.series.size(), 3u);  // γ_d once, γ per run
  EXPECT_EQ(top.series[0].label, "γ_d (command)");
  // Degrees on the page: 0.0523 rad amplitude -> about 3 deg.
  const auto& gd = top.series[0].y;
  EXPECT_NEAR(*std::max_element(gd.begin(), gd.end()), 0.0523 * 180 / M_PI, 1e-3);
}
