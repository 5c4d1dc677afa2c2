#pragma once
/// A report as a sequence of blocks, written both as Markdown and as a
/// self-contained HTML page (SVG images referenced by relative path).
#include <string>
#include <utility>
#include <vector>

namespace qcd::reports {

class Document {
 public:
  explicit Document(std::string title) : title_(std::move(title)) {}

  /// A section heading under the title (h1): level 1 is a section (h2), 2 its subsection (h3).
  void heading(int level, const std::string& text);
  /// Plain text; blank lines separate paragraphs. HTML-escaped in the page.
  void paragraph(const std::string& text);
  void bullets(const std::vector<std::string>& items);
  void table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows);
  /// An image (relative path from the report's folder) with a caption.
  void image(const std::string& relative_path, const std::string& caption);
  void code(const std::string& text);
  /// A link (relative path or URL).
  void link(const std::string& target, const std::string& text);
  /// Links shown above the title (to the index, the spec): (target, text).
  void navigation(std::vector<std::pair<std::string, std::string>> links) { nav_ = std::move(links); }

  std::string markdown() const;
  std::string html() const;
  const std::string& title() const { return title_; }

 private:
  enum class Kind { heading, paragraph, bullets, table, image, code, link };
  struct Block {
    Kind kind;
    int level = 0;
    std::string text, target;
    std::vector<std::string> items;
    std::vector<std::vector<std::string>> rows;
  };
  std::string title_;
  std::vector<Block> blocks_;
  std::vector<std::pair<std::string, std::string>> nav_;
};

/// Tables longer than this many rows are folded in the HTML page
/// (details/summary), so that the page's results stay near its top.
inline constexpr std::size_t kFoldedTableRows = 20;

/// The navigation of a report written to `out_dir`: the index of all reports
/// (../index.html, which `qcd report` writes beside the report folders) and
/// docs/SPEC.md of the source tree this qcd was built from (relative to
/// `out_dir`; left out when it is not there).
std::vector<std::pair<std::string, std::string>> report_navigation(const std::string& out_dir);

/// Escapes &, <, >, " for HTML.
std::string html_escape(const std::string& s);
/// Formats a number for a table: %.4g, "—" for NaN (a missing value).
std::string format_number(double v, int significant = 4);

}  // namespace qcd::reports
