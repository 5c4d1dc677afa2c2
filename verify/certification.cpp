// run_certification (verify/certification.hpp): paving, nominal point,
// margins and falsification, and the verdicts they give together.
#include "verify/certification.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "core/distributed.hpp"
#include "verify/interval.hpp"

namespace qcd::verify {

namespace {

/// %.6g, "—" for NaN (reports/document.cpp's format_number at 6 digits).
std::string g(double v) {
  if (std::isnan(v)) return "—";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::vector<double> as_vector(const ParamPoint& p) { return std::vector<double>(p.begin(), p.end()); }

/// The search of SPEC §11 over P: every box parameter is a dimension (fixed
/// ones have lower == upper), so a falsification point is a box point.
FalsifyOptions falsification_over_box(const CertificationOptions& co, const Certificate& cert,
                                      std::size_t* envelope_requirement) {
  const CertifyOptions& o = co.paving;
  FalsifyOptions fo;
  fo.scenario = *co.scenario;
  fo.requirements = co.requirements;
  fo.envelope = state_envelope(o.envelope);
  *envelope_requirement = ensure_envelope_requirement(&fo.requirements);
  for (int j = 0; j < kParamCount; ++j) {
    SearchDimension d;
    d.param = kBoxParams[std::size_t(j)];
    d.lower = o.box.lower[j];
    d.upper = o.box.upper[j];
    fo.space.push_back(d);
  }
  std::vector<double> centres;  // of the dimensions beyond P
  std::vector<std::size_t> ranged;  // those of them with lower < upper
  for (const SearchDimension& d : co.falsification.space) {
    if (d.lower < d.upper) ranged.push_back(centres.size());
    fo.space.push_back(d);
    centres.push_back(0.5 * (d.lower + d.upper));
  }
  const auto point = [&](const ParamPoint& p) {
    std::vector<double> x = as_vector(p);
    x.insert(x.end(), centres.begin(), centres.end());
    return x;
  };
  // The corners of the whole search space: P's (free dimensions, up to 2^10)
  // times both ends of every range beyond P (a motor lag T_m, …), all of
  // them while they number at most 2^10; beyond that, each corner of P with
  // those ranges all at their lower and all at their upper ends (so every
  // end of every range is flown). Then the paving's first witnesses (at the
  // centres of the ranges beyond P).
  const std::vector<ParamPoint> box_corners = falsification_points(o.box, 0, co.falsification.seed);
  const bool product = ranged.size() < 31 && box_corners.size() << ranged.size() <= (std::size_t(1) << 10);
  const std::size_t masks = ranged.empty() ? 1 : product ? std::size_t(1) << ranged.size() : 2;
  for (const ParamPoint& p : box_corners)
    for (std::size_t mask = 0; mask < masks; ++mask) {
      std::vector<double> x = point(p);
      for (std::size_t k = 0; k < ranged.size(); ++k) {
        const bool high = product ? (mask >> k) & 1 : mask == 1;
        const SearchDimension& d = co.falsification.space[ranged[k]];
        x[std::size_t(kParamCount) + ranged[k]] = high ? d.upper : d.lower;
      }
      fo.extra_points.push_back({"corner", std::move(x)});
    }
  int witnesses = 0;
  for (const CertBox& b : cert.boxes)
    for (const Witness& w : b.witnesses)
      if (witnesses < 8 && (w.form == kFormEnergy || !o.energy_form)) {
        fo.extra_points.push_back(
            {"witness (" + std::string(kChannelNames[w.channel]) + " " + w.inequality + ")", point(w.point)});
        ++witnesses;
      }
  const FalsificationBudget& b = co.falsification;
  fo.screen = b.points;
  fo.seed = b.seed;
  fo.threads = b.threads;
  fo.starts = b.starts;
  fo.iterations = b.iterations;
  fo.max_simulations = b.simulations;
  fo.time_limit = o.time_limit;
  fo.interrupt = co.interrupt;
  if (co.log)
    fo.progress = [log = co.log](const FalsifyProgress& p) {
      char line[256];
      std::snprintf(line, sizeof line, "certify: falsification %s, %ld simulations, %.1f s", p.stage.c_str(),
                    p.simulations, p.seconds);
      log(line);
    };
  return fo;
}

}  // namespace

Label NominalChannel::seed_form_with(double lambda, double k) const {
  if (lambda <= lambda_bound || k * beta <= check.dplus_lower) return Label::violated;
  return lambda > lambda_bound && k * beta > check.dplus_upper ? Label::holds : Label::undecided;
}

std::string NominalChannel::ultimate_bound_note() const {
  if (ultimate_bound_stated()) return "";
  if (!(gains.lambda > kLambdaFloor * (1.0 + 1e-9)))
    return "none stated: λ = " + g(gains.lambda) + " is at or below the floor " + g(kLambdaFloor) +
           " of λ > 0, where (βk + d⁺)/(βλ) grows as 1/λ and bounds nothing (the energy form's k condition holds "
           "with any λ > 0)";
  return "none: d⁺ was not bracketed";
}

bool CertificationOptions::is_valid(std::string* error) const {
  std::ostringstream why;
  std::string e;
  if (!paving.is_valid(&e)) why << e << "; ";
  if (margin.enabled && !(margin.tolerance > 0.0)) why << "margin tolerance must be > 0; ";
  if (margin.enabled && !(margin.max > 0.0 && margin.max < 1.0)) why << "margin max must be in (0, 1); ";
  for (int j : margin.parameters)
    if (j < 0 || j >= kParamCount) why << "margin parameter index " << j << " out of range; ";
  if (falsification.points < 0) why << "falsification points must be >= 0; ";
  if (falsification.threads < 1) why << "falsification threads must be >= 1; ";
  const std::string s = why.str();
  if (error) *error = s.empty() ? "" : s.substr(0, s.size() - 2);
  return s.empty();
}

ParamPoint box_point(const std::vector<double>& x) {
  ParamPoint p{};
  for (std::size_t j = 0; j < p.size() && j < x.size(); ++j) p[j] = x[j];
  return p;
}

std::string box_range_text(const ParamBox& b, const ParamBox& root) {
  std::string s;
  for (int k = 0; k < kParamCount; ++k) {
    if (!(root.upper[k] > root.lower[k]) && !(b.upper[k] > b.lower[k])) continue;
    // Appends, not a chain of operator+ (GCC 12 warns, wrongly, on that chain here: -Wrestrict).
    if (!s.empty()) s += ", ";
    s += kParamNames[k];
    if (b.lower[k] == b.upper[k]) {
      s += " = ";
      s += g(b.lower[k]);
    } else {
      s += " ∈ [";
      s += g(b.lower[k]);
      s += ", ";
      s += g(b.upper[k]);
      s += "]";
    }
    if (!kParamUnits[k].empty()) {
      s += " ";
      s += kParamUnits[k];
    }
  }
  return s.empty() ? "the nominal point" : s;
}

std::string CertificationSummary::verdict_text(Label l) const {
  return std::string(label_name(l)) + (l == Label::holds && runs_leaving > 0 ? ", envelope violated" : "");
}

std::string CertificationSummary::brief_report() const {
  std::string s = certificate.brief_report();
  char line[512];
  if (certificate.verdict == Label::holds && runs_leaving > 0) {
    std::snprintf(line, sizeof line, "verdict: holds, envelope violated (%zu of %zu falsification runs leave X)\n",
                  runs_leaving, falsification.points.size());
    s += line;
  }
  if (tilt && tilt->is_valid()) {
    std::snprintf(line, sizeof line,
                  "tilt limit: a_max %.4g m/s², d⁺_x ≤ %.4g, d⁺_y ≤ %.4g m/s² — %s; feasible up to s_en = %.4g\n",
                  tilt->a_max, tilt->x.dplus_upper, tilt->y.dplus_upper,
                  tilt->feasible() ? "room for the switching gains" : tilt->binding.c_str(), tilt->s_en_limit);
    s += line;
  }
  for (const auto& [name, m] : margins) {
    std::snprintf(line, sizeof line, "margin (%s): delta %.6g — %s\n", name.c_str(), m.all.delta,
                  box_range_text(m.all.box, box).c_str());
    s += line;
  }
  return s;
}

CertificationSummary run_certification(const CertificationOptions& co) {
  CertificationSummary sum;
  std::string why;
  if (!co.is_valid(&why)) {
    sum.termination = Termination::invalid_options;
    sum.message = "invalid options: " + why;
    return sum;
  }
  auto log = [&](const std::string& line) {
    if (co.log) co.log(line);
  };
  auto stop = [&] { return co.interrupt && co.interrupt->load(); };
  // Before a stage whose work is shared between MPI ranks (the paving's box
  // checks, falsification's runs), the ranks agree on whether to go on.
  auto agreed_stop = [&] { return distributed_agree_stop(co.interrupt); };
  const CertifyOptions& o = co.paving;
  sum.box = o.box;
  log("certify: paving " + box_range_text(o.box, o.box));
  DplusCache cache;  // d⁺ sub-results shared by the paving, the nominal point and the margins
  sum.certificate = certify(o, &cache);
  const Certificate& cert = sum.certificate;
  if (cert.boxes.empty()) {
    sum.termination = stop() ? Termination::interrupted : Termination::invalid_options;
    sum.message = cert.message;
    return sum;
  }

  // The nominal point: brackets refined to the bound's relative gap (not
  // just decided), for the side-by-side with the seed's Table 5.
  sum.nominal = o.nominal();
  sum.nominal_box = scaled_box(sum.nominal, {}, 0.0);
  const CertBox at_nominal = check_box(o, sum.nominal_box,
                                       std::vector<std::array<bool, 2>>(o.channels.size(), {false, false}), cache,
                                       DplusMode::tight);
  for (const ChannelCheck& c : at_nominal.channels) {
    NominalChannel n;
    n.check = c;
    n.gains = o.gains[c.channel];
    n.beta = channel_beta(c.channel, sum.nominal);
    n.lambda_bound = 1.0 / (n.beta * n.gains.kd);
    n.seed_form = c.lambda.label == Label::violated || c.k.label == Label::violated ? Label::violated
                  : c.lambda.label == Label::holds && c.k.label == Label::holds     ? Label::holds
                                                                                    : Label::undecided;
    n.energy_form = n.gains.lambda > 0.0 ? c.k.label : Label::violated;
    n.lambda_fails_on_P =
        n.gains.lambda <= (Interval(1.0) / (channel_beta(c.channel, o.box) * Interval(n.gains.kd))).lower();
    sum.channels.push_back(n);
  }

  // Margins: for the selected inequalities together and, when both are
  // selected, for each form alone.
  if (co.margin.enabled && !co.margin.parameters.empty()) {
    std::vector<std::pair<std::string, CertifyOptions>> sets{{"selected", o}};
    if (o.seed_form && o.energy_form) {
      CertifyOptions s = o, e = o;
      s.energy_form = false;
      e.seed_form = false;
      sets.push_back({"seed", s});
      sets.push_back({"energy", e});
    }
    for (auto& [name, opt] : sets) {
      if (agreed_stop()) break;
      opt.progress = nullptr;
      MarginSet m;
      log("certify: margin (" + name + " inequalities), all parameters together");
      m.all = certify_margin(opt, co.margin.parameters, co.margin.max, co.margin.tolerance, &cache);
      if (co.margin.parameters.size() > 1)
        for (int j : co.margin.parameters) {
          if (agreed_stop()) break;
          log("certify: margin (" + name + " inequalities), " + std::string(kParamNames[j]) + " alone");
          m.per_parameter.push_back({j, certify_margin(opt, {j}, co.margin.max, co.margin.tolerance, &cache)});
        }
      else
        m.per_parameter.push_back({co.margin.parameters[0], m.all});
      sum.margins.push_back({name, m});
    }
  }

  // Feasibility through the tilt limit (SPEC §8), over P.
  const bool translational = std::any_of(o.channels.begin(), o.channels.end(),
                                         [](Channel c) { return c == kChX || c == kChY; });
  if (co.max_tilt && translational && !stop()) {
    log("certify: tilt feasibility over P (d⁺_x, d⁺_y against a_max, and the largest s_en)");
    TiltFeasibilityOptions t;
    t.envelope = o.problem_over(o.box);
    t.max_tilt = *co.max_tilt;
    t.margin = co.tilt_margin;
    t.bound = o.bound;
    t.bound.interrupt = co.interrupt;
    t.bound.physical_only = true;
    sum.tilt = tilt_feasibility(t);
  }

  // Falsification over P: the case's requirements and the envelope X.
  if (co.scenario && !agreed_stop()) {
    sum.falsification_options = falsification_over_box(co, cert, &sum.envelope_requirement);
    sum.falsification = falsify(sum.falsification_options);
    const std::size_t env = sum.envelope_requirement;
    for (const FalsifyPoint& p : sum.falsification.points) sum.runs_leaving += p.robustness[env] <= 0.0;
    if (!sum.falsification.points.empty() && sum.falsification.requirements[env].worst <= 0.0) {
      ClosedLoopRecord record;
      const FalsifyPoint& worst = sum.falsification.points[sum.falsification.requirements[env].point];
      record_at(sum.falsification_options, worst.x, &record);
      const StateEnvelope& e = *sum.falsification_options.envelope;
      // Where the worst run first left X × U (a state, an applied or a commanded input).
      const auto outside = [](double v, double lo, double hi) { return lo < hi && (v < lo || v > hi); };
      for (std::size_t k = 0; k < record.size() && sum.first_exit_state.empty(); ++k) {
        for (int st = 0; st < kStateSize && sum.first_exit_state.empty(); ++st)
          if (outside(record.state[k](st), e.lower[std::size_t(st)], e.upper[std::size_t(st)]))
            sum.first_exit_state = std::string(kStateNames[std::size_t(st)]);
        for (int in = 0; in < kInputSize && sum.first_exit_state.empty(); ++in)
          if (outside(record.inputs[k](in), e.input_lower[std::size_t(in)], e.input_upper[std::size_t(in)]))
            sum.first_exit_state = std::string(kInputNames[std::size_t(in)]);
        for (int in = 0; in < kInputSize && sum.first_exit_state.empty(); ++in)
          if (outside(record.command[k](in), e.input_lower[std::size_t(in)], e.input_upper[std::size_t(in)]))
            sum.first_exit_state = std::string(kInputNames[std::size_t(in)]) + "_cmd";
        if (!sum.first_exit_state.empty()) sum.first_exit_time = record.t[k];
      }
    }
  }

  // The verdict's reasons: both sides of every inequality that fails at the
  // nominal point, or at the paving's first witnesses.
  for (const NominalChannel& n : sum.channels) {
    const ChannelCheck& c = n.check;
    const std::string ch(kChannelNames[c.channel]);
    const bool unit_beta = n.beta == 1.0;
    if (o.seed_form && c.lambda.label == Label::violated)
      sum.reasons.push_back("λ_" + ch + " = " + g(n.gains.lambda) + " ≤ " + (unit_beta ? "1/kd_" : "1/(β kd)_") + ch +
                            " = " + g(n.lambda_bound) + (n.lambda_fails_on_P ? " (seed form, on all of P)" : " (seed form)"));
    if (c.k.label == Label::violated)
      sum.reasons.push_back("k_" + ch + " = " + g(n.gains.k) + " < " + (unit_beta ? "d⁺_" + ch : "d⁺_" + ch + "/β_" + ch) +
                            " = " + g(c.dplus_lower / n.beta));
  }
  sum.reasons_where = "at the nominal point (" + box_range_text(sum.nominal_box, o.box) + ")";
  if (sum.reasons.empty() && cert.verdict == Label::violated) {
    sum.reasons_where = "at witnesses in P";
    for (const CertBox& b : cert.boxes)
      for (const Witness& w : b.witnesses)
        if (sum.reasons.size() < 3 && ((w.form == kFormSeed && o.seed_form) || (w.form == kFormEnergy && o.energy_form)))
          sum.reasons.push_back(w.inequality + "_" + std::string(kChannelNames[w.channel]) + ": " + g(w.lhs) + " ≤ " +
                                g(w.rhs) + " at " + box_range_text(ParamBox{w.point, w.point}, o.box));
  }
  sum.partial = cert.partial || stop() || sum.falsification.partial();
  sum.termination = stop() ? Termination::interrupted : Termination::completed;
  sum.message = cert.message;
  return sum;
}

}  // namespace qcd::verify
