// The report's document model: shown cells, a table (shown on the page and written as its CSV),
// Markdown escaping and the document itself (index.html and report.md side by side, plus the
// files written beside them). Independent of what the report computes.
#ifndef QWR_REPORTS_DOCUMENT_H_
#define QWR_REPORTS_DOCUMENT_H_

#include <cstdint>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "reports/statistics.h"

namespace qwr::reports {

// shown cells: compact numbers (cells.h); "—" for what cannot be shown
inline std::string Txt(std::string s) { return s; }
inline std::string Int(int64_t v) { return std::to_string(v); }
// "[lo, hi]", or "—" when either end is NaN
std::string Bracket(double lo, double hi);
// "point [lo, hi]", or "—" when the point is NaN
std::string WithCi(const Estimate& e);

// A table shown on the page and written as <id>.csv: the page shows compact cells with ± and
// intervals, the CSV has ASCII snake_case headers and one value per column.
struct Table {
  std::string id;  // file stem of the CSV
  std::string title;
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> csv_columns;
  std::vector<std::vector<std::string>> csv_rows;  // every row (the page may show fewer)
  bool no_csv = false;                             // the page only (its CSV is written another way)
};

// Text as Markdown shows it: markup characters escaped, newlines as spaces, no raw control
// character.
std::string MdEscape(const std::string& s);

// The document being written: HTML and Markdown side by side, plus files.
class Document {
 public:
  explicit Document(std::filesystem::path dir) : dir_(std::move(dir)) {}

  void Heading(int level, const std::string& text, const std::string& anchor = "");
  void Paragraph(const std::string& text, const std::string& css_class = "");
  void Preformatted(const std::string& text);
  // renders the table and writes <id>.csv (rows of several calls with the same id are appended)
  void AddTable(const Table& t);
  // inline in HTML; a file beside report.md
  void AddPlot(const std::string& svg, const std::string& stem, const std::string& title);
  // an animated WebP written as videos/<stem>.webp (the stem made a file name), shown with its
  // caption (HTML: an <img>, which browsers animate; Markdown: an image link); returns its path
  // inside the folder
  std::string AddClip(const std::string& stem, const std::string& webp, const std::string& alt,
                      const std::string& caption);
  void Warning(const std::string& text);
  // text appended to <id>.csv as it is
  void RawCsv(const std::string& id, const std::string& text) { csv_[id] += text; }
  // a file beside report.md (not linked from the page)
  void RawFile(const std::string& name, const std::string& text) {
    files_.emplace_back(name, text);
  }

  // writes index.html, report.md, the files and the CSVs into the folder (created if missing);
  // returns their paths, index.html first. Throws core::RuntimeError on I/O failure.
  std::vector<std::string> Write(const std::string& title);

 private:
  std::string HtmlPage(const std::string& title) const;

  std::filesystem::path dir_;
  std::string html_;
  std::string md_;
  std::map<std::string, std::string> csv_;
  std::vector<std::pair<std::string, std::string>> files_;
  std::set<std::string> plot_names_;
};

}  // namespace qwr::reports

#endif  // QWR_REPORTS_DOCUMENT_H_
