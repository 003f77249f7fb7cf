#include "reports/svg.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>

namespace qwr::reports {
namespace {

// Okabe–Ito colours (distinguishable with colour-vision deficiencies)
constexpr const char* kColors[] = {"#0072B2", "#D55E00", "#009E73", "#CC79A7",
                                   "#E69F00", "#56B4E9", "#000000", "#F0E442"};
// the dash pattern of the k-th round of the colours
constexpr const char* kDashes[] = {"", "7 3", "2 2", "7 2 2 2"};
constexpr const char* kReferenceDashes[] = {"5 4", "1 3", "9 3 1 3"};
constexpr int kMinLegendWidth = 170;
constexpr int kMinPlotWidth = 360;
constexpr int kMarginLeft = 64;
constexpr int kMarginRight = 12;
constexpr int kMarginTop = 30;
constexpr int kMarginBottom = 44;
constexpr int kLegendRow = 16;
constexpr int kCaptionLineHeight = 14;
constexpr double kFontSize = 11;
constexpr double kTitleFontSize = 13;

// advance widths of DejaVu Sans (Book) for ASCII 32..126, in 1/1000 em (from its hmtx table)
constexpr int kAsciiWidths[95] = {
    318, 401, 460, 838, 636, 950, 780, 275, 390, 390, 500, 838, 318, 361,  318, 337, 636, 636, 636,
    636, 636, 636, 636, 636, 636, 636, 337, 337, 838, 838, 838, 531, 1000, 684, 686, 698, 770, 632,
    575, 775, 752, 295, 295, 656, 557, 863, 748, 787, 603, 787, 695, 635,  611, 732, 684, 989, 685,
    611, 685, 390, 337, 390, 838, 500, 500, 613, 635, 550, 635, 615, 352,  635, 634, 278, 278, 579,
    278, 974, 634, 612, 635, 635, 411, 521, 392, 634, 592, 818, 592, 592,  525, 636, 337, 636, 838};

// words of `text` in lines of at most `width` px (a longer word is a line of its own)
std::vector<std::string> Wrap(std::string_view text, double width) {
  std::vector<std::string> lines;
  std::istringstream ss{std::string(text)};
  std::string word, line;
  while (ss >> word) {
    if (!line.empty() && TextWidth(line + ' ' + word, kFontSize) > width) {
      lines.push_back(line);
      line.clear();
    }
    if (!line.empty()) line += ' ';
    line += word;
  }
  if (!line.empty()) lines.push_back(line);
  return lines;
}

// maximal runs of indices where all of `values` are finite
std::vector<std::pair<size_t, size_t>> FiniteSegments(
    size_t n, const std::vector<const std::vector<double>*>& values) {
  std::vector<std::pair<size_t, size_t>> segments;
  size_t start = 0;
  bool open = false;
  for (size_t i = 0; i <= n; ++i) {
    bool ok = i < n;
    for (const auto* v : values) ok = ok && i < v->size() && std::isfinite((*v)[i]);
    if (ok && !open) {
      start = i;
      open = true;
    } else if (!ok && open) {
      segments.emplace_back(start, i);
      open = false;
    }
  }
  return segments;
}

}  // namespace

namespace {

// the length of the well-formed UTF-8 sequence at text[i] (RFC 3629: no overlongs, surrogates
// or code points above U+10FFFF), 0 if there is none
size_t Utf8Length(std::string_view text, size_t i) {
  const auto b = [&](size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned char c = b(i);
  if (c < 0x80) return 1;
  size_t n = 0;
  unsigned lo = 0x80, hi = 0xbf;  // the range of the second byte
  if (c >= 0xc2 && c <= 0xdf) {
    n = 2;
  } else if (c >= 0xe0 && c <= 0xef) {
    n = 3;
    if (c == 0xe0) lo = 0xa0;
    if (c == 0xed) hi = 0x9f;
  } else if (c >= 0xf0 && c <= 0xf4) {
    n = 4;
    if (c == 0xf0) lo = 0x90;
    if (c == 0xf4) hi = 0x8f;
  } else {
    return 0;
  }
  if (i + n > text.size()) return 0;
  if (b(i + 1) < lo || b(i + 1) > hi) return 0;
  for (size_t k = 2; k < n; ++k) {
    if (b(i + k) < 0x80 || b(i + k) > 0xbf) return 0;
  }
  return n;
}

}  // namespace

std::string EscapeXml(std::string_view text) {
  constexpr std::string_view kReplacement = "\xef\xbf\xbd";  // U+FFFD
  std::string out;
  out.reserve(text.size());
  for (size_t i = 0; i < text.size();) {
    const char c = text[i];
    const size_t n = Utf8Length(text, i);
    if (n == 0) {
      // not UTF-8: an XML parser would reject the file
      out += kReplacement;
      ++i;
      continue;
    }
    if (n > 1) {
      out.append(text.substr(i, n));
      i += n;
      continue;
    }
    ++i;
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        // XML 1.0 allows no control character but tab, LF and CR, not even as a reference
        if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n' && c != '\r') {
          out += kReplacement;
        } else {
          out += c;
        }
    }
  }
  return out;
}

std::string FormatNumber(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  if (value == 0.0) return "0";
  const double a = std::fabs(value);
  // whole numbers below 10^7 in full (tick labels such as 20000, table cells such as 1758)
  if (a < 1e7 && value == std::round(value)) return fmt::format("{:.0f}", value);
  if (a >= 1e6 || a < 1e-3) return fmt::format("{:.3g}", value);
  return fmt::format("{:.4g}", value);
}

std::vector<double> NiceTicks(double lo, double hi, int target) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) return {};
  if (hi < lo) std::swap(lo, hi);
  if (hi == lo) return {lo};
  const double raw = (hi - lo) / std::max(target, 1);
  const double base = std::pow(10.0, std::floor(std::log10(raw)));
  double step = base;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * base;
    if (step >= raw) break;
  }
  std::vector<double> ticks;
  for (double t = std::ceil(lo / step - 1e-9) * step; t <= hi + step * 1e-9; t += step) {
    ticks.push_back(std::fabs(t) < step * 1e-9 ? 0.0 : t);
  }
  return ticks;
}

LabelPalette::LabelPalette(std::vector<std::string> labels) : labels_(std::move(labels)) {}

LabelPalette LabelPalette::InOrder(const std::vector<std::string>& labels,
                                   const std::vector<std::string>& preferred) {
  std::vector<std::string> ordered;
  for (const std::string& p : preferred) {
    if (std::find(labels.begin(), labels.end(), p) != labels.end()) ordered.push_back(p);
  }
  for (const std::string& l : labels) {
    if (std::find(ordered.begin(), ordered.end(), l) == ordered.end()) ordered.push_back(l);
  }
  return LabelPalette(std::move(ordered));
}

bool LabelPalette::Has(std::string_view label) const {
  return std::find(labels_.begin(), labels_.end(), label) != labels_.end();
}

std::vector<std::string> LabelPalette::Sorted(const std::vector<std::string>& labels) const {
  return InOrder(labels, labels_).labels();
}

SeriesStyle LabelPalette::Style(std::string_view label) const {
  const auto it = std::find(labels_.begin(), labels_.end(), label);
  if (it == labels_.end()) return {kUnknownLabelColor, ""};
  const size_t k = static_cast<size_t>(it - labels_.begin());
  return {kColors[k % std::size(kColors)], kDashes[(k / std::size(kColors)) % std::size(kDashes)]};
}

SeriesStyle ReferenceStyle(int k) {
  const size_t i = static_cast<size_t>(std::max(k, 0)) % std::size(kReferenceDashes);
  return {"#777777", kReferenceDashes[i]};
}

double TextWidth(std::string_view text, double font_size, bool bold) {
  double em = 0.0;
  for (size_t i = 0; i < text.size();) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c >= 32 && c < 127) {
      em += kAsciiWidths[c - 32] / 1000.0;
      ++i;
      continue;
    }
    // any other character (a multi-byte sequence, or one byte that EscapeXml replaces): 1 em
    em += 1.0;
    i += std::max<size_t>(Utf8Length(text, i), 1);
  }
  return em * font_size * (bold ? 1.1 : 1.0);
}

namespace {

// where a line plot's parts go and what its axes span: the legend column fits its longest
// entry and the plot its title, so that nothing is cut
struct PlotFrame {
  int width = 0, height = 0, legend_width = 0, plot_height = 0;
  double plot_w = 0, plot_h = 0;
  std::vector<std::string> caption;  // wrapped lines
  double x_lo = 0, x_hi = 0, y_lo = 0, y_hi = 0;
  bool has_data = false;

  double Px(double x) const { return kMarginLeft + (x - x_lo) / (x_hi - x_lo) * plot_w; }
  double Py(double y) const { return kMarginTop + (y_hi - y) / (y_hi - y_lo) * plot_h; }
};

void Layout(const PlotSpec& spec, PlotFrame& f) {
  double longest = 0.0;
  for (const Series& s : spec.series) longest = std::max(longest, TextWidth(s.name, kFontSize));
  f.legend_width = std::max(kMinLegendWidth, 8 + 24 + static_cast<int>(longest) + 10);
  const int title_width =
      kMarginLeft + static_cast<int>(TextWidth(spec.title, kTitleFontSize, true)) + kMarginRight;
  f.width = std::max(
      {spec.width, f.legend_width + kMarginLeft + kMarginRight + kMinPlotWidth, title_width});
  const int legend_height = kMarginTop + 10 + kLegendRow * static_cast<int>(spec.series.size());
  f.plot_height = std::max(spec.height, legend_height + kMarginBottom);
  f.caption = Wrap(spec.caption, f.width - 16.0);
  const int caption_height = static_cast<int>(f.caption.size()) * kCaptionLineHeight + 6;
  f.height = f.plot_height + caption_height;
  f.plot_w = f.width - f.legend_width - kMarginLeft - kMarginRight;
  f.plot_h = f.plot_height - kMarginTop - kMarginBottom;
}

// data ranges over lines and bands, then the spec's bounds and padding
void Ranges(const PlotSpec& spec, PlotFrame& f) {
  double x_lo = std::numeric_limits<double>::infinity(), x_hi = -x_lo;
  double y_lo = x_lo, y_hi = -x_lo;
  for (const Series& s : spec.series) {
    for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      x_lo = std::min(x_lo, s.x[i]);
      x_hi = std::max(x_hi, s.x[i]);
      y_lo = std::min(y_lo, s.y[i]);
      y_hi = std::max(y_hi, s.y[i]);
    }
    // the bands as they are drawn (wherever x, lo and hi are finite, whatever y is)
    for (size_t i = 0; i < s.x.size() && i < s.lo.size() && i < s.hi.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.lo[i]) || !std::isfinite(s.hi[i])) continue;
      x_lo = std::min(x_lo, s.x[i]);
      x_hi = std::max(x_hi, s.x[i]);
      y_lo = std::min(y_lo, s.lo[i]);
      y_hi = std::max(y_hi, s.hi[i]);
    }
  }
  f.has_data = std::isfinite(x_lo);
  if (!f.has_data) x_lo = 0, x_hi = 1, y_lo = 0, y_hi = 1;
  if (spec.y_min) y_lo = *spec.y_min;
  if (spec.y_max) y_hi = *spec.y_max;
  if (x_hi == x_lo) x_lo -= 0.5, x_hi += 0.5;
  if (y_hi == y_lo) y_lo -= 0.5, y_hi += 0.5;
  if (!spec.y_min && !spec.y_max) {
    const double pad = 0.05 * (y_hi - y_lo);
    y_lo -= pad;
    y_hi += pad;
  }
  f.x_lo = x_lo;
  f.x_hi = x_hi;
  f.y_lo = y_lo;
  f.y_hi = y_hi;
}

// the frame, grid, ticks and axis labels (and "no data" when there is none)
std::string Axes(const PlotSpec& spec, const PlotFrame& f) {
  std::string out = fmt::format(
      "<rect x=\"{}\" y=\"{}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"none\" "
      "stroke=\"#444\"/>\n",
      kMarginLeft, kMarginTop, f.plot_w, f.plot_h);
  for (double t : NiceTicks(f.x_lo, f.x_hi)) {
    const double x = f.Px(t);
    out += fmt::format(
        "<line x1=\"{0:.1f}\" y1=\"{1}\" x2=\"{0:.1f}\" y2=\"{2:.1f}\" stroke=\"#e4e4e4\"/>"
        "<text x=\"{0:.1f}\" y=\"{3:.1f}\" text-anchor=\"middle\">{4}</text>\n",
        x, kMarginTop, kMarginTop + f.plot_h, kMarginTop + f.plot_h + 14,
        EscapeXml(FormatNumber(t)));
  }
  for (double t : NiceTicks(f.y_lo, f.y_hi)) {
    const double y = f.Py(t);
    out += fmt::format(
        "<line x1=\"{0}\" y1=\"{1:.1f}\" x2=\"{2:.1f}\" y2=\"{1:.1f}\" stroke=\"#e4e4e4\"/>"
        "<text x=\"{3}\" y=\"{4:.1f}\" text-anchor=\"end\">{5}</text>\n",
        kMarginLeft, y, kMarginLeft + f.plot_w, kMarginLeft - 4, y + 4, EscapeXml(FormatNumber(t)));
  }
  out += fmt::format(
      "<text class=\"x-label\" x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">{}</text>\n",
      kMarginLeft + f.plot_w / 2, kMarginTop + f.plot_h + 32, EscapeXml(spec.x_label));
  out += fmt::format(
      "<text class=\"y-label\" transform=\"translate(14,{:.1f}) rotate(-90)\" "
      "text-anchor=\"middle\">{}</text>\n",
      kMarginTop + f.plot_h / 2, EscapeXml(spec.y_label));
  if (!f.has_data) {
    out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">no data</text>\n",
                       kMarginLeft + f.plot_w / 2, kMarginTop + f.plot_h / 2);
  }
  return out;
}

// a series' style: its own, or the colour of its position
SeriesStyle StyleOf(const PlotSpec& spec, size_t k) {
  const Series& s = spec.series[k];
  if (!s.style.color.empty()) return s.style;
  return {kColors[k % std::size(kColors)], ""};
}

std::string DashAttribute(const SeriesStyle& st) {
  return st.dash.empty() ? std::string() : " stroke-dasharray=\"" + st.dash + "\"";
}

// every band, below the lines
std::string Bands(const PlotSpec& spec, const PlotFrame& f) {
  std::string out;
  for (size_t k = 0; k < spec.series.size(); ++k) {
    const Series& s = spec.series[k];
    if (s.lo.empty() || s.hi.empty()) continue;
    const SeriesStyle st = StyleOf(spec, k);
    for (auto [a, b] : FiniteSegments(s.x.size(), {&s.x, &s.lo, &s.hi})) {
      std::string points;
      for (size_t i = a; i < b; ++i)
        points += fmt::format("{:.1f},{:.1f} ", f.Px(s.x[i]), f.Py(s.hi[i]));
      for (size_t i = b; i-- > a;)
        points += fmt::format("{:.1f},{:.1f} ", f.Px(s.x[i]), f.Py(s.lo[i]));
      out +=
          fmt::format("<polygon points=\"{}\" fill=\"{}\" fill-opacity=\"0.2\" stroke=\"none\"/>\n",
                      points, st.color);
    }
  }
  return out;
}

// every line (a single finite point as a dot) and its legend entry
std::string Lines(const PlotSpec& spec, const PlotFrame& f) {
  std::string out;
  for (size_t k = 0; k < spec.series.size(); ++k) {
    const Series& s = spec.series[k];
    const SeriesStyle st = StyleOf(spec, k);
    for (auto [a, b] : FiniteSegments(s.x.size(), {&s.x, &s.y})) {
      std::string points;
      for (size_t i = a; i < b; ++i)
        points += fmt::format("{:.1f},{:.1f} ", f.Px(s.x[i]), f.Py(s.y[i]));
      if (b - a == 1) {
        out += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"2.5\" fill=\"{}\"/>\n",
                           f.Px(s.x[a]), f.Py(s.y[a]), st.color);
      } else {
        out += fmt::format(
            "<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.8\"{}/>\n",
            points, st.color, DashAttribute(st));
      }
    }
    // legend entry
    const double ly = kMarginTop + 10 + static_cast<double>(kLegendRow * k);
    const double lx = f.width - f.legend_width + 8;
    out += fmt::format(
        "<line x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{2:.1f}\" y2=\"{1:.1f}\" stroke=\"{3}\" "
        "stroke-width=\"3\"{7}/><text class=\"legend\" x=\"{4:.1f}\" y=\"{5:.1f}\">{6}</text>\n",
        lx, ly, lx + 18, st.color, lx + 24, ly + 4, EscapeXml(s.name), DashAttribute(st));
  }
  return out;
}

}  // namespace

std::string LinePlotSvg(const PlotSpec& spec) {
  PlotFrame f;
  Layout(spec, f);
  Ranges(spec, f);
  std::string out = fmt::format(
      "<svg class=\"plot\" xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" "
      "viewBox=\"0 0 {0} {1}\" font-family=\"sans-serif\" font-size=\"11\" role=\"img\">\n"
      "<title>{2}</title>\n<rect width=\"{0}\" height=\"{1}\" fill=\"#ffffff\"/>\n",
      f.width, f.height, EscapeXml(spec.title));
  out += fmt::format(
      "<text class=\"title\" x=\"{}\" y=\"18\" font-size=\"13\" font-weight=\"bold\">{}</text>\n",
      kMarginLeft, EscapeXml(spec.title));
  out += Axes(spec, f);
  // bands first, then lines on top
  out += Bands(spec, f);
  out += Lines(spec, f);
  for (size_t i = 0; i < f.caption.size(); ++i) {
    out += fmt::format("<text class=\"caption\" x=\"8\" y=\"{}\" fill=\"#333\">{}</text>\n",
                       f.plot_height + kCaptionLineHeight * static_cast<int>(i) + 4,
                       EscapeXml(f.caption[i]));
  }
  out += "</svg>\n";
  return out;
}

std::string PerformanceProfileSvg(PlotSpec spec) {
  spec.y_min = 0.0;
  spec.y_max = 1.0;
  if (spec.x_label.empty()) spec.x_label = "normalized score \xcf\x84";
  if (spec.y_label.empty()) spec.y_label = "fraction of runs with score > \xcf\x84";
  return LinePlotSvg(spec);
}

}  // namespace qwr::reports
