#pragma once
/// The `requirements:` list of a case file (SPEC §11) and the signals it is
/// evaluated on: every trajectory.csv column of the run plus the derived
/// `tilt` = acos(cφ·cθ), `pos_err` = |p − p_ref| and
/// `envelope`, the signed distance to the boundary of the state envelope X of
/// the case's `bound.states` (in units of each range's half-width: 1 at the
/// centre, 0 on the boundary, negative outside; only states whose range has
/// lower < upper count).
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/closed_loop.hpp"
#include "core/requirements.hpp"
#include "core/run_signals.hpp"
#include "core/simulate.hpp"

namespace qcd::app {

struct Case;

/// X of SPEC §8 (core/state_envelope.hpp).
using qcd::StateEnvelope;

/// One named requirement of a case.
struct CaseRequirement {
  std::string name;
  Requirement formula;
};

/// The signals a requirement of a closed-loop case may name, in SignalTable column order.
std::vector<std::string> requirement_signals(bool has_envelope);

/// The case's X when it has a `bound` section with `states` (validated by
/// the bound reader), else nothing.
std::optional<StateEnvelope> case_envelope(const Case& c);

/// A case's requirements and the envelope their `envelope` signal measures.
struct CaseRequirements {
  std::vector<CaseRequirement> list;
  std::optional<StateEnvelope> envelope;
};

/// Reads `requirements:` — a list of {name, formula} — against the case's
/// signals. Throws InputError naming file, line, key and, for a formula, the
/// column within it.
CaseRequirements read_requirements(const Case& c);

/// The SignalTable of a closed-loop run: `rows` are its closed_loop_rows, then
/// the derived signals (columns as requirement_signals).
SignalTable<double> requirement_table(const ClosedLoopRecord& record, const std::vector<std::vector<double>>& rows,
                                      const std::optional<StateEnvelope>& envelope);

/// Each requirement's exact robustness on the run; a diverged run has −inf
/// for every requirement (SPEC §11: it did not satisfy what it failed to
/// finish; a requirement whose horizon ended before the divergence keeps its value).
nlohmann::json requirements_json(const std::vector<CaseRequirement>& requirements, const SignalTable<double>& table,
                                 const SimResult& result);

}  // namespace qcd::app
