// Small self-contained SVG plots for the report: line plots with shaded bands, legend, axes with
// ticks, title and caption; all text is XML-escaped. No scripts, no external references.
//
// Layout: no text is cut. Text widths are estimated from DejaVu Sans (TextWidth); the legend
// column is as wide as the longest legend entry, the plot as wide as the title, and captions are
// wrapped to the plot's width. Colours: a report gives every series of a label the style of one
// LabelPalette, so that a label has the same colour in every figure.
#ifndef QWR_REPORTS_SVG_H_
#define QWR_REPORTS_SVG_H_

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace qwr::reports {

// How a series is drawn: its colour and its SVG stroke-dasharray (empty: solid).
struct SeriesStyle {
  std::string color;
  std::string dash;
  bool operator==(const SeriesStyle&) const = default;
};

// One line of a plot; NaN values break the line (and the band) into segments.
struct Series {
  std::string name;  // the legend entry
  std::vector<double> x;
  std::vector<double> y;
  std::vector<double> lo;  // band; empty: no band
  std::vector<double> hi;
  SeriesStyle style;  // empty colour: the palette colour of the series' position in the plot
};

// The one mapping from labels to styles that every figure of a report uses. The k-th label gets
// Okabe–Ito colour k mod 8 (distinguishable with colour-vision deficiencies), solid for the first
// eight labels, then dashed, then dotted, and so on.
class LabelPalette {
 public:
  LabelPalette() = default;
  // the labels in the order they take the colours
  explicit LabelPalette(std::vector<std::string> labels);
  // `labels`, those named in `preferred` first in its order, then the others in their own order
  static LabelPalette InOrder(const std::vector<std::string>& labels,
                              const std::vector<std::string>& preferred);

  bool Has(std::string_view label) const;
  // `labels` in the palette's order (those it does not hold last, in their own order)
  std::vector<std::string> Sorted(const std::vector<std::string>& labels) const;
  // the style of `label`; a label the palette does not hold is drawn in kUnknownLabelColor
  SeriesStyle Style(std::string_view label) const;
  const std::vector<std::string>& labels() const { return labels_; }

 private:
  std::vector<std::string> labels_;
};
inline constexpr const char* kUnknownLabelColor = "#555555";

// The style of the k-th reference line of a plot (a threshold or a reference value, not a
// label): grey, dashed, with a different dash pattern for each k.
SeriesStyle ReferenceStyle(int k);

// The width in px of `text` in a sans-serif font of `font_size` px: DejaVu Sans advance widths
// (the default sans-serif of Debian, wider than Arial or Helvetica) for ASCII, 1 em for every
// other character, times `bold` ? 1.1 : 1 (DejaVu Sans Bold is at most 10 % wider).
double TextWidth(std::string_view text, double font_size, bool bold = false);

// What to draw.
struct PlotSpec {
  std::string title;
  std::string x_label;
  std::string y_label;
  std::string caption;  // printed under the plot, wrapped
  std::vector<Series> series;
  std::optional<double> y_min;  // fixed axis range; unset: from the data
  std::optional<double> y_max;
  int width = 720;   // total width in px (plot area plus legend), widened to fit legend and title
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

// An <svg> element (class "plot") with one line and band per series. Its text elements carry the
// classes title, x-label, y-label, legend and caption.
std::string LinePlotSvg(const PlotSpec& spec);

// A performance-profile plot: y fixed to [0, 1], x labelled with tau.
std::string PerformanceProfileSvg(PlotSpec spec);

}  // namespace qwr::reports

#endif  // QWR_REPORTS_SVG_H_
