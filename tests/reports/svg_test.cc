// The SVG plots of the report (reports/svg.h): tick values, where lines and bands are drawn,
// how NaN breaks them, fixed axis ranges, an empty plot and escaped text.
#include "reports/svg.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace qwr::reports {
namespace {

int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// the x,y pairs of every <polyline points="..."> of an SVG
std::vector<std::pair<double, double>> PolylinePoints(const std::string& svg) {
  std::vector<std::pair<double, double>> out;
  const std::regex polyline("<polyline points=\"([^\"]*)\"");
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), polyline);
       it != std::sregex_iterator(); ++it) {
    std::istringstream in((*it)[1].str());
    double x = 0, y = 0;
    char comma = 0;
    while (in >> x >> comma >> y) out.emplace_back(x, y);
  }
  return out;
}

PlotSpec OneSeries(std::vector<double> y) {
  PlotSpec spec;
  spec.title = "returns";
  spec.x_label = "env steps";
  spec.y_label = "return";
  Series s;
  s.name = "QWR-LSE";
  for (size_t i = 0; i < y.size(); ++i) s.x.push_back(1000.0 * static_cast<double>(i + 1));
  s.y = std::move(y);
  spec.series.push_back(s);
  return spec;
}

TEST_CASE("Ticks are round steps of 1, 2 or 5 times a power of ten inside the range") {
  const std::vector<double> t = NiceTicks(0, 1, 5);
  REQUIRE(t.size() == 6);
  for (size_t i = 0; i < t.size(); ++i) CHECK(t[i] == Approx(0.2 * static_cast<double>(i)));
  for (const auto& [lo, hi] : {std::pair{-3.7, 12.2}, {0.0, 100000.0}, {0.001, 0.0042}}) {
    const std::vector<double> ticks = NiceTicks(lo, hi);
    INFO(lo << " .. " << hi);
    REQUIRE(ticks.size() >= 2);
    const double step = ticks[1] - ticks[0];
    const double mantissa = step / std::pow(10.0, std::floor(std::log10(step) + 1e-9));
    CHECK((mantissa == Approx(1) || mantissa == Approx(2) || mantissa == Approx(5)));
    for (size_t i = 0; i < ticks.size(); ++i) {
      CHECK(ticks[i] >= lo - 1e-9 * step);
      CHECK(ticks[i] <= hi + 1e-9 * step);
      if (i > 0) CHECK(ticks[i] - ticks[i - 1] == Approx(step));
    }
    // the range is covered to within one step at either end
    CHECK(ticks.front() - lo < step);
    CHECK(hi - ticks.back() < step);
  }
  CHECK(NiceTicks(3, 3) == std::vector<double>{3});
  CHECK(NiceTicks(10, 0) == NiceTicks(0, 10));
  CHECK(NiceTicks(NAN, 1).empty());
}

TEST_CASE("A line plot draws each series inside its box, and a NaN breaks the line") {
  PlotSpec spec = OneSeries({1, 2, 3, 4});
  const std::string whole = LinePlotSvg(spec);
  CHECK(whole.rfind("<svg class=\"plot\"", 0) == 0);
  CHECK(Count(whole, "<polyline ") == 1);
  const auto points = PolylinePoints(whole);
  REQUIRE(points.size() == 4);
  for (const auto& [x, y] : points) {
    CHECK(x >= 0);
    CHECK(x <= spec.width);
    CHECK(y >= 0);
    CHECK(y <= spec.height);
  }
  // x grows left to right, a larger y is drawn higher up
  for (size_t i = 1; i < points.size(); ++i) {
    CHECK(points[i].first > points[i - 1].first);
    CHECK(points[i].second < points[i - 1].second);
  }
  // a NaN splits the line; a point left alone is a dot
  spec.series[0].y[2] = NAN;
  const std::string broken = LinePlotSvg(spec);
  CHECK(Count(broken, "<polyline ") == 1);
  CHECK(Count(broken, "<circle ") == 1);
  CHECK(PolylinePoints(broken).size() == 2);
  spec.series[0].y.push_back(5);
  spec.series[0].x.push_back(5000);
  CHECK(Count(LinePlotSvg(spec), "<polyline ") == 2);
}

TEST_CASE("A band is drawn under its series and a fixed range holds its bounds as ticks") {
  PlotSpec spec = OneSeries({0.2, 0.5, 0.7});
  spec.series[0].lo = {0.1, 0.4, 0.6};
  spec.series[0].hi = {0.3, 0.6, 0.8};
  const std::string svg = LinePlotSvg(spec);
  CHECK(Count(svg, "<polygon ") == 1);
  CHECK(svg.find("<polygon ") < svg.find("<polyline "));
  const std::string profile = PerformanceProfileSvg(OneSeries({0.2, 0.5, 0.7}));
  CHECK(profile.find(">0</text>") != std::string::npos);
  CHECK(profile.find(">1</text>") != std::string::npos);
}

TEST_CASE("A plot without data says so, and every text of a plot is escaped") {
  PlotSpec empty;
  empty.title = "nothing";
  CHECK(LinePlotSvg(empty).find(">no data</text>") != std::string::npos);
  PlotSpec spec = OneSeries({1, 2});
  spec.title = "a <b> & c";
  spec.series[0].name = "x\"y'z";
  spec.caption = "<script>";
  const std::string svg = LinePlotSvg(spec);
  CHECK(svg.find("a &lt;b&gt; &amp; c") != std::string::npos);
  CHECK(svg.find("x&quot;y&#39;z") != std::string::npos);
  CHECK(svg.find("<script>") == std::string::npos);
}

}  // namespace
}  // namespace qwr::reports
