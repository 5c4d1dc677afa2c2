#include "reports/document.hpp"

#include "reports/gnuplot.hpp"

#include <filesystem>

#include <cmath>
#include <cstdio>

namespace qcd::reports {

std::string html_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string format_number(double v, int significant) {
  if (std::isnan(v)) return "—";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", significant, v);
  return buf;
}

void Document::heading(int level, const std::string& text) { blocks_.push_back({Kind::heading, level, text, {}, {}, {}}); }
void Document::paragraph(const std::string& text) { blocks_.push_back({Kind::paragraph, 0, text, {}, {}, {}}); }
void Document::bullets(const std::vector<std::string>& items) { blocks_.push_back({Kind::bullets, 0, {}, {}, items, {}}); }
void Document::table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows) {
  blocks_.push_back({Kind::table, 0, {}, {}, header, rows});
}
void Document::image(const std::string& relative_path, const std::string& caption) {
  blocks_.push_back({Kind::image, 0, caption, relative_path, {}, {}});
}
void Document::code(const std::string& text) { blocks_.push_back({Kind::code, 0, text, {}, {}, {}}); }
void Document::link(const std::string& target, const std::string& text) {
  blocks_.push_back({Kind::link, 0, text, target, {}, {}});
}

namespace {
std::string md_cell(const std::string& s) {
  std::string out;
  for (char c : s) out += (c == '|') ? std::string("\\|") : std::string(1, c);
  return out;
}
}  // namespace

std::vector<std::pair<std::string, std::string>> report_navigation(const std::string& out_dir) {
  namespace fs = std::filesystem;
  std::vector<std::pair<std::string, std::string>> links = {{"../index.html", "all reports (the index `qcd report` writes)"}};
  std::error_code ec;
  const fs::path spec = fs::path(QCD_DOCS_DIR) / "SPEC.md";
  if (fs::exists(spec, ec)) {
    const fs::path rel = fs::relative(spec, fs::absolute(out_dir, ec), ec);
    if (!ec && !rel.empty()) links.push_back({rel.generic_string(), "the specification (docs/SPEC.md)"});
  }
  return links;
}

std::string Document::markdown() const {
  std::string md = "# " + title_ + "\n\n";
  if (!nav_.empty()) {
    for (std::size_t i = 0; i < nav_.size(); ++i) md += (i ? " · [" : "[") + nav_[i].second + "](" + nav_[i].first + ")";
    md += "\n\n";
  }
  for (const Block& b : blocks_) {
    switch (b.kind) {
      case Kind::heading: md += std::string(std::size_t(b.level + 1), '#') + " " + b.text + "\n\n"; break;
      case Kind::paragraph: md += b.text + "\n\n"; break;
      case Kind::bullets:
        for (const auto& i : b.items) md += "- " + i + "\n";
        md += "\n";
        break;
      case Kind::table: {
        md += "|";
        for (const auto& h : b.items) md.append(" ").append(md_cell(h)).append(" |");
        md += "\n|";
        for (std::size_t i = 0; i < b.items.size(); ++i) md += " --- |";
        md += "\n";
        for (const auto& r : b.rows) {
          md += "|";
          for (const auto& c : r) md.append(" ").append(md_cell(c)).append(" |");
          md += "\n";
        }
        md += "\n";
        break;
      }
      case Kind::image: md += "![" + b.text + "](" + b.target + ")\n\n"; break;
      case Kind::code: md += "```\n" + b.text + "\n```\n\n"; break;
      case Kind::link: md += "[" + b.text + "](" + b.target + ")\n\n"; break;
    }
  }
  return md;
}

std::string Document::html() const {
  std::string h =
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" + html_escape(title_) +
      "</title>\n<style>\nbody{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}\n"
      "table{border-collapse:collapse;margin:1em 0;font-size:0.9em}\n"
      "th,td{border:1px solid #bbb;padding:0.25em 0.6em;text-align:right}\nth{background:#eee}\n"
      "td:first-child,th:first-child{text-align:left}\npre{background:#f4f4f4;padding:0.8em;overflow-x:auto}\n"
      "figure{display:inline-block;vertical-align:top;width:48%;margin:0.5em 1% 1em 0}\n"
      // Two figures a row down to a page 1100 px wide, then one: a figure
      // drawn narrower than about 490 px would shrink its text below 11 px.
      "@media (max-width:1060px){figure{display:block;width:auto;max-width:" +
      std::to_string(kFigureWidth) + "px}}\n"
      "figcaption{font-size:0.85em;color:#555}\nimg{max-width:100%}\n"
      "div.wide{overflow-x:auto}\nnav{font-size:0.85em}\nsummary{cursor:pointer;color:#555;margin:0.5em 0}\n"
      "</style>\n</head>\n<body>\n";
  if (!nav_.empty()) {
    h += "<nav>";
    for (std::size_t i = 0; i < nav_.size(); ++i)
      h += std::string(i ? " · " : "") + "<a href=\"" + html_escape(nav_[i].first) + "\">" + html_escape(nav_[i].second) + "</a>";
    h += "</nav>\n";
  }
  h += "<h1>" + html_escape(title_) + "</h1>\n";
  for (const Block& b : blocks_) {
    switch (b.kind) {
      case Kind::heading: {
        const std::string level = std::to_string(std::min(b.level + 1, 6));
        h.append("<h").append(level).append(">").append(html_escape(b.text)).append("</h").append(level).append(">\n");
        break;
      }
      case Kind::paragraph: h += "<p>" + html_escape(b.text) + "</p>\n"; break;
      case Kind::bullets:
        h += "<ul>\n";
        for (const auto& i : b.items) h += "<li>" + html_escape(i) + "</li>\n";
        h += "</ul>\n";
        break;
      case Kind::table:
        if (b.rows.size() > kFoldedTableRows)
          h += "<details><summary>table of " + std::to_string(b.rows.size()) + " rows (click to show)</summary>\n";
        h += "<div class=\"wide\"><table>\n<thead><tr>";  // a wide table scrolls, the page does not
        for (const auto& c : b.items) h += "<th>" + html_escape(c) + "</th>";
        h += "</tr></thead>\n<tbody>\n";
        for (const auto& r : b.rows) {
          h += "<tr>";
          for (const auto& c : r) h += "<td>" + html_escape(c) + "</td>";
          h += "</tr>\n";
        }
        h += "</tbody>\n</table></div>\n";
        if (b.rows.size() > kFoldedTableRows) h += "</details>\n";
        break;
      case Kind::image:
        h += "<figure><img src=\"" + html_escape(b.target) + "\" alt=\"" + html_escape(b.text) +
             "\"><figcaption>" + html_escape(b.text) + "</figcaption></figure>\n";
        break;
      case Kind::code: h += "<pre>" + html_escape(b.text) + "</pre>\n"; break;
      case Kind::link:
        h += "<p><a href=\"" + html_escape(b.target) + "\">" + html_escape(b.text) + "</a></p>\n";
        break;
    }
  }
  h += "</body>\n</html>\n";
  return h;
}

}  // namespace qcd::reports
