#include "design/synthesize.hpp"

#include "core/record_metrics.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "core/closed_loop.hpp"
#include "design/design_cost.hpp"
#include "core/timing.hpp"

namespace qcd::design {

namespace {

std::string fmt(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

std::string label(int channel, Gain g) {
  return std::string(kChannelNames[std::size_t(channel)]) + "." + std::string(kGainNames[std::size_t(g)]);
}

double kd_effective(const ControllerConfig<double>& c, int ch) {
  return c.type == ControllerType::smc_bs ? 1.0 : c.gains[std::size_t(ch)].kd;
}

}  // namespace

bool parse_gain(std::string_view text, Gain* out) {
  for (int i = 0; i < kGainCount; ++i)
    if (kGainNames[std::size_t(i)] == text) {
      if (out) *out = Gain(i);
      return true;
    }
  return false;
}

bool gain_used(ControllerType type, Gain g) {
  switch (type) {
    case ControllerType::pfoid_smc_bs: return true;
    case ControllerType::pid_smc:
      return g == Gain::kp || g == Gain::ki || g == Gain::kd || g == Gain::lambda || g == Gain::k;
    case ControllerType::smc_bs: return g == Gain::lambda || g == Gain::k || g == Gain::eta;
  }
  return false;
}

int jet_size_for(int n) {
  // No Jet<4>: it took GCC 112 s to compile (Jet<10> 26 s) for problems
  // of at most 4 parameters, which Jet<10> runs fast enough.
  for (int size : {10, 18, 30, 50})
    if (n <= size) return size;
  return 0;
}

// ---------------------------------------------------------------------------
// ParameterSpace

bool ParameterSpace::is_valid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(margin >= 0.0 && std::isfinite(margin))) return fail("margin: expected a number >= 0, found " + fmt(margin));
  for (int c = 0; c < kChannelCount; ++c)
    if (!(d_plus(c) >= 0.0 && std::isfinite(d_plus(c))))
      return fail("d_plus." + std::string(kChannelNames[std::size_t(c)]) + ": expected a finite number >= 0, found " +
                  fmt(d_plus(c)));
  const Vec6<double> beta = channel_input_gains(initial.nominal);
  int free_count = 0;
  for (int c = 0; c < kChannelCount; ++c) {
    const ChannelGains<double>& g0 = initial.gains[std::size_t(c)];
    for (int i = 0; i < kGainCount; ++i) {
      const Gain g = Gain(i);
      const ParameterBound& b = gains[std::size_t(c)][std::size_t(i)];
      const std::string name = label(c, g);
      if (!(b.lower <= b.upper) || std::isnan(b.lower) || !std::isfinite(b.lower))
        return fail(name + ": infeasible bounds, expected lower <= upper with a finite lower, found [" + fmt(b.lower) +
                    ", " + fmt(b.upper) + "]");
      if (b.lower < 0.0) return fail(name + ": gains are nonnegative, found lower bound " + fmt(b.lower));
      const double v = gain_value(g0, g);
      if (b.free) {
        if (!gain_used(initial.type, g))
          return fail(name + ": the " + std::string(to_string(initial.type)) + " law does not use this gain; it cannot be free");
        if (!(b.lower < b.upper))
          return fail(name + ": a free gain needs lower < upper, found [" + fmt(b.lower) + ", " + fmt(b.upper) + "]");
        if (g == Gain::kd && !(b.lower > 0.0)) return fail(name + ": kd divides the control law; expected a lower bound > 0");
        ++free_count;
      } else if (gain_used(initial.type, g) && (v < b.lower || v > b.upper)) {
        return fail(name + ": fixed at " + fmt(v) + ", outside its bounds [" + fmt(b.lower) + ", " + fmt(b.upper) + "]");
      }
    }
    if (!enforce_stability) continue;
    // SPEC §8 nominal inequalities, with the margin.
    const auto& bl = gains[std::size_t(c)][std::size_t(Gain::lambda)];
    const auto& bk = gains[std::size_t(c)][std::size_t(Gain::k)];
    const auto& bd = gains[std::size_t(c)][std::size_t(Gain::kd)];
    const bool kd_free = bd.free && initial.type != ControllerType::smc_bs;
    const double need = 1.0 + margin;
    const std::string ch(kChannelNames[std::size_t(c)]);
    if (!bl.free && !kd_free) {
      const double rhs = need / (beta(c) * kd_effective(initial, c));
      if (!(g0.lambda > rhs))
        return fail(ch + ".lambda: fixed at " + fmt(g0.lambda) + " with kd fixed, it violates lambda > (1+margin)/(beta kd) = " +
                    fmt(rhs));
    } else if (!bl.free && kd_free) {
      const double kd_floor = std::max(bd.lower, need / (beta(c) * g0.lambda));
      if (!(g0.lambda > 0.0) || !(kd_floor < bd.upper))
        return fail(ch + ": infeasible bound set: with lambda fixed at " + fmt(g0.lambda) +
                    ", lambda > (1+margin)/(beta kd) needs kd > " + fmt(need / (beta(c) * g0.lambda)) +
                    ", but kd's upper bound is " + fmt(bd.upper));
    } else {
      const double kd_hi = kd_free ? bd.upper : kd_effective(initial, c);
      const double floor_best = need / (beta(c) * kd_hi);  // the least λ the inequality allows
      if (!(std::max(bl.lower, floor_best) < bl.upper))
        return fail(ch + ": infeasible bound set: lambda > (1+margin)/(beta kd) needs lambda > " + fmt(floor_best) +
                    " even at kd = " + fmt(kd_hi) + ", but lambda's upper bound is " + fmt(bl.upper));
    }
    const double k_floor = need * d_plus(c) / beta(c);
    if (!bk.free) {
      if (!(g0.k > d_plus(c) / beta(c)) || (d_plus(c) > 0 && !(g0.k >= k_floor)))
        return fail(ch + ".k: fixed at " + fmt(g0.k) + ", it violates k > (1+margin) d+/beta = " + fmt(k_floor));
    } else if (!(std::max(bk.lower, k_floor) < bk.upper)) {
      return fail(ch + ": infeasible bound set: k > (1+margin) d+/beta needs k > " + fmt(k_floor) +
                  ", but k's upper bound is " + fmt(bk.upper));
    }
  }
  for (const auto* o : {&order_a, &order_b}) {
    const std::string name = o == &order_a ? "a" : "b";
    const double v = o == &order_a ? initial.gains[0].a : initial.gains[0].b;
    if (!(o->lower > 0.0 && o->upper < 1.0 && o->lower < o->upper))
      return fail("order " + name + ": infeasible bounds, expected 0 < lower < upper < 1, found [" + fmt(o->lower) + ", " +
                  fmt(o->upper) + "]");
    if (o->free) {
      if (initial.type != ControllerType::pfoid_smc_bs) return fail("order " + name + ": only PFOID-SMC-BS has fractional orders");
      ++free_count;
    } else if (initial.type == ControllerType::pfoid_smc_bs && (v < o->lower || v > o->upper)) {
      return fail("order " + name + ": fixed at " + fmt(v) + ", outside its bounds [" + fmt(o->lower) + ", " + fmt(o->upper) + "]");
    }
  }
  if (free_count == 0) return fail("no free parameter: free at least one gain or order");
  if (free_count > kMaxFreeParameters)
    return fail("too many free parameters: " + std::to_string(free_count) + " (at most " + std::to_string(kMaxFreeParameters) + ")");
  return true;
}

// ---------------------------------------------------------------------------
// Parameterisation

Parameterisation::Parameterisation(const ParameterSpace& space) : space_(space) {
  std::string error;
  if (!space.is_valid(&error)) throw std::invalid_argument(error);
  beta_ = channel_input_gains(space.initial.nominal);
  const double need = 1.0 + space.margin;
  const bool pfoid = space.initial.type == ControllerType::pfoid_smc_bs;
  for (int c = 0; c < kChannelCount; ++c) {
    const auto& bounds = space.gains[std::size_t(c)];
    const ChannelGains<double>& g0 = space.initial.gains[std::size_t(c)];
    int kd_entry = -1;
    for (int i = 0; i < kGainCount; ++i) {
      const ParameterBound& b = bounds[std::size_t(i)];
      if (!b.free) continue;
      Entry e{Kind::direct, c, Gain(i), b.lower, b.upper, -1};
      if (space.enforce_stability) {
        if (e.gain == Gain::k) e.lower = std::max(e.lower, need * space.d_plus(c) / beta_(c));
        if (e.gain == Gain::kd) {
          const ParameterBound& bl = bounds[std::size_t(Gain::lambda)];
          // λ fixed: kd > (1+margin)/(β λ); λ free with a finite upper: λmin(kd) < upper.
          const double lam = bl.free ? bl.upper : g0.lambda;
          if (std::isfinite(lam)) e.lower = std::max(e.lower, need / (beta_(c) * lam) * (1.0 + 1e-9));
          kd_entry = int(entries_.size());
        }
        if (e.gain == Gain::lambda) e.kind = Kind::lambda_stable;
      }
      entries_.push_back(e);
    }
    for (auto& e : entries_)
      if (e.channel == c && e.kind == Kind::lambda_stable) e.kd_index = kd_entry;
  }
  if (pfoid && space.order_a.free) entries_.push_back({Kind::order_a, 0, Gain::kp, space.order_a.lower, space.order_a.upper, -1});
  if (pfoid && space.order_b.free) entries_.push_back({Kind::order_b, 0, Gain::kp, space.order_b.lower, space.order_b.upper, -1});
}

std::vector<std::string> Parameterisation::names() const {
  std::vector<std::string> out;
  for (const Entry& e : entries_) {
    if (e.kind == Kind::order_a) out.emplace_back("a");
    else if (e.kind == Kind::order_b) out.emplace_back("b");
    else out.push_back(label(e.channel, e.gain));
  }
  return out;
}

double Parameterisation::lambda_floor(const Entry& e, double kd) const {
  return std::max(e.lower, (1.0 + space_.margin) / (beta_(e.channel) * kd));
}

std::vector<double> Parameterisation::initial_raw() const {
  std::vector<double> raw(entries_.size());
  const ControllerConfig<double>& c0 = space_.initial;
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    const Entry& e = entries_[i];
    double v = 0.0;
    if (e.kind == Kind::order_a) v = c0.gains[0].a;
    else if (e.kind == Kind::order_b) v = c0.gains[0].b;
    else v = gain_value(c0.gains[std::size_t(e.channel)], e.gain);
    if (e.kind != Kind::lambda_stable) {
      // Strict stability floors (k, kd) are moved 10 % inside.
      const bool strict = space_.enforce_stability && (e.gain == Gain::k || e.gain == Gain::kd) && e.kind == Kind::direct;
      if (v <= e.lower && strict && e.lower > 0.0) v = std::isfinite(e.upper) ? std::min(1.1 * e.lower, 0.5 * (e.lower + e.upper)) : 1.1 * e.lower;
      raw[i] = std::clamp(v, e.lower, e.upper);
    }
  }
  // λ after kd: its floor depends on the (projected) kd.
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    const Entry& e = entries_[i];
    if (e.kind != Kind::lambda_stable) continue;
    double kd = kd_effective(c0, e.channel);
    if (e.kd_index >= 0 && c0.type != ControllerType::smc_bs) kd = raw[std::size_t(e.kd_index)];
    const double floor = lambda_floor(e, kd);
    double target = std::max(c0.gains[std::size_t(e.channel)].lambda, 1.1 * floor);
    if (std::isfinite(e.upper)) {
      target = std::min(target, floor + 0.9 * (e.upper - floor));
      const double s = std::clamp((target - floor) / (e.upper - floor), 1e-9, 1.0 - 1e-9);
      raw[i] = std::log(s / (1.0 - s));
    } else {
      const double y = std::max(target - floor, 1e-9);
      raw[i] = y > 30.0 ? y : std::log(std::expm1(y));
    }
  }
  return raw;
}

std::vector<double> Parameterisation::raw_lower() const {
  std::vector<double> out;
  for (const Entry& e : entries_) out.push_back(e.kind == Kind::lambda_stable ? -30.0 : e.lower);
  return out;
}

std::vector<double> Parameterisation::raw_upper() const {
  std::vector<double> out;
  for (const Entry& e : entries_) out.push_back(e.kind == Kind::lambda_stable ? 30.0 : e.upper);
  return out;
}

std::vector<double> Parameterisation::values(const double* raw) const {
  const ControllerConfig<double> c = config<double>(raw);
  std::vector<double> out;
  for (const Entry& e : entries_) {
    if (e.kind == Kind::order_a) out.push_back(c.gains[0].a);
    else if (e.kind == Kind::order_b) out.push_back(c.gains[0].b);
    else out.push_back(gain_value(c.gains[std::size_t(e.channel)], e.gain));
  }
  return out;
}

std::vector<double> Parameterisation::value_jacobian(const double* raw) const {
  const int n = size();
  std::vector<double> jac(std::size_t(n * n), 0.0);
  std::vector<double> x(raw, raw + n);
  for (int j = 0; j < n; ++j) {
    const double h = 1e-6 * std::max(1.0, std::abs(x[std::size_t(j)]));
    std::vector<double> xp = x, xm = x;
    xp[std::size_t(j)] += h;
    xm[std::size_t(j)] -= h;
    const auto vp = values(xp.data()), vm = values(xm.data());
    for (int i = 0; i < n; ++i) jac[std::size_t(i * n + j)] = (vp[std::size_t(i)] - vm[std::size_t(i)]) / (2 * h);
  }
  return jac;
}

// ---------------------------------------------------------------------------

bool SynthesisOptions::is_valid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!space.is_valid(error)) return false;
  if (scenarios.empty()) return fail("scenarios: expected at least one scenario, found none");
  for (const auto& s : scenarios) {
    std::string why;
    if (!s.sim.is_valid(&why)) return fail("scenario " + s.name + ": " + why);
    if (!(s.weight > 0.0 && std::isfinite(s.weight))) return fail("scenario " + s.name + ": weight must be > 0");
    if (!s.disturbances.is_valid(&why)) return fail("scenario " + s.name + ": " + why);
    for (const SettlePenalty& p : s.settle)
      if (!(p.channel >= 0 && p.channel < kChannelCount && p.band > 0.0 && p.target > 0.0 && p.target <= p.band &&
            p.after >= 0.0 && std::isfinite(p.band) && std::isfinite(p.after)))
        return fail("scenario " + s.name + ": a settle penalty needs a channel, band > 0, 0 < target <= band, after >= 0");
  }
  if (!(dt_ctrl >= 0.0 && std::isfinite(dt_ctrl))) return fail("dt_ctrl: expected a period >= 0 (0: the scenario's)");
  if (!(boundary_layer >= 0.0)) return fail("boundary_layer: expected >= 0");
  if (!(fractional_tolerance >= 1e-13 && fractional_tolerance <= 1e-1)) return fail("fractional_tolerance: expected 1e-13 .. 0.1");
  if (samples < 1) return fail("samples: expected at least 1");
  if (max_iterations < 0) return fail("max_iterations: expected >= 0");
  if (num_threads < 1) return fail("threads: expected at least 1");
  for (int c = 0; c < kChannelCount; ++c)
    if (!(weights.tracking(c) >= 0.0)) return fail("weights.tracking: expected nonnegative weights");
  if (!(weights.effort >= 0.0) || !(weights.chattering >= 0.0)) return fail("weights: effort and chattering must be >= 0");
  if (!(weights.requirements >= 0.0 && std::isfinite(weights.requirements)))
    return fail("weights.requirements: expected a weight >= 0");
  return true;
}

std::vector<Inequality> nominal_inequalities(const ControllerConfig<double>& config, const Vec6<double>& d_plus) {
  const Vec6<double> beta = channel_input_gains(config.nominal);
  std::vector<Inequality> out;
  for (int c = 0; c < kChannelCount; ++c) {
    const ChannelGains<double>& g = config.gains[std::size_t(c)];
    const double kd = kd_effective(config, c);
    out.push_back({c, "lambda > 1/(beta kd)", g.lambda, 1.0 / (beta(c) * kd)});
    out.push_back({c, "k > d+/beta", g.k, d_plus(c) / beta(c)});
  }
  return out;
}

ScenarioEvaluation evaluate_scenario(const ControllerConfig<double>& config, const DesignScenario& sc) {
  ScenarioEvaluation ev;
  ev.name = sc.name;
  ClosedLoopRecord rec;
  rec.reserve(std::size_t(sc.sim.steps()) + 1);
  DisturbanceModel<double> dist(sc.disturbances, sc.plant);
  const auto reference = [&](double t) { return to_flight_reference(evaluate(sc.trajectory, t)); };
  ev.result = run_closed_loop(sc.plant, config, reference, dist, sc.sim, sc.x0,
                              [&](const ClosedLoopView<double>& v) { rec.add(v); });
  const auto* step = std::get_if<StepTrajectory>(&sc.trajectory);
  MetricOptions mo;
  if (step) mo.regulation_scale = (step->to() - step->from()).cwiseAbs().maxCoeff();
  ev.metrics = record_metrics(rec, step != nullptr, mo);
  ev.summed_rmse = 0.0;
  for (const ChannelMetrics& m : ev.metrics) ev.summed_rmse += m.rmse.value_or(0.0);
  if (ev.result.status != SimStatus::ok) ev.summed_rmse = std::numeric_limits<double>::infinity();
  return ev;
}

namespace detail {


std::unique_ptr<ceres::CostFunction> scenario_cost(const Parameterisation* p, const ScenarioResiduals* m) {
  switch (jet_size_for(p->size())) {
    case 10: return make_scenario_cost<10>(p, m);
    case 18: return make_scenario_cost<18>(p, m);
    case 30: return make_scenario_cost<30>(p, m);
    case 50: return make_scenario_cost<50>(p, m);
  }
  throw std::invalid_argument("too many free parameters");
}

std::unique_ptr<ceres::CostFunction> fit_cost(const Parameterisation* p, const FitResiduals* m) {
  switch (jet_size_for(p->size())) {
    case 10: return make_fit_cost<10>(p, m);
    case 18: return make_fit_cost<18>(p, m);
    case 30: return make_fit_cost<30>(p, m);
    case 50: return make_fit_cost<50>(p, m);
  }
  throw std::invalid_argument("too many free parameters");
}

GradientCheck check_jacobian(const std::vector<const ceres::CostFunction*>& costs, const std::vector<std::string>& names,
                             const std::vector<double>& x0, const std::vector<double>& lower,
                             const std::vector<double>& upper, int threads) {
  const auto t0 = std::chrono::steady_clock::now();
  GradientCheck out;
  const int n = int(x0.size());
  std::vector<std::vector<double>> jac(costs.size());
  std::vector<int> rows(costs.size());
  bool ok = true;
  std::mutex mu;
  parallel_for(int(costs.size()), threads, [&](int s) {
    rows[std::size_t(s)] = costs[std::size_t(s)]->num_residuals();
    std::vector<double> r(static_cast<std::size_t>(rows[std::size_t(s)]));
    jac[std::size_t(s)].assign(std::size_t(rows[std::size_t(s)]) * std::size_t(n), 0.0);
    const double* p[] = {x0.data()};
    double* j[] = {jac[std::size_t(s)].data()};
    if (!costs[std::size_t(s)]->Evaluate(p, r.data(), j)) {
      std::lock_guard<std::mutex> lock(mu);
      ok = false;
    }
  });
  if (!ok) return out;
  std::vector<double> diff(std::size_t(n), 0.0), ref(std::size_t(n), 0.0);
  parallel_for(n, threads, [&](int k) {
    double h = 1e-6 * std::max(1.0, std::abs(x0[std::size_t(k)]));
    // Stay inside the bounds (one-sided span shrinks the step instead).
    h = std::min({h, std::max(1e-12, 0.5 * (x0[std::size_t(k)] - lower[std::size_t(k)])),
                  std::max(1e-12, 0.5 * (upper[std::size_t(k)] - x0[std::size_t(k)]))});
    double num = 0.0, den = 0.0;
    for (std::size_t s = 0; s < costs.size(); ++s) {
      std::vector<double> xp = x0, xm = x0, rp(static_cast<std::size_t>(rows[s])), rm(static_cast<std::size_t>(rows[s]));
      xp[std::size_t(k)] += h;
      xm[std::size_t(k)] -= h;
      const double* pp[] = {xp.data()};
      const double* pm[] = {xm.data()};
      if (!costs[s]->Evaluate(pp, rp.data(), nullptr) || !costs[s]->Evaluate(pm, rm.data(), nullptr)) continue;
      for (int i = 0; i < rows[s]; ++i) {
        const double fd = (rp[std::size_t(i)] - rm[std::size_t(i)]) / (2 * h);
        const double ad = jac[s][std::size_t(i) * std::size_t(n) + std::size_t(k)];
        num += (fd - ad) * (fd - ad);
        den += fd * fd;
      }
    }
    diff[std::size_t(k)] = std::sqrt(num);
    ref[std::size_t(k)] = std::sqrt(den);
  });
  const double largest = *std::max_element(ref.begin(), ref.end());
  out.done = true;
  for (int k = 0; k < n; ++k) {
    // Relative to the column, with a floor of 1e-6 of the largest column so a
    // parameter the cost hardly sees does not report round-off as an error.
    const double rel = diff[std::size_t(k)] / std::max(ref[std::size_t(k)], 1e-6 * largest + 1e-300);
    if (rel >= out.worst_relative_difference) {
      out.worst_relative_difference = rel;
      out.worst_parameter = names[std::size_t(k)];
    }
  }
  out.seconds = seconds_since(t0);
  return out;
}

bool ScenarioResiduals::tracking_rms(const ControllerConfig<double>& cfg, Vec6<double>* rms) const {
  ScenarioResiduals plain = *this;
  plain.tracking_scale.setOnes();
  plain.weights.tracking.setOnes();
  std::vector<double> r(std::size_t(plain.residual_count()));
  if (!plain.evaluate(cfg, r.data())) return false;
  // Each tracking residual is sqrt(w_s·stride·dt/T)·e.
  const double w = scenario->weight * stride * sim.dt_ctrl / sim.duration;
  const int per = per_sample();
  for (int c = 0; c < kChannelCount; ++c) {
    double sum = 0.0;
    for (int j = 0; j < samples; ++j) sum += r[std::size_t(j * per + c)] * r[std::size_t(j * per + c)];
    (*rms)(c) = std::sqrt(sum / (w * samples));
  }
  return true;
}

SolveOutcome solve_bounded(ceres::Problem* problem, std::vector<double>* x, const std::vector<double>& lo,
                           const std::vector<double>& hi, int max_iterations, double function_tolerance, int threads,
                           LineSearch line_search, ceres::IterationCallback* callback) {
  for (std::size_t i = 0; i < x->size(); ++i) {
    if (std::isfinite(lo[i])) problem->SetParameterLowerBound(x->data(), int(i), lo[i]);
    if (std::isfinite(hi[i])) problem->SetParameterUpperBound(x->data(), int(i), hi[i]);
  }
  ceres::Solver::Options o;
  o.minimizer_type = ceres::TRUST_REGION;
  o.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  o.linear_solver_type = ceres::DENSE_QR;
  o.max_num_iterations = max_iterations;
  o.function_tolerance = function_tolerance;
  o.gradient_tolerance = 1e-12;
  o.parameter_tolerance = 1e-10;
  o.num_threads = threads;
  o.update_state_every_iteration = true;
  // The projected line search Ceres runs on bounded problems: quadratic
  // interpolation needs only costs at its trial steps (double runs); the
  // default cubic asks a Jacobian — a whole Jet run — at every trial.
  o.line_search_interpolation_type = line_search == LineSearch::quadratic ? ceres::QUADRATIC : ceres::CUBIC;
  o.minimizer_progress_to_stdout = false;
  o.logging_type = ceres::SILENT;
  o.callbacks.push_back(callback);
  ceres::Solver::Summary summary;
  ceres::Solve(o, problem, &summary);
  SolveOutcome out;
  out.initial_cost = summary.initial_cost;
  out.final_cost = summary.final_cost;
  out.usable = summary.IsSolutionUsable();
  out.termination = std::string(ceres::TerminationTypeToString(summary.termination_type)) + ": " + summary.message;
  out.full_report = summary.FullReport();
  return out;
}

}  // namespace detail

SynthesisSummary synthesize(const SynthesisOptions& options) {
  std::string error;
  SynthesisSummary out;
  if (!options.is_valid(&error)) {  // a reported result, not an exception (issue 21)
    out.termination = "invalid options: " + error;
    return out;
  }
  const auto t0 = std::chrono::steady_clock::now();
  out.initial = options.space.initial;

  // The design configuration: smooth switching, the design's SOE tolerance,
  // and smooth limits: the tilt clip has a kink and the conditional
  // anti-windup switches the x, y integrators on and off with it (a jump of
  // the cost in every gain); design runs use a smooth saturation and a smooth
  // gate instead (ControllerConfig::smooth_limits). The evaluation keeps the
  // case's own limits.
  ParameterSpace design_space = options.space;
  ControllerConfig<double>& dc = design_space.initial;
  if (dc.switching == Switching::sign) dc.switching = Switching::tanh;
  if (options.boundary_layer > 0.0) dc.boundary_layer = options.boundary_layer;
  dc.smooth_limits = true;
  dc.fractional.tolerance = std::max(dc.fractional.tolerance, options.fractional_tolerance);
  const Parameterisation param(design_space);
  out.names = param.names();
  out.jet_size = jet_size_for(param.size());

  std::vector<detail::ScenarioResiduals> models(options.scenarios.size());
  for (std::size_t s = 0; s < models.size(); ++s) {
    const DesignScenario& sc = options.scenarios[s];
    detail::ScenarioResiduals& m = models[s];
    m.scenario = &sc;
    m.sim = sc.sim;
    if (options.dt_ctrl > 0.0) {
      m.sim.dt_ctrl = options.dt_ctrl;
      const double plant_step = sc.sim.dt_ctrl / sc.sim.substeps;
      m.sim.substeps = std::max(1, int(std::lround(options.dt_ctrl / plant_step)));
    }
    const long steps = m.sim.steps();
    m.stride = int(std::max<long>(1, steps / options.samples));
    m.samples = int(steps / m.stride);
    m.weights = options.weights;
    m.sim.interrupt = options.interrupt;  // Ctrl-C inside a design run: the run fails, Ceres stops
    m.level_attitude = std::holds_alternative<StepTrajectory>(sc.trajectory);
  }
  std::vector<double> x = param.initial_raw();
  if (options.weights.normalise_tracking) {
    const ControllerConfig<double> start = param.config<double>(x.data());
    std::vector<Vec6<double>> rms(models.size(), Vec6<double>::Zero());
    parallel_for(int(models.size()), options.num_threads, [&](int s) {
      if (!models[std::size_t(s)].tracking_rms(start, &rms[std::size_t(s)])) rms[std::size_t(s)].setZero();
    });
    // Channels far below the largest RMSE add nothing to the summed RMSE;
    // floored at 1 % of it, they do not dominate the cost either.
    double largest = 0.0;
    for (const auto& r : rms) largest = std::max(largest, r.maxCoeff());
    const double floor = std::max(kNormalisationFloor * largest, 1e-12);
    for (std::size_t s = 0; s < models.size(); ++s)
      for (int c = 0; c < kChannelCount; ++c)
        models[s].tracking_scale(c) = 1.0 / std::sqrt(std::max(rms[s](c), floor));
  }

  const std::vector<double> lo = param.raw_lower(), hi = param.raw_upper();
  out.initial_values = param.values(x.data());

  // Longest runs first: Ceres hands the residual blocks to its threads in
  // order, so this is longest-processing-time scheduling. With the default
  // case's helix (25 000 design steps) last, one thread ran two 7 500-step
  // runs and then the helix while the other idled.
  std::vector<std::size_t> order(models.size());
  for (std::size_t s = 0; s < order.size(); ++s) order[s] = s;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return models[a].sim.steps() * models[a].sim.substeps > models[b].sim.steps() * models[b].sim.substeps;
  });
  ceres::Problem problem;
  std::vector<const ceres::CostFunction*> costs;
  for (const std::size_t s : order) {
    const detail::ScenarioResiduals& m = models[s];
    ceres::CostFunction* cost = detail::scenario_cost(&param, &m).release();
    costs.push_back(cost);
    problem.AddResidualBlock(cost, nullptr, x.data());
  }
  const auto stopped = [&] { return options.interrupt && options.interrupt->load(); };
  if (options.check_gradient && !stopped()) {
    out.gradient_check = detail::check_jacobian(costs, out.names, x, lo, hi, options.num_threads);
    if (options.progress)
      std::fprintf(stderr, "synthesize: Jacobian vs central differences at the first iterate: worst relative difference %.3g (%s), %.1f s\n",
                   out.gradient_check.worst_relative_difference, out.gradient_check.worst_parameter.c_str(),
                   out.gradient_check.seconds);
  }

  detail::Progress progress(&out.iterations, options.progress, options.interrupt, &out.partial, "synthesize:");
  const detail::SolveOutcome solved = detail::solve_bounded(&problem, &x, lo, hi, options.max_iterations,
                                                            options.function_tolerance, options.num_threads,
                                                            options.line_search, &progress);
  solved.copy_to(&out);
  if (stopped()) {  // also when a design run was cut short and Ceres ended at the start
    out.partial = true;
    if (!out.usable) out.termination = "interrupted before the first iteration (" + out.termination + ")";
  }
  out.final_values = param.values(x.data());

  // Evaluate with the case's own switching and dt.
  const ControllerConfig<double> designed = param.config<double>(x.data());
  out.final = options.space.initial;
  out.final.gains = designed.gains;

  const int ns = int(options.scenarios.size());
  out.before.resize(std::size_t(ns));
  out.after.resize(std::size_t(ns));
  parallel_for(2 * ns, options.num_threads, [&](int i) {
    const DesignScenario& sc = options.scenarios[std::size_t(i % ns)];
    if (i < ns) out.before[std::size_t(i)] = evaluate_scenario(out.initial, sc);
    else out.after[std::size_t(i - ns)] = evaluate_scenario(out.final, sc);
  });
  out.inequalities_before = nominal_inequalities(out.initial, options.space.d_plus);
  out.inequalities_after = nominal_inequalities(out.final, options.space.d_plus);
  out.seconds = seconds_since(t0);
  return out;
}

}  // namespace qcd::design
