#include "app/falsification_json.hpp"

#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>

#include "app/closed_loop_case.hpp"
#include "app/csv.hpp"

namespace qcd::app {

using nlohmann::json;

json point_json(const verify::FalsifyOptions& o, const std::vector<double>& x) {
  json j = json::object();
  for (std::size_t k = 0; k < o.space.size(); ++k) j[o.space[k].name()] = x[k];
  return j;
}

void put_robustness(json* j, const std::string& key, double v) {
  (*j)[key] = std::isfinite(v) ? json(v) : json(nullptr);
  if (!std::isfinite(v)) (*j)[key + "_text"] = v < 0 ? "-inf" : "+inf";
}

std::string slug(const std::string& name) {
  std::string s;
  for (char ch : name) s += std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_' ? ch : '_';
  return s;
}

json requirement_entry(const verify::FalsifySummary& sum, const verify::FalsifyOptions& o, std::size_t r,
                       const std::string& out_dir, CounterexampleRun* run) {
  const verify::RequirementOutcome& q = sum.requirements[r];
  json j = {{"formula", q.formula}, {"counterexample", q.counterexample}, {"descents", q.descents}};
  put_robustness(&j, "worst_robustness", q.worst);
  put_robustness(&j, "screen_best", q.screen_best);
  j["point"] = nullptr;
  j["trajectory"] = nullptr;
  j["first_counterexample_simulation"] =
      q.first_counterexample_simulation > 0 ? json(q.first_counterexample_simulation) : json(nullptr);
  if (sum.points.empty()) return j;
  const verify::FalsifyPoint& p = sum.points[q.point];
  j["point"] = point_json(o, p.x);
  j["found_by"] = p.source;
  j["simulation"] = p.simulation;
  j["run_status"] = p.status == SimStatus::ok ? "ok" : "diverged";
  j["diverged_at"] = p.status == SimStatus::ok ? json(nullptr) : json(p.diverged_at);
  if (!q.counterexample || out_dir.empty()) return j;
  CounterexampleRun flown;
  verify::record_at(o, p.x, &flown.record);
  flown.rows = closed_loop_rows(flown.record);
  flown.flown = true;
  const std::string rel = "counterexamples/" + slug(q.name) + "/trajectory.csv";
  std::filesystem::create_directories(std::filesystem::path(out_dir) / "counterexamples" / slug(q.name));
  write_file_atomic(out_dir + "/" + rel, format_csv(closed_loop_columns(), flown.rows));
  j["trajectory"] = rel;
  if (run) *run = std::move(flown);
  return j;
}

std::vector<RobustnessStep> robustness_history(const verify::FalsifySummary& sum) {
  std::vector<RobustnessStep> steps;
  std::vector<double> best(sum.requirements.size(), std::numeric_limits<double>::infinity());
  for (const verify::FalsifyPoint& p : sum.points)
    for (std::size_t r = 0; r < best.size(); ++r)
      if (p.robustness[r] < best[r]) {
        best[r] = p.robustness[r];
        steps.push_back({r, p.simulation, best[r], p.source});
      }
  return steps;
}

json falsification_document(const verify::FalsifySummary& sum, const verify::FalsifyOptions& o,
                            const std::string& case_path, const json& requirements) {
  json space = json::array();
  for (const auto& d : o.space)
    space.push_back({{"name", d.name()}, {"lower", d.lower}, {"upper", d.upper}, {"unit", d.unit()},
                     {"differentiable", d.differentiable()}});
  json history = json::array();
  for (const RobustnessStep& step : robustness_history(sum)) {
    json h = {{"simulation", step.simulation}, {"requirement", sum.requirements[step.requirement].name},
              {"source", step.source}};
    put_robustness(&h, "worst", step.worst);
    history.push_back(h);
  }
  return {{"requirements", requirements},
          {"space", space},
          {"history", history},
          {"simulations", sum.simulations},
          {"jet_simulations", sum.jet_simulations},
          {"skipped_unphysical", sum.skipped_unphysical},
          {"termination", std::string(termination_name(sum.termination))},
          {"message", sum.message},
          {"partial", sum.partial()},
          {"plant", plant_description(o.scenario.plant)},
          {"inputs", {{"case", case_path}, {"screen", o.screen}, {"starts", o.starts},
                      {"iterations", o.iterations}, {"max_simulations", o.max_simulations},
                      {"time_limit", o.time_limit}, {"temperature", o.temperature}, {"seed", o.seed}}},
          // The only field that differs between two runs of the same case.
          {"seconds", sum.seconds}};
}

}  // namespace qcd::app
