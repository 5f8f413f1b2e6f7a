// describe_scenario_difference (hil/scenario/scenario.hpp): the first difference between two
// canonical scenario texts, the message a node (Fast DDS or Cyclone) gives when it refuses a run
// whose scenario is not its own.
#include <gtest/gtest.h>

#include <string>

#include "hil/scenario/scenario.hpp"

namespace {

using hil::common::describe_scenario_difference;
using hil::common::parse_scenario;
using hil::common::to_toml;

TEST(ScenarioDifference, EqualTextsHaveNone) {
  const std::string text = to_toml(hil::common::Scenario{});
  EXPECT_EQ(describe_scenario_difference(text, text), "");
}

TEST(ScenarioDifference, NamesTheFirstChangedKeyWithBothValues) {
  const std::string mine = to_toml(parse_scenario("[controller.dsc]\nk1 = 20.0\n", "mine.toml"));
  const std::string run = to_toml(parse_scenario("[controller.dsc]\nk1 = 21.0\n", "run.toml"));
  EXPECT_EQ(describe_scenario_difference(mine, run), "controller.dsc.k1: mine 20.0, run 21.0");
}

TEST(ScenarioDifference, ListsOfTablesAreKeyedByIndex) {
  const std::string one = "[[disturbance.d_w]]\nkind = \"constant\"\namplitude = 0.1\n";
  const std::string mine = to_toml(parse_scenario(one, "mine.toml"));
  const std::string run = to_toml(
      parse_scenario(one + "[[disturbance.d_w]]\nkind = \"constant\"\namplitude = 0.2\n", "run"));
  EXPECT_EQ(describe_scenario_difference(mine, run),
            "disturbance.d_w[1].kind: absent from mine, run "
            "\"constant\"");
  EXPECT_EQ(describe_scenario_difference(run, mine),
            "disturbance.d_w[1].kind: mine \"constant\", absent from the run's");
}

TEST(ScenarioDifference, TextsThatDifferOnlyOutsideKeyedLines) {
  // A comment is not a key: the texts differ, no key does.
  EXPECT_EQ(describe_scenario_difference("# a\nname = \"x\"\n", "# b\nname = \"x\"\n"),
            "the scenario texts differ");
}

}  // namespace
