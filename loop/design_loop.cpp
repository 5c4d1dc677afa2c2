#include "loop/design_loop.hpp"
#include "loop/synthesis_stall.hpp"
#include "loop/requirement_penalties.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "core/distributed.hpp"
#include "core/timing.hpp"
#include "verify/bound.hpp"

namespace qcd::loop {

namespace {

using design::Gain;
using design::ParameterBound;
using verify::CertificationSummary;
using verify::Label;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string g(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

bool certified(const verify::CertifyOptions& o, Channel c) {
  return std::find(o.channels.begin(), o.channels.end(), c) != o.channels.end();
}

ParameterBound& bound_of(design::SynthesisOptions* s, Channel c, Gain gain) {
  return s->space.gains[std::size_t(c)][std::size_t(gain)];
}

/// The closed loop of a counterexample, as a synthesis scenario.
design::DesignScenario scenario_of(const verify::FalsifyOptions& fo, const verify::FalsifyPoint& p,
                                   const std::string& name) {
  const verify::FalsifyScenario s = verify::scenario_at(fo, p.x);
  design::DesignScenario d;
  d.name = name;
  d.plant = s.plant;
  d.trajectory = s.trajectory;
  d.disturbances = s.disturbances;
  d.sim = s.sim;
  d.x0 = s.x0;
  return d;
}

/// Grows the ranges of X × U that the worst envelope run left: each side moves to
/// `growth` times the excursion past the range's centre. Returns the states grown.
std::vector<std::string> grow_envelope(verify::BoundProblem* envelope, const ClosedLoopRecord& record, double growth) {
  std::vector<std::string> grown;
  // One coordinate of X × U: its range grows past the run's excursion.
  const auto grow = [&](verify::BoundVar var, const std::string& name, const auto& value_at, double cap) {
    const double lo = envelope->lower[var], hi = envelope->upper[var];
    if (!(lo < hi)) return;  // not constrained
    double vmin = lo, vmax = hi;
    for (std::size_t k = 0; k < record.size(); ++k) {
      vmin = std::min(vmin, value_at(k));
      vmax = std::max(vmax, value_at(k));
    }
    if (vmin >= lo && vmax <= hi) return;
    const double c = 0.5 * (lo + hi);
    const double nlo = std::max(vmin < lo ? c - growth * (c - vmin) : lo, -cap);
    const double nhi = std::min(vmax > hi ? c + growth * (vmax - c) : hi, cap);
    envelope->set(var, nlo, nhi);
    grown.push_back(name + " → [" + g(nlo) + ", " + g(nhi) + "]");
  };
  constexpr double kNoCap = std::numeric_limits<double>::infinity();
  for (int st = 0; st < kStateSize; ++st)  // d⁺ needs |φ|, |θ| < π/2
    grow(verify::BoundVar(verify::state_var(st)), std::string(kStateNames[std::size_t(st)]),
         [&](std::size_t k) { return record.state[k](st); }, st == kPhi || st == kTheta ? M_PI / 2 - 1e-3 : kNoCap);
  for (int in = 0; in < kInputSize; ++in) {  // U, on the applied and the commanded inputs (SPEC §11's envelope)
    grow(verify::BoundVar(verify::kVarInput0 + in), std::string(kInputNames[std::size_t(in)]),
         [&](std::size_t k) { return record.inputs[k](in); }, kNoCap);
    grow(verify::BoundVar(verify::kVarInput0 + in), std::string(kInputNames[std::size_t(in)]) + "_cmd",
         [&](std::size_t k) { return record.command[k](in); }, kNoCap);
  }
  return grown;
}

}  // namespace

bool DesignLoopOptions::is_valid(std::string* error) const {
  std::ostringstream why;
  std::string e;
  if (!synthesis.is_valid(&e)) why << "synthesis: " << e << "; ";
  if (!certification.is_valid(&e)) why << "certification: " << e << "; ";
  if (!certification.scenario) why << "certification: a falsification scenario is needed (the loop checks X); ";
  if (!(margin >= 0.0) || !std::isfinite(margin)) why << "margin must be a finite number >= 0; ";
  if (max_rounds < 1) why << "max_rounds must be >= 1; ";
  if (!(envelope_growth > 1.0) || !std::isfinite(envelope_growth)) why << "envelope_growth must be finite and > 1; ";
  if (!(requirement_weight >= 0.0) || !std::isfinite(requirement_weight))
    why << "requirement_weight must be a finite number >= 0; ";
  if (!(settle_target > 0.0 && settle_target <= 1.0)) why << "settle_target must be in (0, 1]; ";
  const std::string s = why.str();
  if (error) *error = s.empty() ? "" : s.substr(0, s.size() - 2);
  return s.empty();
}

std::string DesignLoopSummary::brief_report() const {
  std::ostringstream out;
  out << "design: " << status_text();
  if (!achieved && !binding.empty()) out << " — " << binding;
  if (partial()) out << " (PARTIAL: interrupted)";
  out << "\n";
  for (const DesignRound& r : rounds) {
    out << "round " << r.index << ": d⁺ ≤";
    for (int c = 0; c < kChannelCount; ++c)
      if (std::isfinite(r.d_plus_upper[std::size_t(c)]))
        out << " " << kChannelNames[std::size_t(c)] << " " << g(r.d_plus_upper[std::size_t(c)]);
    if (r.synthesized) out << "; cost " << g(r.cost_before) << " → " << g(r.cost_after);
    if (r.verdict.empty()) out << "; no certificate";
    else out << "; certificate " << r.verdict << " on " << g(100.0 * r.certified_fraction) << " % of P";
    out << "; counterexamples " << r.counterexamples.size();
    for (const auto& n : r.counterexamples) out << " " << n;
    if (!r.grown.empty()) out << "; X × U grown:";
    for (const auto& s : r.grown) out << " " << s;
    out << "; " << g(r.seconds) << " s\n";
  }
  return out.str();
}

DesignLoopSummary design_loop(const DesignLoopOptions& o) {
  DesignLoopSummary sum;
  const auto t0 = std::chrono::steady_clock::now();
  std::string why;
  if (!o.is_valid(&why)) {
    sum.termination = Termination::invalid_options;
    sum.message = "invalid options: " + why;
    return sum;
  }
  auto log = [&](const std::string& line) {
    if (o.log) o.log(line);
  };
  auto stop = [&] { return o.interrupt && o.interrupt->load(); };

  ControllerConfig<double> gains = o.synthesis.space.initial;
  sum.initial = sum.final = gains;
  verify::CertificationOptions cert = o.certification;
  cert.margin.enabled = false;
  cert.max_tilt.reset();  // the loop checks the tilt limit itself, once per round
  cert.interrupt = o.interrupt;
  cert.paving.interrupt = o.interrupt;
  cert.log = o.log;
  std::vector<design::DesignScenario> scenarios = o.synthesis.scenarios;
  const auto with_penalties = [&](design::DesignScenario d) {
    d.settle = settle_penalties(o.certification.requirements, d, o.settle_target);
    return d;
  };
  for (auto& d : scenarios) d = with_penalties(d);
  const verify::ParamBox& box = cert.paving.box;
  const verify::ParamPoint nominal = cert.paving.nominal();
  const std::optional<double> max_tilt = o.certification.max_tilt;
  const bool translational = certified(cert.paving, kChX) || certified(cert.paving, kChY);

  std::string stopped_by;  // what ended the loop before its round limit (a binding no round can change)
  for (int round = 1; round <= o.max_rounds && !stop(); ++round) {
    const auto tr = std::chrono::steady_clock::now();
    DesignRound r;
    const auto end_round = [&] {  // the round's record, whichever step ended it
      r.seconds = seconds_since(tr);
      sum.rounds.push_back(r);
    };
    r.index = round;
    r.envelope = verify::state_envelope(cert.paving.envelope);
    r.d_plus_lower.fill(kNaN);
    r.d_plus_upper.fill(kNaN);
    r.k_required.fill(kNaN);

    // (1) d⁺ over P × X × U.
    log("design: round " + std::to_string(round) + ": d⁺ over P × X × U");
    verify::BoundProblem problem = cert.paving.problem_over(box);
    problem.channels = cert.paving.channels;
    verify::BoundOptions bo = cert.paving.bound;
    bo.interrupt = o.interrupt;
    bo.physical_only = true;
    const verify::BoundSummary bs = verify::worst_case_bound(problem, bo);
    if (bs.channels.empty()) {
      sum.termination = stop() ? Termination::interrupted : Termination::invalid_options;
      sum.message = "d⁺: " + bs.message;
      break;
    }
    if (bs.interrupted) break;
    for (const verify::ChannelBound& c : bs.channels) {
      r.d_plus_lower[std::size_t(c.channel)] = c.lower;
      r.d_plus_upper[std::size_t(c.channel)] = c.upper;
    }
    if (max_tilt && translational) {
      verify::TiltFeasibilityOptions t;
      t.envelope = problem;
      t.max_tilt = *max_tilt;
      t.margin = o.margin;
      t.bound = bo;
      t.find_s_en_limit = round == 1;
      r.tilt = verify::tilt_feasibility(t);
      if (r.tilt->is_valid() && !r.tilt->feasible()) {
        stopped_by = r.tilt->binding;
        end_round();
        break;
      }
    }

    // (2) synthesis with the inequalities over P as bounds on the gains.
    design::SynthesisOptions so = o.synthesis;
    so.space.initial = gains;
    so.scenarios = scenarios;
    so.interrupt = o.interrupt;
    so.weights.requirements = o.requirement_weight;
    double beta_ratio = 1.0;
    for (Channel c : cert.paving.channels) {
      const double beta_min = verify::channel_beta(c, box).lower();
      const double beta_nom = verify::channel_beta(c, nominal);
      beta_ratio = std::max(beta_ratio, beta_nom / beta_min);
      const double need = (1.0 + o.margin) * r.d_plus_upper[std::size_t(c)] / beta_min;
      r.k_required[std::size_t(c)] = need;
      ParameterBound& k = bound_of(&so, c, Gain::k);
      const std::string n(kChannelNames[std::size_t(c)]);
      if (!k.free && !(gains.gains[std::size_t(c)].k >= need)) {
        stopped_by = "k_" + n + " is fixed at " + g(gains.gains[std::size_t(c)].k) + " < (1 + margin)·d⁺_" + n +
                      "/min β = " + g(need) + ": free it (synthesis.free)";
        break;
      }
      if (k.free && k.upper < need) {
        stopped_by = "k_" + n + "'s upper bound " + g(k.upper) + " < (1 + margin)·d⁺_" + n + "/min β = " + g(need);
        break;
      }
      if (k.free) k.lower = std::max(k.lower, need);
      if ((c == kChX || c == kChY) && r.tilt && r.tilt->is_valid()) {
        if (k.free) k.upper = std::min(k.upper, r.tilt->a_max);
        else if (gains.gains[std::size_t(c)].k > r.tilt->a_max) {
          stopped_by = "k_" + n + " is fixed at " + g(gains.gains[std::size_t(c)].k) + " > a_max = " +
                        g(r.tilt->a_max) + ": the switching term does not fit under the tilt limit";
          break;
        }
      }
      ParameterBound& lambda = bound_of(&so, c, Gain::lambda);
      if (lambda.free) lambda.lower = std::max(lambda.lower, kLambdaFloor);  // λ > 0 (energy form)
    }
    r.bounds = so.space.gains;
    if (!stopped_by.empty()) {
      end_round();
      break;
    }
    if (o.form == LoopForm::seed) {
      // ParameterSpace keeps λ > (1 + m')/(β̂ kd) and k > (1 + m') d⁺/β̂ at the nominal β̂;
      // with 1 + m' = (1 + margin)·max β̂/min β they hold over P.
      so.space.enforce_stability = true;
      so.space.margin = (1.0 + o.margin) * beta_ratio - 1.0;
      for (int c = 0; c < kChannelCount; ++c)
        so.space.d_plus(c) = std::isfinite(r.d_plus_upper[std::size_t(c)]) ? r.d_plus_upper[std::size_t(c)] : 0.0;
    } else {
      so.space.enforce_stability = false;
    }
    std::string invalid;
    if (!so.is_valid(&invalid)) {
      stopped_by = "the synthesis has no gains that satisfy the inequalities over P within its bounds: " + invalid;
      end_round();
      break;
    }
    log("design: round " + std::to_string(round) + ": synthesis over " + std::to_string(scenarios.size()) +
        " scenarios");
    const design::SynthesisSummary ss = design::synthesize(so);
    r.synthesized = ss.usable;
    r.synthesis_termination = ss.termination;
    r.synthesis_stall = synthesis_stall(ss.iterations, ss.termination);
    if (!r.synthesis_stall.empty()) log("design: round " + std::to_string(round) + ": " + r.synthesis_stall);
    r.cost_before = ss.initial_cost;
    r.cost_after = ss.final_cost;
    if (ss.usable) gains = ss.final;
    r.gains = gains;
    // Agreed between MPI ranks: the certification that follows is shared out.
    if (distributed_agree_stop(o.interrupt)) {
      end_round();
      break;
    }

    // (3) certification and (4) falsification over P.
    log("design: round " + std::to_string(round) + ": certification and falsification over P");
    for (Channel c : cert.paving.channels) {
      const ChannelGains<double>& cg = gains.gains[std::size_t(c)];
      cert.paving.gains[std::size_t(c)] = {cg.lambda, cg.k, cg.kd};
    }
    cert.scenario->controller = gains;
    CertificationSummary cs = verify::run_certification(cert);
    // The tilt feasibility this round checked (step 1, over the same P × X × U)
    // is the certificate's: run_certification does not check it again.
    cs.tilt = r.tilt;
    if (cs.certificate.boxes.empty()) {
      sum.termination = stop() ? Termination::interrupted : Termination::invalid_options;
      sum.message = "certification: " + cs.message;
      end_round();
      break;
    }
    r.verdict = cs.verdict();
    r.certified_fraction = cs.certificate.volume[2][0];
    const verify::FalsifySummary& fs = cs.falsification;
    for (const verify::RequirementOutcome& q : fs.requirements)
      if (q.counterexample) r.counterexamples.push_back(q.name);
    const bool holds = cs.certificate.verdict == Label::holds;
    // A search that spent its budget is a finished search; an interrupted or invalid one is not.
    const bool searched = fs.status() == Termination::completed || fs.status() == Termination::out_of_budget;
    const bool clean = r.counterexamples.empty() && searched && !fs.points.empty();
    // The gains the loop ends with: this round's, unless they would replace
    // certified gains of an earlier round by uncertified ones.
    const bool keep = holds || !sum.final_certified;
    if (keep) {
      sum.final = gains;
      sum.final_round = round;
      sum.final_certified = holds;
      sum.certification_options = cert;
      sum.certification_options.max_tilt = max_tilt;  // checked in step 1, with the loop's margin
      sum.certification_options.tilt_margin = o.margin;
    }
    if (holds && clean && !cs.partial) {
      sum.achieved = true;
      sum.certification = std::move(cs);
      end_round();
      break;
    }
    // Counterexamples join the scenarios; a left envelope grows. A run that
    // diverged is neither: its least-squares cost does not exist (the
    // synthesis could not start from it) and a flyaway has no envelope to
    // cover. The worst run that did not diverge stands in for it.
    const auto worst_flown = [&](std::size_t req) -> const verify::FalsifyPoint* {
      const verify::FalsifyPoint* w = nullptr;
      for (const verify::FalsifyPoint& p : fs.points)
        if (p.status != SimStatus::diverged && p.robustness[req] <= 0.0 && (!w || p.robustness[req] < w->robustness[req]))
          w = &p;
      return w;
    };
    for (const verify::FalsifyPoint& p : fs.points) r.diverged += p.status == SimStatus::diverged;
    for (std::size_t q = 0; q < fs.requirements.size(); ++q) {
      if (!fs.requirements[q].counterexample || q == cs.envelope_requirement) continue;  // X × U grows instead
      if (const verify::FalsifyPoint* p = worst_flown(q))
        scenarios.push_back(with_penalties(scenario_of(cs.falsification_options, *p,
                                                       "counterexample " + std::to_string(round) + " " +
                                                           fs.requirements[q].name)));
    }
    const std::size_t env = cs.envelope_requirement;
    if (env < fs.requirements.size() && fs.requirements[env].counterexample) {
      if (const verify::FalsifyPoint* p = worst_flown(env)) {
        ClosedLoopRecord record;
        verify::record_at(cs.falsification_options, p->x, &record);
        r.grown = grow_envelope(&cert.paving.envelope, record, o.envelope_growth);
      }
    }
    // What binds if this was the last round.
    std::string b;
    if (!holds) {
      b = "the certificate is " + cs.verdict() + " (holds on " + g(100.0 * r.certified_fraction) + " % of P)";
      if (!cs.reasons.empty()) b += ": " + cs.reasons.front() + " " + cs.reasons_where;
    } else if (!r.counterexamples.empty()) {
      b = "the certificate holds but falsification finds counterexamples to";
      for (const auto& n : r.counterexamples) b += " " + n;
      if (r.diverged > 0) b += " (" + std::to_string(r.diverged) + " of its runs diverged)";
    } else {
      b = "the certificate holds but the falsification did not complete (" + fs.message + ")";
    }
    sum.binding = b + " after " + std::to_string(round) + (round == 1 ? " round" : " rounds");
    if (keep) sum.certification = std::move(cs);
    end_round();
  }
  if (stop() && sum.termination == Termination::completed) sum.termination = Termination::interrupted;
  if (!stopped_by.empty()) sum.binding = stopped_by;
  if (sum.achieved) sum.binding.clear();
  sum.seconds = seconds_since(t0);
  return sum;
}

std::vector<GainAtBound> gains_at_bounds(const DesignLoopSummary& sum) {
  std::vector<GainAtBound> out;
  if (sum.final_round < 1 || std::size_t(sum.final_round) > sum.rounds.size()) return out;
  const DesignRound& r = sum.rounds[std::size_t(sum.final_round - 1)];
  const auto at = [](double v, double b) {
    return std::isfinite(b) && std::abs(v - b) <= 1e-9 * std::max(std::abs(v), std::abs(b));
  };
  for (int c = 0; c < kChannelCount; ++c)
    for (int i = 0; i < design::kGainCount; ++i) {
      const ParameterBound& b = r.bounds[std::size_t(c)][std::size_t(i)];
      if (!b.free) continue;
      const Gain gain = Gain(i);
      const double v = design::gain_value(sum.final.gains[std::size_t(c)], gain);
      GainAtBound a{Channel(c), gain, v, 0.0, false, false};
      if (at(v, b.lower)) a.bound = b.lower;
      else if (at(v, b.upper)) a.bound = b.upper, a.upper = true;
      else continue;
      a.lambda_floor = gain == Gain::lambda && !a.upper && b.lower == kLambdaFloor;
      out.push_back(a);
    }
  return out;
}

}  // namespace qcd::loop
