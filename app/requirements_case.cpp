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

std::vector<std::string> requirement_signals(bool has_envelope) {
  std::vector<std::string> names = closed_loop_columns();
  names.push_back("tilt");
  names.push_back("pos_err");
  if (has_envelope) names.push_back("envelope");
  return names;
}

std::optional<StateEnvelope> case_envelope(const Case& c) {
  if (!c.has_section("bound") || !c.document["bound"]["states"]) return std::nullopt;
  const BoundCase b = load_bound_case(c.path);
  StateEnvelope e;
  for (int i = 0; i < kStateSize; ++i) {
    e.lower[std::size_t(i)] = b.problem.lower[std::size_t(verify::state_var(i))];
    e.upper[std::size_t(i)] = b.problem.upper[std::size_t(verify::state_var(i))];
  }
  return e;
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
    const Vec12<double>& x = record.state[k];
    s.columns[base][k] = std::acos(std::clamp(std::cos(x(kPhi)) * std::cos(x(kTheta)), -1.0, 1.0));
    double e2 = 0.0;
    for (int ch : {kChX, kChY, kChZ}) e2 += record.err[std::size_t(ch)][k] * record.err[std::size_t(ch)][k];
    s.columns[base + 1][k] = std::sqrt(e2);
    if (envelope) {
      double d = std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < 12; ++i) {
        const double lo = envelope->lower[i], hi = envelope->upper[i];
        if (!(lo < hi)) continue;
        const double mid = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
        d = std::min(d, (half - std::abs(x(long(i)) - mid)) / half);
      }
      s.columns[base + 2][k] = d;
    }
  }
  return s;
}

nlohmann::json requirements_json(const std::vector<CaseRequirement>& requirements, const SignalTable<double>& table,
                                 const SimResult& result) {
  nlohmann::json out = nlohmann::json::object();
  const bool diverged = result.status == SimStatus::diverged;
  for (const auto& q : requirements) {
    double rho = table.t.size() > 0 ? q.formula.robustness(table) : -std::numeric_limits<double>::infinity();
    // A diverged run keeps a value only for a requirement it had already met
    // (its whole horizon recorded and satisfied); otherwise −inf.
    if (diverged && !(q.formula.horizon() <= result.diverged_at - 1e-12 && rho > 0.0))
      rho = -std::numeric_limits<double>::infinity();
    nlohmann::json j = {{"formula", q.formula.text()}, {"satisfied", rho > 0.0}};
    j["robustness"] = std::isfinite(rho) ? nlohmann::json(rho) : nlohmann::json(nullptr);
    if (!std::isfinite(rho)) j["robustness_text"] = rho > 0 ? "+inf" : "-inf";
    if (diverged && !std::isfinite(rho)) j["reason"] = "the run diverged before the requirement was met";
    out[q.name] = j;
  }
  return out;
}

}  // namespace qcd::app
