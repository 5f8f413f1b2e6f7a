// hil-monitor report's SVG plot writer: nice ticks, labels, mapping, legend, breaks.
#include <cmath>
#include <limits>
#include <regex>
#include <set>

#include <gtest/gtest.h>

#include "hil/monitor/svg_plot.hpp"

namespace svg = hil::monitor::svg;

TEST(SvgTicks, RoundStepsCoveringTheRange) {
  const auto t = svg::nice_ticks(0.0, 20.0, 11);
  EXPECT_EQ(t.step, 2.0);
  EXPECT_EQ(t.lo, 0.0);
  EXPECT_EQ(t.hi, 20.0);
  EXPECT_EQ(t.values.size(), 11u);

  const auto a = svg::nice_ticks(-3.07, 2.96, 6);  // a 3 deg sine, slightly overshooting
  EXPECT_EQ(a.step, 2.0);
  EXPECT_EQ(a.lo, -4.0);
  EXPECT_EQ(a.hi, 4.0);

  const auto b = svg::nice_ticks(0.0013, 0.0191, 6);
  EXPECT_DOUBLE_EQ(b.step, 0.005);
  EXPECT_EQ(b.decimals, 3);
  EXPECT_LE(b.lo, 0.0013);
  EXPECT_GE(b.hi, 0.0191);
  for (const double lo : {-7.3, 0.0, 1e-3, 123.0}) {
    for (const double span : {1e-3, 0.7, 5.0, 4e4}) {
      const auto t2 = svg::nice_ticks(lo, lo + span, 6);
      // Covered up to rounding of the last digit (invisible on the page).
      EXPECT_LE(t2.lo, lo + 1e-9 * t2.step);
      EXPECT_GE(t2.hi, lo + span - 1e-9 * t2.step);
      EXPECT_GE(t2.values.size(), 3u);
      EXPECT_LE(t2.values.size(), 12u);
      const double m = t2.step / std::pow(10.0, std::floor(std::log10(t2.step) + 1e-9));
      EXPECT_TRUE(std::fabs(m - 1) < 1e-9 || std::fabs(m - 2) < 1e-9 || std::fabs(m - 5) < 1e-9)
          << t2.step;
    }
  }
}

TEST(SvgTicks, DegenerateAndNonFiniteRanges) {
  const auto zero = svg::nice_ticks(0.0, 0.0);
  EXPECT_LT(zero.lo, 0.0);
  EXPECT_GT(zero.hi, 0.0);
  const auto constant = svg::nice_ticks(5.0, 5.0);
  EXPECT_LT(constant.lo, 5.0);
  EXPECT_GT(constant.hi, 5.0);
  const auto inf = svg::nice_ticks(std::numeric_limits<double>::infinity(),
                                   -std::numeric_limits<double>::infinity());
  EXPECT_EQ(inf.lo, -1.0);
  EXPECT_EQ(inf.hi, 1.0);
}

TEST(SvgTicks, Labels) {
  const auto t = svg::nice_ticks(-1.0, 1.0, 5);  // step 0.5
  EXPECT_EQ(svg::format_tick(-0.5, t), "-0.5");
  EXPECT_EQ(svg::format_tick(1.0, t), "1.0");
  EXPECT_EQ(svg::format_tick(-1e-17, t), "0.0");  // never "-0.0"
  const auto big = svg::nice_ticks(0, 3e7, 6);
  EXPECT_TRUE(big.exponent);
  EXPECT_EQ(svg::format_tick(1e7, big), "1e+07");
  const auto whole = svg::nice_ticks(0, 20, 11);
  EXPECT_EQ(svg::format_tick(14.0, whole), "14");
}

TEST(SvgText, EscapeAndWidth) {
  EXPECT_EQ(svg::escape("a<b & \"c\" 'd'>"), "a&lt;b &amp; &quot;c&quot; &#39;d&#39;&gt;");
  EXPECT_EQ(svg::display_length("γ_d"), 3u);
  EXPECT_EQ(svg::display_length("δ̂1"), 2u);  // combining circumflex takes no width
  EXPECT_EQ(svg::display_length("‖Ŵ1‖"), 4u);
}

namespace {
svg::Figure two_series() {
  svg::Figure f;
  f.width = 600;
  f.plot_height = 200;
  svg::Panel p;
  p.ylabel = "γ [deg]";
  svg::Series a;
  a.label = "run <a>";
  a.x = {0, 5, 10};
  a.y = {0, 1, -1};
  svg::Series b;
  b.label = "run b";
  b.color = "#d62728";
  b.dash = "6 4";
  b.x = {0, 1, 2, 3};
  b.y = {0, std::numeric_limits<double>::quiet_NaN(), 0.5, 0.5};
  p.series = {a, b};
  f.panels = {p, p};
  return f;
}
std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}
}  // namespace

TEST(SvgRender, StructureLegendAndBreaks) {
  const std::string s = svg::render(two_series(), "f1");
  EXPECT_EQ(s.rfind("<svg ", 0), 0u);
  EXPECT_EQ(count(s, "<svg"), 1u);
  EXPECT_EQ(count(s, "</svg>"), 1u);
  EXPECT_EQ(count(s, "http"), 0u);  // no xmlns or any other reference: inline in HTML5
  EXPECT_EQ(count(s, "<clipPath id=\"f1-c0\">"), 1u);
  EXPECT_EQ(count(s, "<clipPath id=\"f1-c1\">"), 1u);
  // Per panel: series a one polyline, series b broken in two by the NaN.
  EXPECT_EQ(count(s, "<polyline"), 6u);
  // Per panel: b's two curve pieces and its legend sample.
  EXPECT_EQ(count(s, "stroke-dasharray=\"6 4\""), 2u * 3u);
  EXPECT_EQ(count(s, ">run &lt;a&gt;</text>"), 2u);
  EXPECT_EQ(count(s, ">run b</text>"), 2u);
  EXPECT_EQ(count(s, ">γ [deg]</text>"), 2u);
  EXPECT_EQ(count(s, ">t [s]</text>"), 1u);  // x title under the last panel only
  EXPECT_NE(s.find(">10</text>"), std::string::npos);
}

TEST(SvgRender, MapsDataToThePlotArea) {
  svg::Figure f;
  f.width = 600;
  f.plot_height = 200;
  svg::Panel p;
  svg::Series a;
  a.x = {0, 10};
  a.y = {-1, 1};  // ticks -1 .. 1: corners of the plot area
  p.series = {a};
  f.panels = {p};
  const std::string s = svg::render(f, "m");
  const std::regex poly("<polyline[^>]*points=\"([0-9.]+),([0-9.]+) ([0-9.]+),([0-9.]+)\"");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(s, m, poly)) << s;
  const std::regex rect(
      "<rect class=\"frame\" x=\"([0-9.]+)\" y=\"([0-9.]+)\" width=\"([0-9.]+)\" "
      "height=\"([0-9.]+)\" fill=\"#fff\"");
  std::smatch rm;
  ASSERT_TRUE(std::regex_search(s, rm, rect)) << s;
  const double left = std::stod(rm[1]), top = std::stod(rm[2]), w = std::stod(rm[3]),
               h = std::stod(rm[4]);
  EXPECT_NEAR(std::stod(m[1]), left, 0.051);
  EXPECT_NEAR(std::stod(m[2]), top + h, 0.051);
  EXPECT_NEAR(std::stod(m[3]), left + w, 0.051);
  EXPECT_NEAR(std::stod(m[4]), top, 0.051);
  EXPECT_EQ(w, 600.0 - 78.0 - 16.0);
  EXPECT_EQ(h, 200.0);
}

TEST(SvgRender, LegendWrapsLongLabelsIntoRows) {
  svg::Figure f;
  f.width = 400;
  svg::Panel p;
  for (int i = 0; i < 6; ++i) {
    svg::Series s;
    s.label = "a fairly long label " + std::to_string(i);
    s.x = {0, 1};
    s.y = {0, 1};
    p.series.push_back(s);
  }
  f.panels = {p};
  const std::string s = svg::render(f, "w");
  // Every legend text starts inside the figure.
  const std::regex text("<text class=\"legend\" x=\"([0-9.]+)\" y=\"([0-9.]+)\"");
  std::set<std::string> rows;
  for (auto it = std::sregex_iterator(s.begin(), s.end(), text); it != std::sregex_iterator();
       ++it) {
    EXPECT_LT(std::stod((*it)[1]), 400.0);
    rows.insert((*it)[2]);
  }
  EXPECT_GE(rows.size(), 3u);
}
