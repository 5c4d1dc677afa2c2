#pragma once
/// The certified design loop of SPEC §12 (issue 17), above design/ and
/// verify/: rounds of
///   (1) d⁺ over P × X × U by interval branch-and-bound (verify/bound.hpp),
///       with SPEC §8's tilt feasibility of x and y against it;
///   (2) synthesis (design/synthesize.hpp) from the current gains with the
///       selected §8 inequalities over all of P as bounds on the free gains —
///       energy form: k_i ≥ (1 + margin)·d⁺_i / min_P β_i; seed form: that and
///       λ_i ≥ (1 + margin)/(min_P β_i · kd_i) — and, for x and y, the tilt
///       limit k ≤ a_max; over the case's scenarios plus every counterexample
///       found so far;
///   (3) certification over P (verify/certification.hpp);
///   (4) falsification of the requirements and of the envelope X × U over P
///       (in (3)); a run that left X × U grows it (and d⁺ is recomputed next round).
/// It ends `achieved` when a round's certificate holds on all of P and the
/// falsification finds no counterexample, or `not achieved` naming what
/// binds: the tilt limit, a fixed or bounded gain the inequalities need
/// moved, the certificate's failing inequality, or the requirements still
/// falsified at the round limit.
///
/// U, the inputs' box d⁺ is taken over, is the case's (`bound.inputs`), not
/// derived from the gains: the falsification checks it with X (the envelope
/// signal measures the inputs as applied and as commanded), and a run that
/// leaves U grows it.
#include <array>
#include <atomic>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/status.hpp"
#include "design/synthesize.hpp"
#include "verify/certification.hpp"
#include "verify/tilt_feasibility.hpp"

namespace qcd::loop {

/// Which of SPEC §8's inequality sets the synthesis keeps (the certificate
/// checks the case's selection).
enum class LoopForm { energy, seed };

struct DesignLoopOptions {
  /// Free gains, their bounds, the starting gains (space.initial), scenarios,
  /// weights and solver settings; the loop sets the stability bounds itself
  /// (space.enforce_stability and d_plus are replaced).
  design::SynthesisOptions synthesis;
  /// P, X × U (paving.envelope), the certified channels and forms, the
  /// falsification budget, its scenario and the requirements; the gains are
  /// replaced round by round. margin.enabled is ignored (no margins in the loop).
  verify::CertificationOptions certification;
  LoopForm form = LoopForm::energy;
  double margin = 0.05;          ///< on the inequalities the synthesis keeps
  int max_rounds = 3;
  double envelope_growth = 1.25; ///< a state range that was left grows to this factor past the excursion
  /// The requirements in the synthesis cost (loop/requirement_penalties.hpp):
  /// every scenario flying the case's step gets a hinge penalty per
  /// settle(z|x|y, tol, by), weighted by `requirement_weight` (0: off) and
  /// aiming at `settle_target` times the requirement's band.
  double requirement_weight = 10.0;
  double settle_target = 0.5;
  const std::atomic<bool>* interrupt = nullptr;
  std::function<void(const std::string&)> log;  ///< progress lines (stderr)

  bool is_valid(std::string* error) const;
};

struct DesignRound {
  int index = 1;
  std::array<double, kChannelCount> d_plus_lower{}, d_plus_upper{};  ///< over P × X × U (NaN: not certified)
  std::optional<verify::TiltFeasibility> tilt;
  StateEnvelope envelope;  ///< X of this round
  std::array<double, kChannelCount> k_required{};  ///< (1 + margin)·d⁺/min β (NaN: not certified)
  double cost_before = 0.0, cost_after = 0.0;
  bool synthesized = false;
  std::string synthesis_termination;
  std::string synthesis_stall;  ///< loop/synthesis_stall.hpp: why the synthesis could not move (empty: it could)
  ControllerConfig<double> gains;  ///< after this round's synthesis
  /// The bounds this round's synthesis had on each gain: the case's, with the
  /// loop's k ≥ (1 + margin)·d⁺/min β, k_x, k_y ≤ a_max and λ ≥ kLambdaFloor.
  std::array<std::array<design::ParameterBound, design::kGainCount>, kChannelCount> bounds{};
  std::string verdict;             ///< the certificate's (CertificationSummary::verdict)
  double certified_fraction = 0.0; ///< volume of P where the selected forms hold
  std::vector<std::string> counterexamples;  ///< requirements falsified this round (the envelope among them)
  std::vector<std::string> grown;            ///< states and inputs whose range grew after this round
  int diverged = 0;  ///< falsification runs that diverged (neither scenarios nor envelope growth)
  double seconds = 0.0;
};

struct DesignLoopSummary {
  Termination termination = Termination::completed;
  std::string message;  ///< invalid options: what is wrong
  bool achieved = false;
  std::string binding;  ///< not achieved: what binds
  std::vector<DesignRound> rounds;
  ControllerConfig<double> initial;
  /// The gains the loop ends with: the achieved ones; else the last round's
  /// with a certificate that holds (`final_certified`), else the last round's.
  ControllerConfig<double> final;
  bool final_certified = false;
  int final_round = 0;  ///< the round `final` comes from (0: the starting gains)
  verify::CertificationOptions certification_options;  ///< of the round `final` comes from
  verify::CertificationSummary certification;          ///< of that round
  double seconds = 0.0;
  bool partial() const { return termination == Termination::interrupted; }
  Termination status() const { return termination; }
  bool is_valid() const { return termination != Termination::invalid_options; }
  std::string status_text() const { return achieved ? "achieved" : "not achieved"; }
  /// The verdict in one sentence and one line per round.
  std::string brief_report() const;
};

DesignLoopSummary design_loop(const DesignLoopOptions& options);

/// The smallest λ the loop's synthesis allows (the energy form's λ > 0).
inline constexpr double kLambdaFloor = verify::kLambdaFloor;

/// A free gain that ends at a bound of its synthesis.
struct GainAtBound {
  Channel channel = kChPhi;
  design::Gain gain = design::Gain::k;
  double value = 0.0, bound = 0.0;
  bool upper = false;  ///< at the upper bound (else the lower)
  /// λ at the loop's floor kLambdaFloor: the ultimate bound (βk + d⁺)/(βλ)
  /// of |s| (SPEC §8) is then no bound worth stating.
  bool lambda_floor = false;
};

/// The free gains of `summary.final` within 1e-9 (relative) of a lower or
/// upper bound of the synthesis of the round they come from (none for the
/// starting gains, round 0), in channel and gain order.
std::vector<GainAtBound> gains_at_bounds(const DesignLoopSummary& summary);

}  // namespace qcd::loop
