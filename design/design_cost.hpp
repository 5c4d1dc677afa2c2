#pragma once
/// Internal to qcd::design: the residual models of synthesis and fitting,
/// templated on the scalar, and the Ceres cost function that evaluates one
/// of them with ceres::Jet<double, N> (one forward pass through the whole
/// simulation gives all N derivatives; N is the smallest instantiated width
/// that fits the free parameters, jet_size_for()).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include <ceres/ceres.h>

#include "core/closed_loop.hpp"
#include "core/disturbance_model.hpp"
#include "core/trajectories.hpp"
#include "design/flatten.hpp"
#include "core/parallel.hpp"
#include "design/synthesize.hpp"
#include "core/timing.hpp"

namespace qcd::design::detail {

/// Synthesis residuals of one scenario, sampled every `stride` design steps:
/// per sample and channel sqrt(w_s w_c Δ/T)·e_c, then (if weighted) the
/// effort sqrt(w_s w_u Δ/T)·u_c and the chattering
/// sqrt(w_s w_ch/T·(Σ_window (u_{j}−u_{j−1})²/dt + ε)), Δ = stride·dt.
struct ScenarioResiduals {
  const DesignScenario* scenario = nullptr;
  SimOptions sim;       ///< design run (dt may be coarser than the scenario's)
  int stride = 1;
  int samples = 0;
  ResidualWeights weights;
  bool level_attitude = false;  ///< step trajectory: φ, θ errors are −φ, −θ (regulation about 0)
  Vec6<double> tracking_scale = Vec6<double>::Ones();  ///< per channel, multiplies the tracking residual

  int settle_count() const { return weights.requirements > 0 ? int(scenario->settle.size()) : 0; }
  int per_sample() const {
    return 6 + (weights.effort > 0 ? 6 : 0) + (weights.chattering > 0 ? 6 : 0) + settle_count();
  }
  int residual_count() const { return samples * per_sample(); }

  /// Per channel, the RMS of the sampled tracking error of a double run
  /// (through evaluate(), so the same samples the cost sees); false when the run fails.
  bool tracking_rms(const ControllerConfig<double>& cfg, Vec6<double>* rms) const;

  template <class T>
  bool evaluate(const ControllerConfig<T>& cfg, T* r) const {
    using std::sqrt;
    const DesignScenario& sc = *scenario;
    DisturbanceModel<T> dist(sc.disturbances, sc.plant);
    const auto reference = [&](double t) { return to_flight_reference<T>(qcd::evaluate(sc.trajectory, t)); };
    const double dt = sim.dt_ctrl, T_run = sim.duration;
    const double w_track = sc.weight * stride * dt / T_run;
    const double w_effort = sc.weight * weights.effort * stride * dt / T_run;
    const double w_chat = sc.weight * weights.chattering / T_run;
    const double w_req = sc.weight * weights.requirements * stride * dt / T_run;
    const int n_settle = settle_count();
    std::array<T, kChannelCount> u_prev{}, chat{};
    for (auto& c : chat) c = T(0.0);
    long k = -1;
    int filled = 0;
    const int per = per_sample();
    // The vehicle's parameters stay doubles (sc.plant): nothing is
    // differentiated with respect to them here, and a double times a Jet is
    // half the work of a Jet times a Jet whose derivatives are zero
    // (core/simulate.hpp takes the parameters' scalar apart from the state's).
    const SimResult res = run_closed_loop(sc.plant, cfg, reference, dist, sim, Vec12<T>(sc.x0.cast<T>()),
                                          [&](const ClosedLoopView<T>& v) {
      ++k;
      for (int c = 0; c < kChannelCount; ++c) {
        const T& u = v.channels[c].u;
        if (k > 0) {
          const T du = u - u_prev[c];
          chat[c] += du * du / T(dt);
        }
        u_prev[c] = u;
      }
      if (k == 0 || k % stride != 0 || filled >= samples) return;
      T* out = r + std::size_t(filled) * std::size_t(per);
      int j = 0;
      for (int c = 0; c < kChannelCount; ++c) {
        T e = v.channels[c].err;
        if (level_attitude && (c == kChPhi || c == kChTheta)) e = -v.step.state(kChannelState[c]);
        out[j++] = T(sqrt(w_track * weights.tracking(c)) * tracking_scale(c)) * e;
      }
      if (weights.effort > 0)
        for (int c = 0; c < kChannelCount; ++c) out[j++] = T(sqrt(w_effort)) * v.channels[c].u;
      if (weights.chattering > 0)
        for (int c = 0; c < kChannelCount; ++c) {
          out[j++] = sqrt(T(w_chat) * (chat[c] + T(1e-12)));
          chat[c] = T(0.0);
        }
      for (int q = 0; q < n_settle; ++q) {
        const SettlePenalty& pen = sc.settle[std::size_t(q)];
        const T& e = v.channels[pen.channel].err;
        const T excess = (value_of(e) < 0 ? T(-e) : e) - T(pen.target);
        out[j++] = v.step.t >= pen.after && value_of(excess) > 0 ? T(sqrt(w_req) / pen.band) * excess : T(0.0);
      }
      ++filled;
    });
    return res.status == SimStatus::ok && filled == samples;
  }
};

/// Fit residuals: (x_sim,i(t_j) − x_data,i(t_j))/σ_i for each recorded
/// sample j and fitted state i, x_sim linearly interpolated between the
/// control instants around t_j (t measured from the first sample).
struct FitResiduals {
  QuadParams plant;
  const ReferenceTrajectory* reference = nullptr;
  DisturbanceOptions disturbances;
  SimOptions sim;
  Vec12<double> x0 = Vec12<double>::Zero();
  std::vector<int> states;               ///< fitted state indices
  std::vector<double> inv_sigma;         ///< per fitted state
  std::vector<long> step;                ///< per sample: control instant k ≤ t_j/dt
  std::vector<double> frac;              ///< per sample: (t_j − k dt)/dt
  std::vector<std::vector<double>> data; ///< per sample: the fitted states' recorded values

  int residual_count() const { return int(step.size() * states.size()); }

  template <class T>
  bool evaluate(const ControllerConfig<T>& cfg, T* r) const {
    DisturbanceModel<T> dist(disturbances, plant);
    const auto ref = [&](double t) { return to_flight_reference<T>(qcd::evaluate(*reference, t)); };
    const std::size_t n = step.size(), m = states.size();
    std::size_t next = 0;  // first sample not yet completed
    Vec12<T> previous = Vec12<T>::Zero();
    long k = -1;
    const SimResult res = run_closed_loop(plant, cfg, ref, dist, sim, Vec12<T>(x0.cast<T>()), [&](const ClosedLoopView<T>& v) {
      ++k;
      const Vec12<T> x = v.step.state.template head<12>();
      // Samples in [t_{k−1}, t_k] interpolate between previous and x.
      while (next < n && step[next] + 1 <= k) {
        const double f = step[next] + 1 == k ? frac[next] : 1.0;
        for (std::size_t i = 0; i < m; ++i) {
          const int s = states[i];
          const T xi = previous(s) + T(f) * (x(s) - previous(s));
          r[next * m + i] = (xi - T(data[next][i])) * T(inv_sigma[i]);
        }
        ++next;
      }
      // A sample exactly at t_k (frac 0) is complete now.
      while (next < n && step[next] == k && frac[next] == 0.0) {
        for (std::size_t i = 0; i < m; ++i) {
          const int s = states[i];
          r[next * m + i] = (x(s) - T(data[next][i])) * T(inv_sigma[i]);
        }
        ++next;
      }
      previous = x;
    });
    return res.status == SimStatus::ok && next == n;
  }
};

/// Only the widest Jet's synthesis run (ScenarioResiduals) is flattened, in
/// builds with QCD_FLATTEN_DESIGN_JETS (the default): 1.4–1.5× faster (the
/// default synthesis case single-threaded, 3 iterations: 22.4 s → 15.3 s, same
/// iterates). It costs GCC 2 min for that one file (23 s → 144 s); flattening
/// the 50-parameter fit run too took 287 s, and a fit is not the design loop's
/// inner loop. Problems up to 30 parameters are fast enough without it.
#if defined(QCD_FLATTEN_DESIGN_JETS) && QCD_FLATTEN_DESIGN_JETS
inline constexpr int kFlattenedJetWidth = 50;
#else
inline constexpr int kFlattenedJetWidth = 1 << 30;  // none
#endif

/// A ceres::CostFunction with one parameter block (the raw vector of a
/// Parameterisation) evaluating `Model` in double or in Jet<double, N>.
template <int N, class Model>
class ClosedLoopCost final : public ceres::CostFunction {
 public:
  ClosedLoopCost(const Parameterisation* param, const Model* model) : param_(param), model_(model) {
    set_num_residuals(model->residual_count());
    mutable_parameter_block_sizes()->push_back(param->size());
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const int n = param_->size();
    if (jacobians == nullptr || jacobians[0] == nullptr) {
      return model_->evaluate(param_->config<double>(parameters[0]), residuals);
    }
    const int m = num_residuals();
    if (memo_x_.size() == std::size_t(n) && std::equal(memo_x_.begin(), memo_x_.end(), parameters[0])) {
      std::copy(memo_r_.begin(), memo_r_.end(), residuals);
      std::copy(memo_j_.begin(), memo_j_.end(), jacobians[0]);
      return true;
    }
    using J = ceres::Jet<double, N>;
    std::vector<J> raw(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) raw[std::size_t(i)] = J(parameters[0][i], i);
    const ControllerConfig<J> cfg = param_->config<J>(raw.data());
    std::vector<J> r(static_cast<std::size_t>(m));
    bool ok;
    if constexpr (N >= kFlattenedJetWidth && std::is_same_v<Model, ScenarioResiduals>) {
      ok = evaluate_flattened(*model_, cfg, r.data());
    } else {
      ok = model_->evaluate(cfg, r.data());
    }
    if (!ok) return false;
    for (int i = 0; i < m; ++i) {
      residuals[i] = r[std::size_t(i)].a;
      for (int j = 0; j < n; ++j) jacobians[0][std::size_t(i) * std::size_t(n) + std::size_t(j)] = r[std::size_t(i)].v[j];
      if (!std::isfinite(residuals[i])) return false;
    }
    memo_x_.assign(parameters[0], parameters[0] + n);
    memo_r_.assign(residuals, residuals + m);
    memo_j_.assign(jacobians[0], jacobians[0] + std::size_t(m) * std::size_t(n));
    return true;
  }

 private:
  /// The whole run in Jet arithmetic, flattened (design/flatten.hpp).
  template <class J>
  QCD_FLATTEN static bool evaluate_flattened(const Model& model, const ControllerConfig<J>& cfg, J* r) {
    return model.evaluate(cfg, r);
  }

  const Parameterisation* param_;
  const Model* model_;
  /// The last Jacobian evaluation (point, residuals, Jacobian). The check at
  /// the first iterate and Ceres' first iteration ask for the same point: one
  /// Jet run (2.9 s on the default case) instead of two, same numbers. Ceres
  /// evaluates a residual block from one thread at a time, and residual-only
  /// calls (which may run concurrently in the check) do not touch it.
  mutable std::vector<double> memo_x_, memo_r_, memo_j_;
};

/// The instantiated Jet widths (design_cost_<N>.cpp each compile one).
template <int N>
std::unique_ptr<ceres::CostFunction> make_scenario_cost(const Parameterisation* p, const ScenarioResiduals* m);
template <int N>
std::unique_ptr<ceres::CostFunction> make_fit_cost(const Parameterisation* p, const FitResiduals* m);

/// Dispatch on jet_size_for(p->size()).
std::unique_ptr<ceres::CostFunction> scenario_cost(const Parameterisation* p, const ScenarioResiduals* m);
std::unique_ptr<ceres::CostFunction> fit_cost(const Parameterisation* p, const FitResiduals* m);

/// Central differences of every cost in `costs` against their Jacobians at x0.
GradientCheck check_jacobian(const std::vector<const ceres::CostFunction*>& costs, const std::vector<std::string>& names,
                             const std::vector<double>& x0, const std::vector<double>& lower,
                             const std::vector<double>& upper, int threads);

/// Levenberg–Marquardt, dense QR, `threads` threads, state updated every iteration.
/// What fit and synthesize take from one bounded Levenberg–Marquardt solve.
struct SolveOutcome {
  double initial_cost = 0.0, final_cost = 0.0;
  bool usable = false;
  std::string termination;  ///< "CONVERGENCE: …" (Ceres' type and message)
  std::string full_report;

  /// Into a Summary with the same field names (FitSummary, SynthesisSummary).
  template <class Summary>
  void copy_to(Summary* s) const {
    s->initial_cost = initial_cost;
    s->final_cost = final_cost;
    s->usable = usable;
    s->termination = termination;
    s->full_report = full_report;
  }
};

/// The solve both fit and synthesize run: the finite entries of lo and hi as
/// bounds on x's coordinates, dense-QR Levenberg–Marquardt with `callback`
/// (progress, history, Ctrl-C), silent.
SolveOutcome solve_bounded(ceres::Problem* problem, std::vector<double>* x, const std::vector<double>& lo,
                           const std::vector<double>& hi, int max_iterations, double function_tolerance, int threads,
                           LineSearch line_search, ceres::IterationCallback* callback);

/// Progress, history and Ctrl-C for Ceres.
class Progress final : public ceres::IterationCallback {
 public:
  Progress(std::vector<IterationRecord>* history, bool print, const std::atomic<bool>* interrupt, bool* stopped,
           std::string tag)
      : history_(history), print_(print), interrupt_(interrupt), stopped_(stopped), tag_(std::move(tag)) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    elapsed_ += s.iteration_time_in_seconds;
    history_->push_back({s.iteration, s.cost, s.gradient_max_norm, s.step_norm, elapsed_, s.step_is_successful});
    if (print_) {
      // A trial whose run failed has Ceres' DBL_MAX as its cost: not a number to print.
      char cost[32];
      if (s.cost < 1e300) std::snprintf(cost, sizeof cost, "%.6e", s.cost);
      else std::snprintf(cost, sizeof cost, "%-12s", "(run failed)");
      std::fprintf(stderr, "%s iter %3d  cost %s  |grad| %.3e  |step| %.3e  %s  %.1f s\n", tag_.c_str(), s.iteration,
                   cost, s.gradient_max_norm, s.step_norm, s.step_is_successful ? "ok  " : "rej ", elapsed_);
      std::fflush(stderr);
    }
    if (interrupt_ && interrupt_->load()) {
      *stopped_ = true;
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    }
    return ceres::SOLVER_CONTINUE;
  }

 private:
  std::vector<IterationRecord>* history_;
  bool print_;
  const std::atomic<bool>* interrupt_;
  bool* stopped_;
  std::string tag_;
  double elapsed_ = 0.0;
};


#define QCD_DESIGN_INSTANTIATE_COSTS(N)                                                                        \
  template <>                                                                                                  \
  std::unique_ptr<ceres::CostFunction> make_scenario_cost<N>(const Parameterisation* p,                        \
                                                             const ScenarioResiduals* m) {                     \
    return std::make_unique<ClosedLoopCost<N, ScenarioResiduals>>(p, m);                                       \
  }                                                                                                            \
  template <>                                                                                                  \
  std::unique_ptr<ceres::CostFunction> make_fit_cost<N>(const Parameterisation* p, const FitResiduals* m) {    \
    return std::make_unique<ClosedLoopCost<N, FitResiduals>>(p, m);                                            \
  }

}  // namespace qcd::design::detail
