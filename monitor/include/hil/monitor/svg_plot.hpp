// A small, pure SVG plot writer for hil-monitor report (docs/monitor-report.md): axes with "nice"
// ticks, a grid, a legend and polylines, stacked panels like the paper's two-part figures.
//
// Why not gnuplot's svg terminal (gnuplot-nox is a dependency already): the report must be one
// self-contained file with nothing fetched, gnuplot's SVG carries an xmlns/xlink and, with mousing,
// a script reference; running it means a child process and temp files per figure, and its output
// cannot be unit-tested piece by piece. Writing the few elements needed here is ~300 lines, is
// deterministic, and every part (ticks, mapping, legend, breaks at non-finite values) has a test.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace hil::monitor::svg {

// Axis ticks: a step of 1, 2 or 5 x 10^k, the range widened to whole steps (like gnuplot's
// autoscale), so tick labels are short round numbers.
struct Ticks {
  double lo = 0, hi = 1, step = 1;
  std::vector<double> values;  // lo, lo + step, ..., hi
  int decimals = 0;            // digits after the point that the step needs
  bool exponent = false;       // labels in %g form (very large or very small magnitudes)
};

// Ticks covering [lo, hi] with about `target` values. A degenerate or non-finite range is widened
// to something drawable (a constant 0 gives [-1, 1]).
Ticks nice_ticks(double lo, double hi, int target = 6);

// A tick label: `decimals` digits, never "-0".
std::string format_tick(double value, const Ticks& ticks);

// Text for XML content and attribute values.
std::string escape(std::string_view text);

// Number of characters (UTF-8 code points, combining marks excluded) for width estimates.
std::size_t display_length(std::string_view text);

struct Series {
  std::string label;
  std::vector<double> x, y;  // same length; a non-finite y breaks the line
  std::string color = "#1f77b4";
  std::string dash;  // SVG stroke-dasharray, empty = solid
  double width = 1.4;
};

struct Panel {
  std::string ylabel;  // with unit, e.g. "γ [deg]"
  std::vector<Series> series;
};

struct Figure {
  std::string xlabel = "t [s]";
  std::vector<Panel> panels;
  int width = 960;
  int plot_height = 210;  // of each panel's plot area
};

// One <svg> element (no xmlns: it is inline in an HTML5 page). `id` prefixes the clip-path ids so
// several figures can live in one page.
std::string render(const Figure& figure, const std::string& id);

}  // namespace hil::monitor::svg
