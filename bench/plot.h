#pragma once

// Small line plots for the benchmark reports, drawn with cairo as SVG and PNG: one or more
// panels stacked vertically sharing the x axis (logarithmic or linear), each with curves and
// optional shaded bands (e.g. the 25-75% range around a median).

#include <string>
#include <vector>

namespace pto::bench {

struct Curve {
  std::string label;
  std::vector<double> x;
  std::vector<double> y;   ///< NaN: no point (the line breaks)
  std::vector<double> lo;  ///< band; empty for none; NaN: no band at that x
  std::vector<double> hi;  ///< band upper edge; +inf is drawn at the top of the panel
};

struct Panel {
  std::string y_label;
  double y_min = 0.0;      ///< NaN: from the data
  double y_max = 0.0;      ///< NaN: from the data
  bool y_percent = false;  ///< tick labels as percentages of 1
  std::vector<Curve> curves;
};

struct Figure {
  std::string title;
  std::string x_label;
  bool log_x = true;
  double x_min = 0.0;
  double x_max = 1.0;
  std::vector<Panel> panels;
  std::string note;  ///< under the plot; lines separated by \n (two fit)
};

/// Writes `<path_prefix>.svg` and `<path_prefix>.png`; false when either fails.
[[nodiscard]] bool writeFigure(const Figure& figure, const std::string& path_prefix);

}  // namespace pto::bench
