// `qcd report --out DIR REPORT_DIR…` (issue 19): the top index that links
// report folders written by other commands, each with its one-line verdict
// read from the folder's result file. No other command writes outside its
// own --out; this one writes DIR/index.html only.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/commands.hpp"
#include "app/csv.hpp"
#include "app/errors.hpp"
#include "reports/document.hpp"
#include "reports/index_page.hpp"

namespace qcd::app {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using reports::format_number;

json read_json(const fs::path& file) {
  std::ifstream in(file);
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    throw InputError(file.string() + ": not a readable result file (" + e.what() + ")");
  }
}

std::string percent(double v) { return format_number(100.0 * v, 3) + " %"; }

/// The result files a report folder may hold, in the order they are looked for.
const char* const kResultFiles[] = {"design.json",      "certificate.json", "falsification.json", "reproduction.json",
                                    "bounds.json",      "identification.json", "synthesis.json", "montecarlo.json"};

/// The command that writes a result file.
std::string command_of(const std::string& file) {
  static const std::pair<const char*, const char*> kCommands[] = {
      {"design.json", "qcd design"},         {"certificate.json", "qcd certify"},
      {"falsification.json", "qcd falsify"}, {"reproduction.json", "qcd reproduce"},
      {"bounds.json", "qcd bound"},          {"identification.json", "qcd identify"},
      {"synthesis.json", "qcd synthesize"},  {"montecarlo.json", "qcd montecarlo"}};
  for (const auto& [f, c] : kCommands)
    if (file == f) return c;
  return "qcd";
}

/// The case a report is of (issue 35: two entries read "Certified design"):
/// the stem of the case file the result names (inputs.case or case), else the name in
/// the report page's title ("Bound — paper_box"), else the folder's name.
std::string case_of(const json& j, const fs::path& dir) {
  const json* c = nullptr;
  if (j.is_object() && j.contains("inputs") && j["inputs"].is_object() && j["inputs"].contains("case"))
    c = &j["inputs"]["case"];
  else if (j.is_object() && j.contains("case"))
    c = &j["case"];
  if (c && c->is_string() && !c->get<std::string>().empty()) return fs::path(c->get<std::string>()).stem().string();
  // reproduction.json: one row per published table cell, of the seed's Tables 3 and 4.
  if (j.is_array() && !j.empty() && j[0].is_object() && j[0].contains("table") && j[0].contains("seed"))
    return "seed Tables 3 and 4";
  std::ifstream in(dir / "index.html");
  std::string page;
  std::getline(in, page, '\0');
  const std::size_t open = page.find("<title>"), close = page.find("</title>");
  if (open != std::string::npos && close != std::string::npos && close > open) {
    const std::string title = page.substr(open + 7, close - open - 7);
    const std::string dash = " — ";
    const std::size_t at = title.rfind(dash);
    if (at != std::string::npos) return title.substr(at + dash.size());
  }
  return dir.filename().string();
}

/// Title and verdict of a report folder from the result file it holds (read once).
reports::IndexEntry describe(const fs::path& dir) {
  std::string file;
  for (const char* f : kResultFiles)
    if (fs::exists(dir / f)) {
      file = f;
      break;
    }
  if (file.empty())
    throw InputError(dir.string() + ": no qcd result file (design.json, certificate.json, falsification.json, "
                                    "reproduction.json, bounds.json, identification.json, synthesis.json or "
                                    "montecarlo.json)");
  const json j = read_json(dir / file);
  reports::IndexEntry e;
  e.command = command_of(file);
  e.case_name = case_of(j, dir);
  if (file == "design.json") {
    e.title = "Certified design";
    e.description = j.value("status", std::string("?"));
    if (j.contains("binding") && j["binding"].is_string()) e.description += " — " + j["binding"].get<std::string>();
    const std::size_t n = j.value("rounds", json::array()).size();
    e.description += " (" + std::to_string(n) + (n == 1 ? " round)" : " rounds)");
  } else if (file == "certificate.json") {
    e.title = "Certificate";
    e.description = "verdict " + j.value("verdict", std::string("?"));
    if (j.contains("volume_by_form"))
      e.description += "; energy form holds on " + percent(j["volume_by_form"]["energy"].value("holds", 0.0)) +
                       " of P, seed form on " + percent(j["volume_by_form"]["seed"].value("holds", 0.0));
    if (j.contains("tilt_feasibility") && j["tilt_feasibility"].is_object() &&
        j["tilt_feasibility"].contains("feasible"))
      e.description += j["tilt_feasibility"]["feasible"].get<bool>() ? "; tilt limit: room for the switching gains"
                                                                     : "; tilt limit: no gains can hold";
  } else if (file == "montecarlo.json") {
    e.title = "Monte Carlo";
    e.description = std::to_string(j.value("runs_flown", 0L)) + " runs";
    for (const auto& [name, q] : j["requirements"].items())
      e.description += "; " + name + " P(fail) " +
                       (q["probability"].is_number() ? format_number(q["probability"].get<double>(), 3) : std::string("—")) +
                       " [" + format_number(q["ci95"][0].get<double>(), 3) + ", " +
                       format_number(q["ci95"][1].get<double>(), 3) + "]";
    if (j.value("partial", false)) e.description += " (PARTIAL)";
  } else if (file == "falsification.json") {
    e.title = "Falsification";
    std::vector<std::string> broken;
    std::size_t n = 0;
    for (const auto& [name, q] : j["requirements"].items()) {
      ++n;
      if (q.value("counterexample", false)) broken.push_back(name);
    }
    std::string list;
    for (const auto& b : broken) list += (list.empty() ? "" : ", ") + b;
    e.description = broken.empty() ? "no counterexample to " + std::to_string(n) + " requirements"
                                   : "counterexamples to " + std::to_string(broken.size()) + " of " +
                                         std::to_string(n) + " requirements (" + list + ")";
    e.description += " in " + std::to_string(j.value("simulations", 0L)) + " simulations";
  } else if (file == "reproduction.json") {
    e.title = "Reproduction of the seed paper";
    std::size_t ours = 0;
    for (const auto& c : j) ours += !c["ours"].is_null();
    e.description = std::to_string(j.size()) + " published table cells, " + std::to_string(ours) +
                    " with our value beside the seed's (SPEC §9 deviations listed)";
  } else if (file == "bounds.json") {
    e.title = "Worst-case disturbance bound";
    std::string list;
    for (const auto& [ch, c] : j["channels"].items())
      list += (list.empty() ? "" : ", ") + ch + " ≤ " + format_number(c.value("upper", 0.0), 4);
    e.description = "d⁺ " + list;
  } else if (file == "identification.json") {
    e.title = "Identification";
    int free = 0, identified = 0;
    for (const auto& [name, p] : j["parameters"].items()) {
      if (p.value("held", false)) continue;
      ++free;
      identified += p.value("identifiable", false) && p["std"].is_number();
    }
    const std::size_t logs = j.contains("logs") ? j["logs"].size() : 1;
    e.description = std::to_string(identified) + " of " + std::to_string(free) + " free parameters identified from " +
                    std::to_string(logs) + (logs == 1 ? " log" : " logs") + " (" + j.value("status", std::string("?")) + ")";
    if (j.contains("validation")) {
      // Held-out prediction: on how many rate signals the fitted set beats holding the rates.
      int better = 0, total = 0;
      for (const auto& v : j["validation"])
        for (const char* sig : {"gyro_x", "gyro_y", "gyro_z"}) {
          const auto& f = v["rms"]["fitted"][sig];
          const auto& h = v["rms"]["hold"][sig];
          if (!f.is_number() || !h.is_number()) continue;
          ++total;
          better += f.get<double>() < h.get<double>();
        }
      e.description += "; on held-out data the fit predicts " + std::to_string(better) + " of " + std::to_string(total) +
                       " body-rate signals better than holding them";
    }
    if (j.contains("warnings") && !j["warnings"].empty())
      e.description += "; " + std::to_string(j["warnings"].size()) + " warning" + (j["warnings"].size() == 1 ? "" : "s");
  } else {
    e.title = "Gain synthesis";
    e.description = "cost " + format_number(j.value("initial_cost", 0.0), 4) + " → " +
                    format_number(j.value("final_cost", 0.0), 4);
  }
  if (j.is_object() && j.value("partial", false)) e.description += " (PARTIAL: the run was stopped)";
  return e;
}

}  // namespace

int run_report(const std::vector<std::string>& report_dirs, const std::string& out_dir) {
  if (report_dirs.empty()) throw InputError("qcd report: no report folder given (qcd report --out DIR REPORT_DIR...)");
  std::vector<reports::IndexEntry> entries;
  const fs::path out = fs::absolute(out_dir).lexically_normal();
  for (const std::string& d : report_dirs) {
    const fs::path dir = fs::absolute(d).lexically_normal();
    if (!fs::is_directory(dir)) throw InputError(d + ": not a folder");
    if (!fs::exists(dir / "index.html")) throw InputError(d + ": not a qcd report folder (no index.html)");
    reports::IndexEntry e = describe(dir);
    e.target = (fs::relative(dir, out) / "index.html").generic_string();
    entries.push_back(e);
  }
  ensure_output_dir(out_dir);  // after every input is read
  write_file_atomic((fs::path(out_dir) / "index.html").string(), reports::top_index_html(entries));
  std::printf("qcd report: %zu reports; wrote %s/index.html\n", entries.size(), out_dir.c_str());
  for (const auto& e : entries)
    std::printf("  %s: %s (%s): %s\n", e.title.c_str(), e.case_name.c_str(), e.command.c_str(), e.description.c_str());
  return kExitOk;
}

}  // namespace qcd::app
