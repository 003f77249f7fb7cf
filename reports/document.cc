// The document model: cells, Markdown escaping, and index.html and report.md written side by side.
#include "reports/document.h"

#include <fmt/format.h>

#include <cctype>
#include <cmath>
#include <system_error>

#include "core/error.h"
#include "core/serialize.h"
#include "core/strings.h"
#include "reports/svg.h"

namespace qwr::reports {
namespace {

namespace fs = std::filesystem;
using core::CsvLine;

std::string SafeFileName(const std::string& s) {
  std::string out;
  for (char c : s) out += std::isalnum(static_cast<unsigned char>(c)) || c == '-' ? c : '_';
  return out.empty() ? std::string("x") : out;
}

}  // namespace

std::string Bracket(double lo, double hi) {
  if (std::isnan(lo) || std::isnan(hi)) return "—";
  return fmt::format("[{}, {}]", FormatNumber(lo), FormatNumber(hi));
}

std::string WithCi(const Estimate& e) {
  if (std::isnan(e.point)) return "—";
  return FormatNumber(e.point) + " " + Bracket(e.lo, e.hi);
}

std::string MdEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|' || c == '\\' || c == '*' || c == '_' || c == '`' || c == '<' || c == '[') {
      out += '\\';
    }
    if (c == '\n') {
      out += ' ';
    } else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
      out += core::TerminalSafe(std::string_view(&c, 1));  // no raw control character
    } else {
      out += c;
    }
  }
  return out;
}

void Document::Heading(int level, const std::string& text, const std::string& anchor) {
  html_ += fmt::format("<h{0}{2}>{1}</h{0}>\n", level, EscapeXml(text),
                       anchor.empty() ? "" : " id=\"" + EscapeXml(anchor) + "\"");
  md_ += std::string(static_cast<size_t>(level), '#') + " " + MdEscape(text) + "\n\n";
}

void Document::Paragraph(const std::string& text, const std::string& css_class) {
  html_ += fmt::format("<p{}>{}</p>\n", css_class.empty() ? "" : " class=\"" + css_class + "\"",
                       EscapeXml(text));
  md_ += MdEscape(text) + "\n\n";
}

void Document::Preformatted(const std::string& text) {
  html_ += "<pre>" + EscapeXml(text) + "</pre>\n";
  md_ += "```\n" + text + (text.empty() || text.back() != '\n' ? "\n" : "") + "```\n\n";
}

void Document::AddTable(const Table& t) {
  if (!t.no_csv) {
    std::string& csv = csv_[t.id];
    if (csv.empty()) csv = CsvLine(t.csv_columns);
    for (const auto& fields : t.csv_rows) csv += CsvLine(fields);
  }
  if (t.rows.empty()) {
    Paragraph(t.title + ": no rows.", "note");
    return;
  }
  html_ += "<table>\n<caption>" + EscapeXml(t.title) + "</caption>\n<thead><tr>";
  for (const auto& c : t.columns) html_ += "<th>" + EscapeXml(c) + "</th>";
  html_ += "</tr></thead>\n<tbody>\n";
  md_ += "**" + MdEscape(t.title) + "**\n\n|";
  for (const auto& c : t.columns) md_ += " " + MdEscape(c) + " |";
  md_ += "\n|";
  for (size_t i = 0; i < t.columns.size(); ++i) md_ += " --- |";
  md_ += "\n";
  for (const std::vector<std::string>& row : t.rows) {
    html_ += "<tr>";
    md_ += "|";
    for (const auto& cell : row) {
      html_ += "<td>" + EscapeXml(cell) + "</td>";
      md_ += " " + MdEscape(cell) + " |";
    }
    html_ += "</tr>\n";
    md_ += "\n";
  }
  html_ += "</tbody>\n</table>\n";
  md_ += "\n";
}

void Document::AddPlot(const std::string& svg, const std::string& stem, const std::string& title) {
  std::string name = SafeFileName(stem);
  for (int k = 2; plot_names_.count(name); ++k) name = SafeFileName(stem) + "_" + std::to_string(k);
  plot_names_.insert(name);
  html_ += "<figure>" + svg + "</figure>\n";
  md_ += "![" + MdEscape(title) + "](" + name + ".svg)\n\n";
  files_.emplace_back(name + ".svg", svg);
}

std::string Document::AddClip(const std::string& stem, const std::string& webp,
                              const std::string& alt, const std::string& caption) {
  const std::string name = "videos/" + SafeFileName(stem) + ".webp";
  html_ +=
      "<figure style=\"display:inline-block;width:min-content;vertical-align:top;margin:0.5em 1em "
      "0.5em 0\">"
      "<img src=\"" +
      EscapeXml(name) + "\" alt=\"" + EscapeXml(alt) + "\"><figcaption>" + EscapeXml(caption) +
      "</figcaption></figure>\n";
  md_ += "![" + MdEscape(alt) + "](" + name + ")\n\n" + MdEscape(caption) + "\n\n";
  files_.emplace_back(name, webp);
  return name;
}

void Document::Warning(const std::string& text) {
  html_ += "<p class=\"warning\">" + EscapeXml(text) + "</p>\n";
  md_ += "> **" + MdEscape(text) + "**\n\n";
}

std::vector<std::string> Document::Write(const std::string& title) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) {
    throw core::RuntimeError(
        fmt::format("cannot create report directory '{}': {}", dir_.string(), ec.message()));
  }
  std::vector<std::string> written;
  auto put = [&](const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    if (name.find('/') != std::string::npos) fs::create_directories(p.parent_path(), ec);
    core::WriteFileAtomic(p.string(), text);
    written.push_back(p.string());
  };
  put("index.html", HtmlPage(title));
  put("report.md", md_);
  for (const auto& [name, text] : files_) put(name, text);
  for (const auto& [id, text] : csv_) put(id + ".csv", text);
  return written;
}

std::string Document::HtmlPage(const std::string& title) const {
  return "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" +
         EscapeXml(title) +
         "</title>\n<style>\n"
         "body{font-family:sans-serif;max-width:1150px;margin:1em auto;padding:0 1em;"
         "color:#222;line-height:1.4}\n"
         "table{border-collapse:collapse;margin:0.6em 0 1.2em;font-size:13px}\n"
         "caption{text-align:left;font-weight:bold;padding:0.3em 0}\n"
         "th,td{border:1px solid #ccc;padding:2px 7px;text-align:left;vertical-align:top}\n"
         "th{background:#f0f0f0}\ntr:nth-child(even) td{background:#fafafa}\n"
         "figure{margin:0.5em 0}\npre{background:#f6f6f6;padding:0.5em;overflow-x:auto;"
         "font-size:12px}\n.note{color:#555;font-style:italic}\n"
         ".warning{background:#fff3cd;border:1px solid #e0c060;padding:0.6em}\n"
         "</style>\n</head>\n<body>\n" +
         html_ + "</body>\n</html>\n";
}

}  // namespace qwr::reports
