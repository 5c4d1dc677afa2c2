#include "reports/index_page.hpp"

#include "reports/document.hpp"

namespace qcd::reports {

std::string top_index_html(const std::vector<IndexEntry>& entries) {
  std::string h = "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>qcd reports</title>\n"
                  "<style>body{font-family:sans-serif;max-width:60em;margin:2em auto;}li{margin:0.5em 0;}</style>"
                  "</head><body>\n<h1>qcd reports</h1>\n<ul>\n";
  for (const auto& e : entries)
  {
    // Each entry names its command and case (issue 35: two entries read
    // "Certified design", two "Monte Carlo", with no case).
    std::string name = e.title;
    if (!e.case_name.empty()) name += ", case " + e.case_name;
    std::string how = e.command;
    h += "<li><a href=\"" + html_escape(e.target) + "\">" + html_escape(name) + "</a>" +
         (how.empty() ? std::string() : " <code>" + html_escape(how) + "</code>") + " — " + html_escape(e.description) +
         "</li>\n";
  }
  if (entries.empty()) h += "<li>no reports yet</li>\n";
  h += "</ul>\n</body></html>\n";
  return h;
}

}  // namespace qcd::reports
