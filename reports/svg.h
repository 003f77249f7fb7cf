// Small self-contained SVG plots for the report: line plots with shaded bands, legend, axes with
// ticks, title and caption; all text is XML-escaped. No scripts, no external references.
#ifndef QWR_REPORTS_SVG_H_
#define QWR_REPORTS_SVG_H_

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace qwr::reports {

// One line of a plot; NaN values break the line (and the band) into segments.
struct Series {
  std::string name;
  std::vector<double> x;
  std::vector<double> y;
  std::vector<double> lo;  // band; empty: no band
  std::vector<double> hi;
};

// What to draw.
struct PlotSpec {
  std::string title;
  std::string x_label;
  std::string y_label;
  std::string caption;  // printed under the plot, wrapped
  std::vector<Series> series;
  std::optional<double> y_min;  // fixed axis range; unset: from the data
  std::optional<double> y_max;
  int width = 720;   // total width in px (plot area plus legend)
  int height = 380;  // total height in px, caption below included
};

// `text` with & < > " ' replaced by entities (valid in XML and HTML text and attributes), and
// every control character but tab, LF and CR, and every byte that is not well-formed UTF-8,
// replaced by U+FFFD: the result is always well-formed XML character data.
std::string EscapeXml(std::string_view text);

// A compact number for labels: whole numbers below 10^7 in full, else up to 4 significant
// digits (1.235e+07 style for large or tiny values).
std::string FormatNumber(double value);

// Round tick values covering [lo, hi] (about `target` of them, steps 1, 2 or 5 × 10^k).
std::vector<double> NiceTicks(double lo, double hi, int target = 5);

// An <svg> element (class "plot") with one line and band per series.
std::string LinePlotSvg(const PlotSpec& spec);

// A performance-profile plot: y fixed to [0, 1], x labelled with tau.
std::string PerformanceProfileSvg(PlotSpec spec);

}  // namespace qwr::reports

#endif  // QWR_REPORTS_SVG_H_
