// `qcd bound CASE.yaml --out DIR` (issue 7): brackets d⁺_i per channel and
// writes DIR/bounds.json (SPEC §10), DIR/bounds.md and DIR/index.html. Ctrl-C stops the
// search and writes the brackets reached so far, marked "partial": true.
#include <atomic>
#include <optional>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "app/bound_case.hpp"
#include "app/commands.hpp"
#include "app/interrupt.hpp"
#include "app/csv.hpp"
#include "reports/document.hpp"

namespace qcd::app {

namespace {


nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }


const char* status_name(Ipopt::ApplicationReturnStatus st) {
  switch (st) {
    case Ipopt::Solve_Succeeded: return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level";
    case Ipopt::Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded";
    case Ipopt::Search_Direction_Becomes_Too_Small: return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Maximum_CpuTime_Exceeded: return "Maximum_CpuTime_Exceeded";
    case Ipopt::User_Requested_Stop: return "User_Requested_Stop";
    case Ipopt::Restoration_Failed: return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation: return "Error_In_Step_Computation";
    case Ipopt::Invalid_Number_Detected: return "Invalid_Number_Detected";
    default: return "other";
  }
}

/// The report: the brackets, the witnesses, Ipopt's statuses (Markdown and HTML).
reports::Document bounds_report(const BoundCase& c, const verify::BoundSummary& s) {
  reports::Document d("Worst-case lumped disturbance d+ — " + c.name);
  char line[512];
  {
    // The verdict first (issue 19): d⁺ per channel and whether its bracket closed.
    std::string v = "Verdict: d⁺ ≤";
    int open = 0;
    bool first = true;
    for (const verify::ChannelBound& b : s.channels) {
      v += std::string(first ? " " : ", ") + std::string(kChannelNames[std::size_t(b.channel)]) + " " +
           reports::format_number(b.upper, 4);
      first = false;
      open += !b.converged;
    }
    v += open == 0 ? " (rad/s² for the attitude channels, m/s² for z, x, y); every bracket closed to the gap target"
                   : "; " + std::to_string(open) + " channel(s) did not reach the gap target (the upper bounds still hold)";
    d.paragraph(v + (s.interrupted ? " — Partial: interrupted before every channel reached its gap." : "."));
  }
  std::ostringstream intro;
  intro << "Case `" << c.path << "`, relative gap target " << c.options.relative_gap
        << ". Lower bounds are attained at the witness (re-evaluated in interval arithmetic); upper bounds are "
           "proved by interval branch-and-bound (SPEC §8).";
  d.paragraph(intro.str());
  d.paragraph(c.options.physical_only
                  ? "Only physical vehicles count: where the box ranges over inertias, the part with Jxx + Jyy >= Jzz, "
                    "Jyy + Jzz >= Jxx and Jzz + Jxx >= Jyy (SPEC §8; `bound.options.physical_only: false` bounds the "
                    "whole box)."
                  : "The whole box counts, vehicles that violate the inertia triangle inequalities included "
                    "(`bound.options.physical_only: false`).");
  std::vector<std::vector<std::string>> rows;
  for (const auto& ch : s.channels) {
    std::vector<std::string> row{std::string(kChannelNames[ch.channel])};
    for (double v : {ch.lower, ch.upper}) {
      std::snprintf(line, sizeof line, "%.9g", v);
      row.push_back(line);
    }
    std::snprintf(line, sizeof line, "%.2e", ch.gap);
    row.push_back(line);
    row.push_back(std::to_string(ch.boxes));
    row.push_back(std::to_string(ch.ipopt_solves));
    std::snprintf(line, sizeof line, "%.3f", ch.seconds);
    row.push_back(line);
    row.push_back(ch.termination);
    rows.push_back(row);
  }
  d.table({"channel", "lower (rad/s², m/s²)", "upper", "gap", "boxes", "Ipopt solves", "seconds", "stop"}, rows);
  d.heading(1, "Witnesses (coordinates d_i depends on)");
  std::vector<std::string> items;
  for (const auto& ch : s.channels) {
    std::string item = std::string(kChannelNames[ch.channel]) + " (" + (ch.witness_sign > 0 ? "max d" : "max −d") + "): ";
    bool first = true;
    for (int v : ch.active) {
      std::snprintf(line, sizeof line, "%s%s = %.9g", first ? "" : ", ", std::string(verify::kVarNames[v]).c_str(),
                    ch.witness[v]);
      item += line;
      first = false;
    }
    items.push_back(item + (first ? "no free coordinate" : ""));
  }
  d.bullets(items);
  std::map<std::string, int> statuses;
  for (const auto& solve : s.ipopt) ++statuses[status_name(solve.status)];
  std::string st = "Ipopt statuses:";
  for (const auto& [name, n] : statuses) st += " " + name + " × " + std::to_string(n) + ";";
  d.paragraph(st);
  return d;
}

}  // namespace

nlohmann::json bounds_json(const verify::BoundSummary& s, bool physical_only) {
  nlohmann::json channels = nlohmann::json::object();
  for (const auto& c : s.channels) {
    nlohmann::json w = nlohmann::json::object();
    for (int i = 0; i < verify::kVarCount; ++i) w[std::string(verify::kVarNames[i])] = c.witness[i];
    channels[std::string(kChannelNames[c.channel])] = {{"lower", number_or_null(c.lower)},
                                                       {"upper", number_or_null(c.upper)},
                                                       {"gap", number_or_null(c.gap)},
                                                       {"witness", w},
                                                       {"boxes", c.boxes},
                                                       {"seconds", c.seconds}};
  }
  return {{"channels", channels}, {"partial", s.interrupted}, {"physical_only", physical_only}};
}

int run_bound(const std::string& case_path, const std::string& out_dir) {
  BoundCase c = load_bound_case(case_path);
  ensure_output_dir(out_dir);
  SigintScope sigint;  // the whole command, its figures included
  c.options.interrupt = &interrupt_flag();
  c.options.progress = [](const verify::BoundProgress& p) {
    std::fprintf(stderr, "bound: %-5s [%.9g, %.9g]  boxes %ld  %.1f s\n", std::string(kChannelNames[p.channel]).c_str(),
                 p.lower, p.upper, p.boxes, p.seconds);
  };
  std::fprintf(stderr, "bound: %zu channels, %d Ipopt starts per channel and sign, relative gap %g, at most %ld boxes each\n",
               c.problem.channels.size(), c.options.ipopt_starts, c.options.relative_gap, c.options.max_boxes);
  const verify::BoundSummary s = verify::worst_case_bound(c.problem, c.options);
  if (s.channels.empty() && !s.interrupted) {
    std::fprintf(stderr, "qcd bound: %s\n", s.message.c_str());
    return 1;
  }
  std::filesystem::create_directories(out_dir);
  write_file_atomic(out_dir + "/bounds.json", bounds_json(s, c.options.physical_only).dump(2) + "\n");
  reports::Document report = bounds_report(c, s);
  report.navigation(reports::report_navigation(out_dir));
  write_file_atomic(out_dir + "/bounds.md", report.markdown());
  write_file_atomic(out_dir + "/index.html", report.html());
  std::printf("%s", s.brief_report().c_str());
  return kExitOk;
}

}  // namespace qcd::app
