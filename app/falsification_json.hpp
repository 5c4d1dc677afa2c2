#pragma once
/// The requirement entries of falsification.json (SPEC §11–§12) and the
/// counterexample trajectories written beside them, shared by `qcd falsify`
/// and `qcd design` (its final round's search over P).
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/closed_loop.hpp"
#include "verify/falsify.hpp"

namespace qcd::app {

/// A counterexample flown again in double at its point.
struct CounterexampleRun {
  bool flown = false;
  ClosedLoopRecord record;
  std::vector<std::vector<double>> rows;  ///< closed_loop_rows(record), as written
};

/// A point of the search space as {dimension name: value}.
nlohmann::json point_json(const verify::FalsifyOptions& o, const std::vector<double>& x);
/// A robustness under `key`: a number, or null with `key_text` "-inf"/"+inf" beside it.
void put_robustness(nlohmann::json* j, const std::string& key, double v);
/// A file-system-safe requirement name.
std::string slug(const std::string& name);

/// Requirement r's entry; a counterexample is flown again and its
/// trajectory written to out_dir/counterexamples/<slug>/trajectory.csv (in
/// *run when given, for plots); with `out_dir` empty nothing is flown or
/// written ("trajectory" null: the point flies it again).
nlohmann::json requirement_entry(const verify::FalsifySummary& sum, const verify::FalsifyOptions& o, std::size_t r,
                                 const std::string& out_dir, CounterexampleRun* run = nullptr);

/// How the lowest robustness fell: one step per simulation that lowered a
/// requirement's lowest value so far, in the order flown.
struct RobustnessStep {
  std::size_t requirement = 0;  ///< index into FalsifySummary::requirements
  long simulation = 0;
  double worst = 0.0;           ///< the requirement's lowest robustness after it
  std::string source;           ///< what flew the point ("sobol", "descent …")
};
std::vector<RobustnessStep> robustness_history(const verify::FalsifySummary& sum);

/// falsification.json (SPEC §11) around the requirement entries (keyed by
/// name): the space, the history of the lowest robustness, the counts,
/// termination and the inputs.
nlohmann::json falsification_document(const verify::FalsifySummary& sum, const verify::FalsifyOptions& o,
                                      const std::string& case_path, const nlohmann::json& requirements);

}  // namespace qcd::app
