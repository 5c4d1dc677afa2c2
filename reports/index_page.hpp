#pragma once
/// The top-level page that `qcd report` writes: a link and a one-line verdict
/// per report folder. Returns text; the caller writes it.
#include <string>
#include <vector>

namespace qcd::reports {

struct IndexEntry {
  std::string title;        ///< e.g. "Reproduction of the seed paper"
  std::string target;       ///< relative link, e.g. "reproduction/index.html"
  std::string description;  ///< one line
  std::string command;      ///< the command that wrote it, e.g. "qcd design"
  std::string case_name;    ///< the case it is of, e.g. "paper_robust_short"
};

/// A self-contained HTML page linking `entries`.
std::string top_index_html(const std::vector<IndexEntry>& entries);

}  // namespace qcd::reports
