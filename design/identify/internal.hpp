#pragma once
/// Internal to design/identify/: what the stages of identify() share. The
/// public interface is design/identify.hpp; nothing here is used outside
/// this folder.
#include <algorithm>
#include <array>
#include <atomic>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <ceres/ceres.h>

#include "core/parallel.hpp"
#include "design/flatten.hpp"
#include "design/identify.hpp"

namespace qcd::design::identify_detail {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

template <class T> using RateState = Eigen::Matrix<T, 7, 1>;  // [ω (3), actuator states (4)]

// ---- free parameters (parameters.cpp)

/// The vehicle and model terms with the free parameters at their start values.
QuadParams start_vehicle(const IdentificationOptions& opt);
ModelTerms start_terms(const IdentificationOptions& opt);
/// The scale θ = value/scale of a free parameter starting at x0.
double scale_for(const FreeParameter& f, double x0, const QuadParams& p);
bool is_free(const IdentificationOptions& opt, IdentParam id);
const FreeParameter* find_free(const IdentificationOptions& opt, IdentParam id);
/// v inside the free parameter's bounds (a hair inside), v itself when it is not free.
double clamp_to(const IdentificationOptions& opt, IdentParam id, double v);

// ---- the logged commands (flight_log.cpp)

/// The delayed held command of every log step (delayed_command).
/// Only samples [lo, hi) are computed (the others hold the logged command).
std::vector<Vec4<double>> delayed_commands(const FlightLog& log, double delay, std::size_t lo = 0,
                                           std::size_t hi = std::numeric_limits<std::size_t>::max());
/// Whether the lagged commands restart (at the command) at sample k > 0: after
/// a step longer than `gap` or after a sample with all motors off.
inline bool lag_restarts_at(const FlightLog& log, std::size_t k, double gap) {
  return log.t[k] - log.t[k - 1] > gap || log.command[k - 1].maxCoeff() <= 0.0;
}
/// Lagged commands over the whole log (exact zero-order-hold lag), restarted
/// at the command after every gap and every all-motors-off sample; with the
/// delayed commands `u` given, samples [lo, hi) only, the lag started at lo
/// (the caller leaves enough samples before its data).
std::vector<Vec4<double>> lagged_commands(const FlightLog& log, const std::vector<Vec4<double>>& u, double time_constant,
                                          double gap, std::size_t lo = 0,
                                          std::size_t hi = std::numeric_limits<std::size_t>::max());
std::vector<Vec4<double>> lagged_commands(const FlightLog& log, double time_constant, double gap, double delay = 0.0);

/// The local-regression rate ω and its derivative ω̇ at one sample.
struct RateSample {
  std::size_t k;
  Vec3<double> w, wd;
};
/// ω and ω̇ at every sample of the segments by a local linear regression over
/// ±half samples (within the segment; samples with fewer than 5 left out).
std::vector<RateSample> local_rate_derivatives(const FlightLog& log, const std::vector<Segment>& segments, int half);

// ---- excitation (excitation.cpp)

/// ExcitationStats of the samples of `segments` (one log's) with the fitted vehicle and that log's terms.
ExcitationStats excitation_stats(const FlightLog& log, const std::vector<Segment>& segments, const QuadParams& p,
                                 const ModelTerms& terms, double gap);

// ---- the segment cost (segment_cost.cpp)

/// What every segment cost shares.
struct ModelContext {
  const FlightLog* log = nullptr;
  QuadParams base;                  ///< fixed parameter values
  ModelTerms base_terms;            ///< fixed model-term values
  bool delayed = false;             ///< the delay is free or nonzero
  std::vector<IdentParam> free;     ///< free parameters of this log's segments, in block order
  std::vector<double> scale;        ///< parameter = θ·scale
  std::vector<std::size_t> global;  ///< block i's index among all free parameters (θ)
  Vec4<double> sigma;               ///< whitening noise levels
  RobustLoss loss = RobustLoss::huber;
  double loss_scale = 3.0;
};

/// Output-error residuals of one shooting segment: parameter blocks
/// [segment state (ω, actuator states), θ_1, …, θ_n], 4 residuals per sample.
class SegmentCost final : public ceres::CostFunction {
 public:
  SegmentCost(const ModelContext* ctx, Segment seg) : ctx_(ctx), seg_(seg) {
    set_num_residuals(int(4 * (seg.end - seg.begin)));
    mutable_parameter_block_sizes()->push_back(7);
    for (std::size_t i = 0; i < ctx->free.size(); ++i) mutable_parameter_block_sizes()->push_back(1);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

  /// Predicted gyro and specific force at every sample (double), for statistics and plots;
  /// theta: all free parameters (ModelContext::global picks this segment's).
  void predict(const double* state, const std::vector<double>& theta, std::vector<Vec4<double>>* out) const;
  const ModelContext& context() const { return *ctx_; }
  const Segment& segment() const { return seg_; }

 private:
  /// The residuals (N = 0) or residuals and Jacobians with Jet<double, N> (design/identify/segment_cost.cpp).
  /// flatten: the Jet arithmetic inlined into one body (GCC otherwise calls each
  /// 18-lane Eigen assignment as a function; measured 14 Dec 2026, see
  /// bench/RESULTS.md). On this declaration: GCC ignores it on the definition.
  template <class T, int N>
  QCD_FLATTEN bool evaluate(double const* const* parameters, double* residuals, double** jacobians) const;

  const ModelContext* ctx_;
  Segment seg_;
};

/// Gaussian prior (value − mean)/std on one scaled parameter.
class PriorCost final : public ceres::SizedCostFunction<1, 1> {
 public:
  PriorCost(double scale, double mean, double std) : scale_(scale), mean_(mean), std_(std) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    residuals[0] = (parameters[0][0] * scale_ - mean_) / std_;
    if (jacobians && jacobians[0]) jacobians[0][0] = scale_ / std_;
    return true;
  }

 private:
  double scale_, mean_, std_;
};

class ProgressCallback final : public ceres::IterationCallback {
 public:
  ProgressCallback(bool print, const std::atomic<bool>* interrupt, bool* partial)
      : print_(print), interrupt_(interrupt), partial_(partial) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (print_)
      std::fprintf(stderr, "identify: iteration %3d  cost %.6e  change %+.3e  |gradient| %.3e  |step| %.3e  %.2f s\n",
                   s.iteration, s.cost, -s.cost_change, s.gradient_max_norm, s.step_norm, s.cumulative_time_in_seconds);
    if (interrupt_ && interrupt_->load()) {
      *partial_ = true;
      if (print_) std::fprintf(stderr, "identify: interrupted, keeping the best iterate so far\n");
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    }
    return ceres::SOLVER_CONTINUE;
  }

 private:
  bool print_;
  const std::atomic<bool>* interrupt_;
  bool* partial_;
};

/// Every segment's residuals and Jacobians, evaluated before Ceres asks for
/// them, on `threads` threads, each segment into its own slot. Ceres then runs
/// on one thread and sums the blocks in its fixed order, so the result has the
/// same bits for any thread count and any scheduling (Ceres' own threaded
/// evaluation sums the per-thread costs and gradients in the order the threads
/// finish).
class SegmentCache final : public ceres::EvaluationCallback {
 public:
  SegmentCache(std::vector<const SegmentCost*> costs, std::vector<std::vector<const double*>> params, int threads)
      : costs_(std::move(costs)), params_(std::move(params)), threads_(std::max(threads, 1)), entries_(costs_.size()) {}

  void PrepareForEvaluation(bool jacobians, bool new_point) override {
    if (!new_point && valid_ && (!jacobians || with_jacobians_)) return;
    parallel_for(int(costs_.size()), threads_, [&](int s) { fill(std::size_t(s), jacobians); });
    valid_ = true;
    with_jacobians_ = jacobians;
  }

  /// Forgets the cached values (after the whitening levels change).
  void invalidate() { valid_ = false; }

  /// Copies segment s's cached values when they were computed at `parameters`
  /// (and with Jacobians if asked); false when the caller must evaluate.
  bool lookup(std::size_t s, double const* const* parameters, double* residuals, double** jacobians) const {
    if (!valid_ || (jacobians && !with_jacobians_)) return false;
    const Entry& e = entries_[s];
    const std::size_t n = params_[s].size();
    for (std::size_t b = 0; b < n; ++b) {
      const std::size_t size = b == 0 ? 7 : 1;
      if (std::memcmp(parameters[b], &e.at[b == 0 ? 0 : 6 + b], size * sizeof(double)) != 0) return false;
    }
    if (!e.ok) return true;  // evaluated here and failed: the caller reports failure
    std::copy(e.residuals.begin(), e.residuals.end(), residuals);
    if (jacobians)
      for (std::size_t b = 0; b < n; ++b)
        if (jacobians[b]) std::copy(e.jacobians[b].begin(), e.jacobians[b].end(), jacobians[b]);
    return true;
  }
  bool ok(std::size_t s) const { return entries_[s].ok; }

 private:
  struct Entry {
    std::vector<double> at, residuals;
    std::vector<std::vector<double>> jacobians;
    bool ok = false;
  };

  void fill(std::size_t s, bool jacobians) {
    Entry& e = entries_[s];
    const std::vector<const double*>& p = params_[s];
    const std::size_t rows = std::size_t(costs_[s]->num_residuals());
    e.at.assign(p[0], p[0] + 7);
    for (std::size_t b = 1; b < p.size(); ++b) e.at.push_back(*p[b]);
    e.residuals.resize(rows);
    std::vector<double*> jac(p.size());
    if (jacobians) {
      e.jacobians.resize(p.size());
      for (std::size_t b = 0; b < p.size(); ++b) {
        e.jacobians[b].resize(rows * (b == 0 ? 7 : 1));
        jac[b] = e.jacobians[b].data();
      }
    }
    e.ok = costs_[s]->Evaluate(p.data(), e.residuals.data(), jacobians ? jac.data() : nullptr);
  }

  std::vector<const SegmentCost*> costs_;
  std::vector<std::vector<const double*>> params_;
  int threads_;
  std::vector<Entry> entries_;
  bool valid_ = false, with_jacobians_ = false;
};

/// A segment's cost as Ceres sees it: the cached values when they match the
/// point asked for, the segment's own evaluation otherwise.
class CachedSegmentCost final : public ceres::CostFunction {
 public:
  CachedSegmentCost(const SegmentCache* cache, std::size_t index, const SegmentCost* cost)
      : cache_(cache), index_(index), cost_(cost) {
    set_num_residuals(cost->num_residuals());
    *mutable_parameter_block_sizes() = cost->parameter_block_sizes();
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    if (cache_->lookup(index_, parameters, residuals, jacobians)) return cache_->ok(index_);
    return cost_->Evaluate(parameters, residuals, jacobians);
  }

 private:
  const SegmentCache* cache_;
  std::size_t index_;
  const SegmentCost* cost_;
};

// ---- identifiability (identifiability.cpp)

/// One segment's share of the reduced problem: its Schur complement of JᵀJ
/// and of Jᵀr (the segment state eliminated), in θ coordinates.
struct SegmentInformation {
  Eigen::MatrixXd information;
  Eigen::VectorXd gradient;
};

/// Information matrix of the free parameters with the segment states
/// eliminated: the sum over segments of the Schur complement of JᵀJ (data
/// residuals only), from the same Jacobians Ceres uses, at the current values;
/// with per_segment, each segment's share (and reduced gradient) appended.
Eigen::MatrixXd reduced_information(SegmentCache* cache, const std::vector<std::unique_ptr<SegmentCost>>& evaluators,
                                    std::vector<std::array<double, 7>>* states, std::vector<double>* theta,
                                    std::vector<SegmentInformation>* per_segment = nullptr);

/// What the information matrix says about the parameters `considered`.
struct Identifiability {
  std::vector<bool> identifiable;       ///< per free parameter (false for those not considered)
  std::vector<Unidentifiable> groups;   ///< not informed (one name) or not separable (several)
  std::vector<long> rest;               ///< the considered parameters informed on their own
  Eigen::MatrixXd c_pinv;               ///< pseudo-inverse of the unit-diagonal information of `rest`
  Eigen::VectorXd dinv;                 ///< 1/√diag(information) over `rest`
};

/// A parameter is not informed when its conditional relative standard error
/// (all others known) exceeds opt.max_relative_std. A direction v of the
/// unit-diagonal information c = D^{-1/2} I D^{-1/2} (eigenvalue l) is not
/// separable when l < opt.rank_tolerance or when one standard error along it,
/// δθ_a = σ v_a/√(l I_aa), moves some parameter by more than max_relative_std
/// of its value: the data cannot tell the parameters apart along v.
Identifiability analyse_identifiability(const Eigen::MatrixXd& info, const std::vector<long>& considered,
                                        const std::vector<double>& theta, const std::vector<std::string>& names,
                                        double variance, const IdentificationOptions& opt);

/// The identifiable combination of a non-separable pair, p_a · p_b^e with
/// e = −u_a/u_b (rounded to ±1 when within 0.05), so that it does not change
/// along the null direction u; sets u->combination and returns e.
double name_combination(Unidentifiable* u);

/// For a set of three or more parameters the data cannot separate: of the
/// pairs of its first member with another, p_a · p_b^e (e = −u_a/u_b, so it
/// does not change along the set's direction u), the one the data determine
/// best — smallest standard error of its logarithm by the information at
/// the current values over `rest` and the set, with the directions of
/// eigenvalue below rank_tolerance removed. Sets u's combination, value and
/// std and adds the other pairs' relative errors to its reason.
void best_combination(Unidentifiable* u, const Eigen::MatrixXd& info, const std::vector<long>& rest,
                      const std::vector<std::string>& names, const std::vector<double>& theta,
                      const std::vector<double>& values, double variance, double rank_tolerance);

}  // namespace qcd::design::identify_detail
