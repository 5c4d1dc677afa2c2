#include "app/requirements_case.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "app/bound_case.hpp"
#include "app/case_file.hpp"
#include "app/closed_loop_case.hpp"
#include "app/errors.hpp"
#include "app/yaml_reader.hpp"
#include "verify/lumped_disturbance.hpp"

namespace qcd::app {

std::vector<std::string> requirement_signals(bool has_envelope) { return run_signal_names(has_envelope); }

std::optional<StateEnvelope> case_envelope(const Case& c) {
  if (!c.has_section("bound") || !c.document["bound"]["states"]) return std::nullopt;
  return verify::state_envelope(bound_case_of(c).problem);  // the case's vehicle, not parsed again
}

CaseRequirements read_requirements(const Case& c) {
  CaseRequirements result;
  std::vector<CaseRequirement>& out = result.list;
  if (!c.has_section("requirements")) return result;
  const YAML::Node list = c.document["requirements"];
  const std::string where = c.path + ":" + std::to_string(list.Mark().line + 1) + ": key 'requirements'";
  if (!list.IsSequence() || list.size() == 0)
    throw InputError(where + ": expected a non-empty list of {name, formula}, found another value");
  if (!c.closed_loop)
    throw InputError(where + ": requirements are checked on closed-loop runs; this case's controller is '" +
                     c.controller + "'");
  result.envelope = case_envelope(c);
  const std::vector<std::string> signals = requirement_signals(result.envelope.has_value());
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string path = "requirements[" + std::to_string(i) + "]";
    if (!list[i].IsMap())
      throw InputError(c.path + ":" + std::to_string(list[i].Mark().line + 1) + ": key '" + path +
                       "': expected a mapping {name, formula}");
    const YamlReader r(list[i], c.path, path);
    CaseRequirement q;
    q.name = r.text("name");
    for (const auto& other : out)
      if (other.name == q.name) r.fail("name", "a name no other requirement has", "'" + q.name + "' twice");
    const std::string text = r.text("formula");
    FormulaError error;
    if (!Requirement::parse(text, signals, &q.formula, &error))
      throw InputError(r.where("formula") + ": column " + std::to_string(error.column) + " of '" + text +
                       "': " + error.message);
    r.finish();
    out.push_back(std::move(q));
  }
  return result;
}

SignalTable<double> requirement_table(const ClosedLoopRecord& record, const std::vector<std::vector<double>>& rows,
                                      const std::optional<StateEnvelope>& envelope) {
  const std::size_t base = closed_loop_columns().size();
  SignalTable<double> s;
  s.t = record.t;
  s.columns.assign(base + 2 + (envelope ? 1 : 0), std::vector<double>(rows.size()));
  for (std::size_t k = 0; k < rows.size(); ++k) {
    for (std::size_t c = 0; c < base; ++c) s.columns[c][k] = rows[k][c];
    // The derived signals by core/run_signals.hpp's formulas (those a Jet run records).
    const Vec12<double>& x = record.state[k];
    s.columns[base][k] = tilt_of(x(kPhi), x(kTheta));
    s.columns[base + 1][k] = norm_of(record.err[kChX][k], record.err[kChY][k], record.err[kChZ][k]);
    if (envelope) s.columns[base + 2][k] = envelope_distance(x, record.inputs[k], record.command[k], *envelope);
  }
  return s;
}

nlohmann::json requirements_json(const std::vector<CaseRequirement>& requirements, const SignalTable<double>& table,
                                 const SimResult& result) {
  nlohmann::json out = nlohmann::json::object();
  const bool diverged = result.status == SimStatus::diverged;
  for (const auto& q : requirements) {
    const double rho = run_robustness(q.formula, table, result);
    nlohmann::json j = {{"formula", q.formula.text()}, {"satisfied", rho > 0.0}};
    j["robustness"] = std::isfinite(rho) ? nlohmann::json(rho) : nlohmann::json(nullptr);
    if (!std::isfinite(rho)) j["robustness_text"] = rho > 0 ? "+inf" : "-inf";
    if (diverged && !std::isfinite(rho)) j["reason"] = "the run diverged before the requirement was met";
    out[q.name] = j;
  }
  return out;
}

}  // namespace qcd::app
