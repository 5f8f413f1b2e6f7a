// The dashboard's history (monitor/include/hil/monitor/serve.hpp): decimation to the display
// rate, the bound in loop time, a new run, "only what is newer", and the embedded page.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <limits>
#include <stdexcept>
#include <string>

#include "hil/monitor/serve.hpp"

namespace {

using hil::monitor::LoopSample;
using hil::monitor::serve::SeriesHistory;
using Added = SeriesHistory::Added;
using json = nlohmann::json;

LoopSample step(std::uint64_t k, double dt = 0.001) {
  LoopSample s;
  s.step = k;
  s.t_s = static_cast<double>(k) * dt;
  s.gamma_rad = 0.01 * static_cast<double>(k);
  s.gamma_d_rad = 0.5;
  return s;
}

TEST(SeriesHistory, KeepsOnePointPerDisplayPeriodAtOneKilohertz) {
  SeriesHistory h(10.0, 50.0);
  int kept = 0;
  for (std::uint64_t k = 0; k < 1000; ++k) kept += h.add(step(k)) == Added::kKept ? 1 : 0;
  EXPECT_EQ(kept, 50);  // steps 0, 20, 40, ... 980
  const json j = json::parse(h.json_since(0, 0));
  ASSERT_EQ(j["count"], 50);
  EXPECT_EQ(j["columns"]["step"][1], 20);
  EXPECT_EQ(j["columns"]["step"][49], 980);
  EXPECT_DOUBLE_EQ(j["columns"]["e_rad"][1].get<double>(), 0.2 - 0.5);
}

TEST(SeriesHistory, IsBoundedInLoopTime) {
  SeriesHistory h(2.0, 50.0);
  for (std::uint64_t k = 0; k <= 10000; ++k) h.add(step(k));
  // t in [8, 10] s at 50 points/s: 101 points.
  EXPECT_EQ(h.size(), 101u);
  const json j = json::parse(h.json_since(0, 0));
  EXPECT_DOUBLE_EQ(j["columns"]["t_s"][0].get<double>(), 8.0);
}

TEST(SeriesHistory, SinceReturnsOnlyNewerPoints) {
  SeriesHistory h(60.0, 100.0);
  for (std::uint64_t k = 0; k < 100; ++k) h.add(step(k));
  const json all = json::parse(h.json_since(0, 0));
  EXPECT_TRUE(all["reset"]);  // epoch 0: a client that knows nothing
  const std::uint64_t next = all["next"], epoch = all["epoch"];
  EXPECT_EQ(next, 10u);
  for (std::uint64_t k = 100; k < 150; ++k) h.add(step(k));
  const json more = json::parse(h.json_since(next, epoch));
  EXPECT_FALSE(more["reset"]);
  EXPECT_EQ(more["from"], 10);
  EXPECT_EQ(more["count"], 5);
  EXPECT_EQ(more["columns"]["step"][0], 100);
  const json none = json::parse(h.json_since(more["next"], epoch));
  EXPECT_EQ(none["count"], 0);
  // A sequence number from the future (another server): everything again.
  EXPECT_TRUE(json::parse(h.json_since(1000, epoch))["reset"]);
}

TEST(SeriesHistory, ANewRunStartsANewHistory) {
  SeriesHistory h(60.0, 50.0);
  for (std::uint64_t k = 0; k < 500; ++k) h.add(step(k));
  const json before = json::parse(h.json_since(0, 0));
  EXPECT_EQ(h.add(step(0)), Added::kNewRun);  // steps start again: another run
  EXPECT_EQ(h.size(), 1u);
  const json after = json::parse(h.json_since(before["next"], before["epoch"]));
  EXPECT_TRUE(after["reset"]);
  EXPECT_NE(after["epoch"], before["epoch"]);
  EXPECT_EQ(after["count"], 1);
}

TEST(SeriesHistory, NonFiniteValuesAreNull) {
  SeriesHistory h(60.0, 50.0);
  LoopSample s = step(0);
  s.gamma_rad = std::numeric_limits<double>::quiet_NaN();
  h.add(s);
  const json j = json::parse(h.json_since(0, 0));
  EXPECT_TRUE(j["columns"]["gamma_rad"][0].is_null());
}

TEST(SeriesHistory, RefusesBadBounds) {
  EXPECT_THROW(SeriesHistory(0.0, 50.0), std::invalid_argument);
  EXPECT_THROW(SeriesHistory(60.0, 0.5), std::invalid_argument);
}

TEST(ServeAssets, ThePageAndDygraphsAreInTheBinary) {
  using hil::monitor::serve::find_asset;
  const auto* index = find_asset("/");
  ASSERT_NE(index, nullptr);
  EXPECT_STREQ(index->path, "/index.html");
  const std::string html(reinterpret_cast<const char*>(index->data), index->size);
  EXPECT_NE(html.find("/dygraph.min.js"), std::string::npos);
  EXPECT_EQ(html.find("http"), std::string::npos);  // no external resource
  const auto* dygraphs = find_asset("/dygraph.min.js");
  ASSERT_NE(dygraphs, nullptr);
  EXPECT_GT(dygraphs->size, 50000u);
  EXPECT_NE(std::string(dygraphs->content_type).find("javascript"), std::string::npos);
  EXPECT_EQ(find_asset("/etc/passwd"), nullptr);
  EXPECT_EQ(find_asset("/../index.html"), nullptr);
}

}  // namespace
