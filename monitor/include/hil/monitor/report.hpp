// hil-monitor report (docs/monitor-report.md): one self-contained HTML page (inline CSS, inline
// SVG, no script, nothing fetched) with the figures of one or several runs, overlaid, in the style
// of Lv et al. (2016) Figures 1-5, the metrics table and the scenario keys in which the runs
// differ.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hil/monitor/report_data.hpp"
#include "hil/monitor/svg_plot.hpp"

namespace hil::monitor::report {

struct Options {
  std::string title;              // empty: made from the labels
  std::size_t max_points = 2000;  // per curve, after min/max decimation
};

// A figure of the page: its number and caption, and the plot.
struct PageFigure {
  std::string id;       // "fig1", ...
  std::string caption;  // says which paper figure it matches
  svg::Figure plot;
};

// The figures for these runs (labels set): Fig. 1/4 flight-path angle and error, Fig. 2 θ and q,
// Fig. 3/4 u and δ, Fig. 5 adaptive quantities. Angles in degrees.
std::vector<PageFigure> make_figures(const std::vector<Run>& runs, std::size_t max_points);

// A metrics.json value as the table shows it: integers whole, other numbers with 4 significant
// digits (printf %.4g), booleans yes/no, null "n/a", [a, b] as "a – b".
std::string format_value(const nlohmann::json& value);

// The scenario keys whose values are not the same in every run (a key missing in a run differs).
std::vector<std::string> differing_keys(const std::vector<Run>& runs);

std::string render_html(const std::vector<Run>& runs, const Options& options);

}  // namespace hil::monitor::report
