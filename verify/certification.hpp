#pragma once
/// The whole of `qcd certify` as one library call (issue 21: the command
/// only loads, calls and writes): the paving of P (verify/certify.hpp), the
/// checks at the nominal point, the robustness margins, and the
/// falsification over P of the case's requirements and of the envelope X
/// that d⁺ assumed (verify/falsify.hpp), with the verdicts they give
/// together (SPEC §8: a `holds` whose envelope a run left reads
/// `holds, envelope violated`).
#include <atomic>
#include <cmath>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/status.hpp"
#include "verify/certify.hpp"
#include "verify/falsify.hpp"
#include "verify/tilt_feasibility.hpp"

namespace qcd::verify {

/// The margin of one inequality set: all parameters together, then each alone.
struct MarginSet {
  MarginResult all;
  std::vector<std::pair<int, MarginResult>> per_parameter;  ///< box index, margin
};

/// The smallest λ that counts as λ > 0 (the design loop's floor for a free λ).
inline constexpr double kLambdaFloor = 1e-6;

/// One channel at the nominal point p̂.
struct NominalChannel {
  ChannelCheck check;       ///< brackets refined to the bound's relative gap
  CertGains gains;
  double beta = 1.0;        ///< β_i(p̂)
  double lambda_bound = 0;  ///< 1/(β kd): the seed's λ condition
  Label seed_form = Label::undecided;    ///< λ and k conditions together
  Label energy_form = Label::undecided;  ///< k with λ > 0
  bool lambda_fails_on_P = false;        ///< λ ≤ 1/(β kd) on all of P (interval proof)
  /// The seed form with other gains (λ, k) against these bounds (e.g. the seed's Table 5 values).
  Label seed_form_with(double lambda, double k) const;
  /// Whether the ultimate bound (βk + d⁺)/(βλ) of |s| is a number worth
  /// stating: finite, and λ above kLambdaFloor (at the floor it grows as
  /// 1/λ and bounds nothing; the energy form's k condition holds regardless).
  bool ultimate_bound_stated() const {
    return std::isfinite(check.ultimate_bound) && gains.lambda > kLambdaFloor * (1.0 + 1e-9);
  }
  /// Why no ultimate bound is stated ("" when it is).
  std::string ultimate_bound_note() const;
};

/// The robustness margins to find (certify_margin).
struct MarginOptions {
  bool enabled = true;
  std::vector<int> parameters;  ///< box indices
  double tolerance = 0.005, max = 0.5;
};

/// The falsification's search over P (verify/falsify.hpp).
struct FalsificationBudget {
  int points = 8;          ///< Sobol points besides the centre, the corners and the witnesses
  unsigned long seed = 1;
  int threads = 2;
  int starts = 1;          ///< descents per requirement
  int iterations = 5;      ///< Ipopt iterations per descent
  long simulations = 200;
  /// Dimensions searched beyond P's parameters (a motor lag T_m, the gust's
  /// heading, initial offsets): falsified, not certified — the inequalities
  /// of SPEC §8 do not see them. The corners take both ends of each (every
  /// corner of P × these ranges while they number at most 2^10, else P's
  /// corners with these all at their lower and all at their upper ends);
  /// the witnesses take their centres.
  std::vector<SearchDimension> space;
};

struct CertificationOptions {
  CertifyOptions paving;
  MarginOptions margin;
  FalsificationBudget falsification;
  /// The closed loop flown by the falsification (none: no falsification).
  std::optional<FalsifyScenario> scenario;
  std::vector<NamedRequirement> requirements;  ///< the case's; the envelope's is always added
  /// SPEC §8's tilt feasibility over P (verify/tilt_feasibility.hpp), checked
  /// when x or y is certified and a tilt limit is given (rad, the controller's).
  std::optional<double> max_tilt;
  double tilt_margin = 0.05;
  const std::atomic<bool>* interrupt = nullptr;
  std::function<void(const std::string&)> log;  ///< progress lines (stderr)

  bool is_valid(std::string* error) const;
};

struct CertificationSummary {
  Termination termination = Termination::completed;
  std::string message;
  Certificate certificate;
  ParamBox box;  ///< P
  ParamPoint nominal{};
  ParamBox nominal_box;
  std::vector<NominalChannel> channels;  ///< at p̂, in the order certified
  std::vector<std::pair<std::string, MarginSet>> margins;  ///< "selected", then "seed" and "energy" when both are
  std::optional<TiltFeasibility> tilt;   ///< over P, when checked
  FalsifyOptions falsification_options;  ///< the search as run: its space is P's parameters (box order)
  FalsifySummary falsification;
  std::size_t envelope_requirement = 0;  ///< index of the envelope's requirement in the falsification
  std::size_t runs_leaving = 0;          ///< falsification runs that left X × U
  /// Where the falsification's worst run for the envelope first left X × U:
  /// the state, applied input (u_z, u_phi, …) or commanded input (u_z_cmd, …) and the time.
  std::string first_exit_state;
  double first_exit_time = 0.0;
  /// Both sides of each inequality that fails at p̂ (or at the first witnesses), and where.
  std::vector<std::string> reasons;
  std::string reasons_where;
  bool partial = false;

  /// "holds", "violated", "undecided", or "holds, envelope violated".
  std::string verdict_text(Label l) const;
  std::string verdict() const { return verdict_text(certificate.verdict); }
  Termination status() const { return termination; }
  /// The paving's lines, the envelope's verdict and the margins.
  std::string brief_report() const;
};

CertificationSummary run_certification(const CertificationOptions& options);

/// The box point of a falsification point (the search's space is P's parameters in box order).
ParamPoint box_point(const std::vector<double>& x);

/// "m = 1.12 kg, s_en ∈ [0.1, 1]" for the box's free dimensions (those of `root`), or "the nominal point".
std::string box_range_text(const ParamBox& b, const ParamBox& root);

}  // namespace qcd::verify
