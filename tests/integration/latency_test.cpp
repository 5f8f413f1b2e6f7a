// hil-latency --role both with a small sample count: exits 0, prints its numbers, writes its JSON.
// Run inside `unshare -n`.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "child_process.hpp"
#include "hil/common/dds/domain.hpp"
#include "shm_janitor.hpp"

using namespace std::chrono_literals;

namespace {

struct Case {
  const char* name;
  std::vector<std::string> extra;
};

void PrintTo(const Case& c, std::ostream* out) {
  *out << c.name;
}

class latency_probe : public ::testing::TestWithParam<Case> {};

std::string slurp(const std::string& path) {
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}

}  // namespace

TEST_P(latency_probe, BothRolesExitZeroAndReportTheNumbers) {
  hil::testing::ShmJanitor janitor;
  const std::string stem = ::testing::TempDir() + "hil-latency-" + std::to_string(getpid());
  std::vector<std::string> args = {
      HIL_LATENCY, "--role",       "both",
      "--samples", "300",          "--warmup",
      "30",        "--domain",     std::to_string(hil::common::dds::domain_id_for_this_process()),
      "--json",    stem + ".json", "--log-level",
      "warn"};
  args.insert(args.end(), GetParam().extra.begin(), GetParam().extra.end());
  hil::testing::ChildProcess probe(args, stem + ".out");
  ASSERT_TRUE(probe.started());
  ASSERT_TRUE(probe.wait_for_exit(60s)) << "hil-latency did not finish within 60 s";
  EXPECT_EQ(probe.exit_status(), 0);
  const std::string out = slurp(stem + ".out");
  std::printf("%s", out.c_str());
  EXPECT_NE(out.find("one-way latency [us]"), std::string::npos);
  EXPECT_NE(out.find("round trip [us]"), std::string::npos);
  const auto json = nlohmann::json::parse(slurp(stem + ".json"));
  EXPECT_EQ(json.at("received").get<int>(), 300);
  EXPECT_EQ(json.at("lost").get<int>(), 0);
  const auto& one_way = json.at("one_way_us");
  EXPECT_GT(one_way.at("min").get<double>(), 0.0);
  EXPECT_LE(one_way.at("median").get<double>(), one_way.at("p99").get<double>());
  EXPECT_LE(one_way.at("p99").get<double>(), one_way.at("max").get<double>());
  // One-way is the round trip halved by construction (the tool says so): nothing to compare. The
  // round trip's own summary must hold together and count every sample.
  const auto& round_trip = json.at("round_trip_us");
  EXPECT_EQ(round_trip.at("count").get<int>(), 300);
  EXPECT_GT(round_trip.at("min").get<double>(), 0.0);
  EXPECT_LE(round_trip.at("min").get<double>(), round_trip.at("median").get<double>());
  EXPECT_LE(round_trip.at("median").get<double>(), round_trip.at("p99").get<double>());
  EXPECT_LE(round_trip.at("p99").get<double>(), round_trip.at("max").get<double>());
  std::remove((stem + ".out").c_str());
  std::remove((stem + ".json").c_str());
}

INSTANTIATE_TEST_SUITE_P(Paths, latency_probe,
                         ::testing::Values(Case{"shm_listener", {"--shm"}},
                                           Case{"udp_waitset", {"--no-shm", "--mode", "waitset"}}),
                         [](const auto& param_info) { return std::string(param_info.param.name); });
