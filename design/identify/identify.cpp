// identify(): the stages in order — segments and noise, start point,
// multiple-shooting problem, identifiability at the start, the solve (two
// stages when the noise comes from the residuals), identifiability at the
// solution, covariance and the summary.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <random>
#include <sstream>

#include "core/timing.hpp"
#include "design/identify/internal.hpp"
#include "design/robust_stats.hpp"

namespace qcd::design {

using namespace identify_detail;

namespace {

constexpr const char* kSignalNames[4] = {"gyro_x", "gyro_y", "gyro_z", "specific_force_z"};
constexpr const char* kSignalUnits[4] = {"rad/s", "rad/s", "rad/s", "m/s^2"};

}  // namespace

std::string IdentificationSummary::brief_report() const {
  std::ostringstream s;
  if (!ok) {
    s << "identification did not run: " << message;
    return s.str();
  }
  s << "identification " << (partial ? "interrupted (best iterate kept)" : termination) << ": " << iterations
    << " iterations, " << linear_solver << ", " << segments.size() << " segments, cost " << initial_cost << " -> "
    << final_cost << ", rms whitened residual " << rms_residual << ", " << seconds << " s (solver " << solver_seconds
    << " s of which Jacobians " << jacobian_seconds << " s, linear solver " << linear_solver_seconds
    << " s; covariance " << covariance_seconds << " s)\n";
  for (const auto& e : parameters) {
    s << "  " << e.name << " = " << e.value;
    if (e.identifiable && std::isfinite(e.std)) s << " +- " << e.std << " (95% CI [" << e.ci_low << ", " << e.ci_high << "])";
    if (std::isfinite(e.boot_std))
      s << " bootstrap +- " << e.boot_std << " [" << e.boot_low << ", " << e.boot_high << "]";
    if (!e.identifiable) s << " (not identifiable)";
    if (e.at_bound) s << " (at a bound)";
    s << "\n";
  }
  for (const auto& u : unidentifiable) {
    s << "  not separable: " << u.reason;
    if (!u.combination.empty()) s << "; identifiable combination " << u.combination << " = " << u.value << " +- " << u.std;
    s << "\n";
  }
  return s.str();
}

namespace {

/// The state identify() carries from one stage to the next; each method is
/// one stage, run in the order identify() calls them.
struct Identification {
  Identification(const JoinedLogs& j, const std::vector<LogInput>& logs, const IdentificationOptions& o,
                 IdentificationSummary* s)
      : joined(j), log(j.log), opt(o), sum(*s), nfree(o.free.size()) {
    ctx.log = &log;
    held.assign(nfree, false);
    for (const auto& f : opt.free)
      free_names.push_back(std::string(param_name(f.id)) + (f.log >= 0 ? "[" + logs[std::size_t(f.log)].name + "]" : ""));
    log_of_segment.reserve(sum.segments.size());
    for (const auto& seg : sum.segments) log_of_segment.push_back(joined.log_of_window[std::size_t(seg.window)]);
    contexts.resize(logs.size());
  }

  /// Noise levels for whitening (SPEC-free choice: robust second differences).
  void estimate_noise();
  /// Start values: the case's, then the equation-error estimate.
  void choose_start();
  /// The multiple-shooting problem: segment states, costs, cache, bounds, priors.
  void build_problem();
  void configure_solver();
  /// Identifiability at the start (held sets, see the comment inside).
  void hold_unidentifiable_at_start();
  /// The solve: optionally a first stage and whitening by its residuals, then
  /// a second solve when the fit shows sets the data cannot separate.
  void solve();
  /// Fitted vehicle, predictions, per-signal statistics, the estimates.
  void summarise_fit();
  /// Identifiability at the solution, combinations, standard errors.
  void standard_errors();
  /// The segment block bootstrap over the parameters `in` (identifiable, not held).
  void bootstrap(const std::vector<bool>& in);
  /// Excitation per log, information shares per window, warnings.
  void diagnose_excitation();
  /// Each segment's reduced information and gradient at the current values
  /// (kept from the pass that gave the total information at the solution).
  const std::vector<SegmentInformation>& segment_information() {
    if (seg_info.empty()) reduced_information(cache.get(), evaluators, &states, &theta, &seg_info);
    return seg_info;
  }

  std::size_t free_index(const std::string& name) const {
    return std::size_t(std::find(free_names.begin(), free_names.end(), name) - free_names.begin());
  }
  std::vector<long> not_held() const {
    std::vector<long> v;
    for (std::size_t i = 0; i < nfree; ++i)
      if (!held[i]) v.push_back(long(i));
    return v;
  }
  /// Holds the members of `groups` (all but the first of a set) at their start values.
  void hold(std::vector<Unidentifiable> groups, const std::string& when);

  /// The per-log contexts: ctx's values, each with the free parameters its segments see.
  void make_contexts();

  const JoinedLogs& joined;
  const FlightLog& log;
  const IdentificationOptions& opt;
  IdentificationSummary& sum;
  const std::size_t nfree;
  ModelContext ctx;                    ///< what every log shares; its `free` are all free parameters
  std::vector<ModelContext> contexts;  ///< per log
  std::vector<int> log_of_segment;
  QuadParams p_start, p_init;
  ModelTerms terms_start, terms_init;
  std::vector<double> theta, theta_start;
  std::vector<std::array<double, 7>> states, states_start;
  std::vector<std::unique_ptr<SegmentCost>> evaluators;
  std::unique_ptr<SegmentCache> cache;
  std::unique_ptr<ceres::Problem> problem;
  ceres::Solver::Options solver_options;
  std::unique_ptr<ProgressCallback> progress;
  std::vector<bool> held;
  std::vector<Unidentifiable> held_groups;
  std::vector<std::string> free_names;
  ceres::Solver::Summary solved;
  double first_stage_initial_cost = -1.0;
  int resolve_iterations = 0;
  std::optional<Eigen::MatrixXd> final_info;  // at the solution, when no second solve moved it
  std::vector<SegmentInformation> seg_info;   // its per-segment shares, from the same pass
};

void Identification::estimate_noise() {
  ctx.log = &log;
  for (int sig = 0; sig < 4; ++sig) {
    if (!std::isnan(opt.noise_sigma(sig))) { ctx.sigma(sig) = opt.noise_sigma(sig); continue; }
    std::vector<std::vector<double>> pieces;
    double ms = 0.0;
    long n = 0;
    for (const auto& s : sum.segments) {
      std::vector<double> x;
      for (std::size_t k = s.begin; k < s.end; ++k) {
        const double v = sig < 3 ? log.gyro[k](sig) : log.specific_force_z[k];
        x.push_back(v);
        ms += v * v;
        ++n;
      }
      pieces.push_back(std::move(x));
    }
    const double floor = 1e-9 * std::sqrt(ms / double(std::max(n, 1L))) + 1e-12;
    ctx.sigma(sig) = std::max(estimate_noise_sigma(pieces), floor);
  }
  ctx.loss = opt.loss;
  ctx.loss_scale = opt.loss_scale;
}

void Identification::choose_start() {
  p_start = start_vehicle(opt);
  terms_start = start_terms(opt);
  terms_init = terms_start;
  // The equation-error fit knows one value per parameter: a per-log term starts
  // where the fit over all logs puts it.
  IdentificationOptions shared = opt;
  shared.free.clear();
  for (const auto& f : opt.free)
    if (!find_free(shared, f.id)) shared.free.push_back(f);
  p_init = opt.equation_error_guess ? equation_error_estimate(log, sum.segments, shared, &terms_init) : p_start;
  ctx.base = p_init;
  ctx.base_terms = terms_init;
  ctx.delayed = terms_init.delay > 0.0 || is_free(opt, IdentParam::delay);
  theta.assign(nfree, 0.0);
  for (std::size_t i = 0; i < nfree; ++i) {
    ctx.free.push_back(opt.free[i].id);
    ctx.global.push_back(i);
    ctx.scale.push_back(scale_for(opt.free[i], get_param(p_start, terms_start, opt.free[i].id), p_start));
    theta[i] = get_param(p_init, terms_init, opt.free[i].id) / ctx.scale[i];
  }
}

void Identification::make_contexts() {
  for (std::size_t l = 0; l < contexts.size(); ++l) {
    ModelContext& c = contexts[l];
    c = ctx;
    c.free.clear();
    c.scale.clear();
    c.global.clear();
    for (std::size_t i = 0; i < nfree; ++i)
      if (opt.free[i].log < 0 || std::size_t(opt.free[i].log) == l) {
        c.free.push_back(ctx.free[i]);
        c.scale.push_back(ctx.scale[i]);
        c.global.push_back(i);
      }
  }
}

void Identification::build_problem() {
  make_contexts();
  // Segment states: measured rates and the lagged command at each segment's start.
  const auto a0 = lagged_commands(log, p_init.actuator.motor_lag, opt.gap_factor * sum.median_step, terms_init.delay);
  states.assign(sum.segments.size(), {});
  for (std::size_t s = 0; s < sum.segments.size(); ++s) {
    const std::size_t k = sum.segments[s].begin;
    for (int i = 0; i < 3; ++i) states[s][i] = log.gyro[k](i);
    for (int i = 0; i < 4; ++i) states[s][3 + i] = std::clamp(a0[k](i), 0.0, 1.0);
  }
  states_start = states;
  theta_start = theta;

  std::vector<const SegmentCost*> costs;
  std::vector<std::vector<const double*>> cost_params;
  for (std::size_t s = 0; s < sum.segments.size(); ++s) {
    const ModelContext& c = contexts[std::size_t(log_of_segment[s])];
    evaluators.push_back(std::make_unique<SegmentCost>(&c, sum.segments[s]));
    costs.push_back(evaluators.back().get());
    cost_params.push_back({states[s].data()});
    for (std::size_t g : c.global) cost_params.back().push_back(&theta[g]);
  }
  cache = std::make_unique<SegmentCache>(costs, cost_params, opt.num_threads);
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  problem_options.evaluation_callback = cache.get();
  problem = std::make_unique<ceres::Problem>(problem_options);
  for (std::size_t s = 0; s < sum.segments.size(); ++s) {
    std::vector<double*> blocks{states[s].data()};
    for (std::size_t g : evaluators[s]->context().global) blocks.push_back(&theta[g]);
    problem->AddResidualBlock(new CachedSegmentCost(cache.get(), s, evaluators[s].get()), nullptr, blocks);
    for (int i = 3; i < 7; ++i) {
      problem->SetParameterLowerBound(states[s].data(), i, 0.0);
      problem->SetParameterUpperBound(states[s].data(), i, 1.0);
    }
    sum.residuals += long(4 * (sum.segments[s].end - sum.segments[s].begin));
  }
  for (std::size_t i = 0; i < nfree; ++i) {
    const FreeParameter& f = opt.free[i];
    const double lower = f.id == IdentParam::delay ? std::max(f.lower, 0.0) : f.lower;
    if (std::isfinite(lower)) problem->SetParameterLowerBound(&theta[i], 0, lower / ctx.scale[i]);
    if (std::isfinite(f.upper)) problem->SetParameterUpperBound(&theta[i], 0, f.upper / ctx.scale[i]);
    if (f.prior_std > 0.0) problem->AddResidualBlock(new PriorCost(ctx.scale[i], f.prior_mean, f.prior_std), nullptr, &theta[i]);
  }
}

void Identification::configure_solver() {
  solver_options.minimizer_type = ceres::TRUST_REGION;
  solver_options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  solver_options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  solver_options.linear_solver_type = opt.linear_solver == LinearSolver::sparse_schur && nfree > 0 ? ceres::SPARSE_SCHUR
                                                                                         : ceres::SPARSE_NORMAL_CHOLESKY;
  if (solver_options.linear_solver_type == ceres::SPARSE_SCHUR) {
    auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    for (auto& st : states) ordering->AddElementToGroup(st.data(), 0);
    for (auto& th : theta) ordering->AddElementToGroup(&th, 1);
    solver_options.linear_solver_ordering = ordering;
  }
  solver_options.max_num_iterations = opt.max_iterations;
  solver_options.use_nonmonotonic_steps = opt.nonmonotonic_steps;
  solver_options.function_tolerance = opt.function_tolerance;
  solver_options.parameter_tolerance = opt.parameter_tolerance;
  solver_options.gradient_tolerance = opt.gradient_tolerance;
  solver_options.num_threads = 1;  // the segments are evaluated on opt.num_threads threads by `cache`
  solver_options.logging_type = ceres::SILENT;
  solver_options.minimizer_progress_to_stdout = false;
  progress = std::make_unique<ProgressCallback>(opt.progress, opt.interrupt, &sum.partial);
  solver_options.callbacks.push_back(progress.get());
}

void Identification::hold(std::vector<Unidentifiable> groups, const std::string& when) {
  for (auto& u : groups) {
    for (std::size_t m = u.names.size() == 1 ? 0 : 1; m < u.names.size(); ++m) {
      const std::size_t i = free_index(u.names[m]);
      held[i] = true;
      theta[i] = theta_start[i];
      problem->SetParameterBlockConstant(&theta[i]);
    }
    u.reason += "; found " + when + ": " +
                (u.names.size() == 1 ? "held at its start value" : "all but " + u.names[0] + " held at their start values");
    if (opt.progress) std::fprintf(stderr, "identify: %s\n", u.reason.c_str());
    held_groups.push_back(u);
  }
}

void Identification::hold_unidentifiable_at_start() {
  // Identifiability at the start, at the noise level (whitened residual
  // variance 1): a parameter the data do not inform is held at its start
  // value, and of a set they cannot separate only the first (in the case's
  // order) stays free, so the fit does not wander along directions the data
  // do not see (on noisy data it would otherwise fit the noise there).
  if (nfree > 0 && opt.max_iterations > 0) {
    const Eigen::MatrixXd info0 = reduced_information(cache.get(), evaluators, &states, &theta);
    hold(analyse_identifiability(info0, not_held(), theta, free_names, 1.0, opt).groups, "at the start");
  }
}

void Identification::solve() {
  sum.noise_method = "robust second differences of each signal (sensor noise)";
  for (int sig = 0; sig < 4; ++sig)
    if (!std::isnan(opt.noise_sigma(sig))) sum.noise_method = "given in the options";
  if (opt.noise_from_residuals && opt.max_iterations > 0) {
    // First solve with the sensor-noise levels, then whiten by the spread of
    // the residuals of that fit (1.4826·MAD per signal) and solve again.
    ceres::Solver::Options first_stage_options = solver_options;
    first_stage_options.max_num_iterations = std::min(opt.first_stage_iterations, opt.max_iterations);
    ceres::Solver::Summary first_stage_summary;
    ceres::Solve(first_stage_options, problem.get(), &first_stage_summary);
    sum.first_stage_iterations = int(first_stage_summary.iterations.size()) - 1;
    first_stage_initial_cost = first_stage_summary.initial_cost;
    std::vector<std::vector<double>> res(4);
    for (std::size_t s = 0; s < sum.segments.size(); ++s) {
      std::vector<Vec4<double>> pred;
      evaluators[s]->predict(states[s].data(), theta, &pred);
      for (std::size_t k = sum.segments[s].begin; k < sum.segments[s].end; ++k) {
        const Vec4<double>& y = pred[k - sum.segments[s].begin];
        for (int a = 0; a < 3; ++a) res[std::size_t(a)].push_back(y(a) - log.gyro[k](a));
        res[3].push_back(y(3) - log.specific_force_z[k]);
      }
    }
    for (int sig = 0; sig < 4; ++sig) {
      auto& r = res[std::size_t(sig)];
      if (!std::isnan(opt.noise_sigma(sig)) || r.empty()) continue;
      ctx.sigma(sig) = std::max(detail::normal_mad(&r), ctx.sigma(sig));
    }
    for (auto& c : contexts) c.sigma = ctx.sigma;
    cache->invalidate();
    sum.noise_method = "1.4826 MAD of the residuals after a first solve of " +
                       std::to_string(sum.first_stage_iterations) + " iterations (model error included)";
    solver_options.max_num_iterations = std::max(opt.max_iterations - sum.first_stage_iterations, 0);
    if (sum.partial) solver_options.max_num_iterations = 0;
  }
  ceres::Solve(solver_options, problem.get(), &solved);
  if (nfree > 0 && !sum.partial && opt.max_iterations > 0 && solved.num_successful_steps > 0) {
    // Sets the fit shows the data cannot separate (on noisy data the start
    // point can hide them): hold them as above and solve again, so that the
    // held values are the start values, not wherever the fit wandered.
    const std::vector<long> considered = not_held();
    const long unknowns = long(considered.size()) + 7L * long(sum.segments.size());
    const double variance = 2.0 * solved.final_cost / double(std::max(sum.residuals - unknowns, 1L));
    seg_info.clear();
    final_info = reduced_information(cache.get(), evaluators, &states, &theta, &seg_info);
    auto found = analyse_identifiability(*final_info, considered, theta, free_names, variance, opt).groups;
    if (!found.empty()) {
      final_info.reset();
      seg_info.clear();
      hold(found, "after the fit");
      resolve_iterations = int(solved.iterations.size()) - 1;
      ceres::Solver::Options resolve_options = solver_options;
      resolve_options.max_num_iterations = std::max(solver_options.max_num_iterations - resolve_iterations, 1);
      ceres::Solver::Summary resolve_summary;
      ceres::Solve(resolve_options, problem.get(), &resolve_summary);
      resolve_summary.initial_cost = solved.initial_cost;
      // The re-solve's own ending is the fit's: with the iteration budget
      // spent by the first solve it gets one iteration, and says so.
      if (solver_options.max_num_iterations - resolve_iterations < 1)
        resolve_summary.message = "the re-solve after holding " + found.front().names.back() +
                                  " got 1 iteration (the first solve used the whole budget of " +
                                  std::to_string(solver_options.max_num_iterations) + "): " + resolve_summary.message;
      solved = resolve_summary;
    }
  }

  sum.ok = solved.termination_type != ceres::FAILURE || solved.num_successful_steps > 0;
  sum.converged = solved.termination_type == ceres::CONVERGENCE;
  sum.termination = ceres::TerminationTypeToString(solved.termination_type);
  sum.message = solved.message;
  sum.linear_solver = std::string(ceres::LinearSolverTypeToString(solved.linear_solver_type_used)) + " (" +
                      ceres::SparseLinearAlgebraLibraryTypeToString(solved.sparse_linear_algebra_library_type) + ")";
  sum.iterations = int(solved.iterations.size()) - 1 + sum.first_stage_iterations + resolve_iterations;
  sum.initial_cost = first_stage_initial_cost >= 0.0 ? first_stage_initial_cost : solved.initial_cost;
  sum.solver_seconds = solved.total_time_in_seconds;
  sum.jacobian_seconds = solved.jacobian_evaluation_time_in_seconds + solved.residual_evaluation_time_in_seconds;
  sum.linear_solver_seconds = solved.linear_solver_time_in_seconds;
  sum.final_cost = solved.final_cost;
  const long unknowns = long(nfree) + 7L * long(sum.segments.size());
  sum.dof = std::max(sum.residuals - unknowns, 1L);
  sum.residual_variance = 2.0 * solved.final_cost / double(sum.dof);
  sum.rms_residual = std::sqrt(2.0 * solved.final_cost / double(std::max(sum.residuals, 1L)));
}

void Identification::summarise_fit() {
  QuadParams fitted = p_init;
  sum.fitted_terms_of_log.assign(contexts.size(), terms_init);
  for (std::size_t i = 0; i < nfree; ++i)
    for (std::size_t l = 0; l < contexts.size(); ++l)
      if (opt.free[i].log < 0 || std::size_t(opt.free[i].log) == l)
        set_param(&fitted, &sum.fitted_terms_of_log[l], opt.free[i].id, theta[i] * ctx.scale[i]);
  sum.fitted = fitted;
  sum.fitted_terms = sum.fitted_terms_of_log.front();

  // Per-sample predictions and residual statistics per signal.
  std::vector<Vec4<double>> pred_start;
  for (std::size_t s = 0; s < sum.segments.size(); ++s) {
    evaluators[s]->predict(states[s].data(), theta, &sum.predicted);
    evaluators[s]->predict(states_start[s].data(), theta_start, &pred_start);
    for (std::size_t k = sum.segments[s].begin; k < sum.segments[s].end; ++k) {
      sum.t.push_back(log.t[k] - joined.offset[std::size_t(log_of_segment[s])]);
      sum.window_of_sample.push_back(sum.segments[s].window);
      sum.measured.emplace_back(log.gyro[k](0), log.gyro[k](1), log.gyro[k](2), log.specific_force_z[k]);
    }
  }
  for (int sig = 0; sig < 4; ++sig) {
    SignalStats st;
    st.name = kSignalNames[sig];
    st.unit = kSignalUnits[sig];
    st.sigma = ctx.sigma(sig);
    double s2 = 0.0, s2i = 0.0, s1 = 0.0;
    for (std::size_t k = 0; k < sum.t.size(); ++k) {
      const double e = sum.predicted[k](sig) - sum.measured[k](sig);
      const double ei = pred_start[k](sig) - sum.measured[k](sig);
      s2 += e * e;
      s2i += ei * ei;
      s1 += e;
    }
    st.samples = long(sum.t.size());
    st.rms = std::sqrt(s2 / double(st.samples));
    st.rms_initial = std::sqrt(s2i / double(st.samples));
    st.mean = s1 / double(st.samples);
    sum.signals.push_back(st);
  }

  // Estimates (identifiability and standard errors below).
  for (std::size_t i = 0; i < nfree; ++i) {
    ParameterEstimate e;
    e.id = opt.free[i].id;
    e.name = free_names[i];
    e.initial = get_param(p_start, terms_start, e.id);
    e.equation_error = get_param(p_init, terms_init, e.id);
    e.value = theta[i] * ctx.scale[i];
    const double tol = 1e-6 * ctx.scale[i];
    e.at_bound = (std::isfinite(opt.free[i].lower) && e.value - opt.free[i].lower < tol) ||
                 (std::isfinite(opt.free[i].upper) && opt.free[i].upper - e.value < tol);
    sum.parameters.push_back(e);
  }
}

void Identification::standard_errors() {
  if (nfree > 0 && sum.ok) {
    if (!final_info) seg_info.clear();
    const Eigen::MatrixXd info =
        final_info ? *final_info : reduced_information(cache.get(), evaluators, &states, &theta, &seg_info);
    Identifiability post = analyse_identifiability(info, not_held(), theta, free_names, sum.residual_variance, opt);
    // The sets found at the start (their other members held there) come first.
    std::vector<bool> identifiable = post.identifiable;
    for (const auto& u : held_groups)
      for (const auto& n : u.names) identifiable[free_index(n)] = false;
    for (auto& u : post.groups)
      if (u.names.size() == 2) {
        // Var(log combination) = gᵀ S⁺ g with g = (1/θ_a, e/θ_b) in θ coordinates.
        const double e = name_combination(&u);
        const long nr = long(post.rest.size());
        long ia = -1, ib = -1;
        for (long a = 0; a < nr; ++a) {
          if (free_names[std::size_t(post.rest[a])] == u.names[0]) ia = a;
          if (free_names[std::size_t(post.rest[a])] == u.names[1]) ib = a;
        }
        if (ia < 0 || ib < 0) continue;
        const double va = sum.parameters[std::size_t(post.rest[ia])].value;
        const double vb = sum.parameters[std::size_t(post.rest[ib])].value;
        u.value = va * std::pow(vb, e);
        Eigen::VectorXd g = Eigen::VectorXd::Zero(nr);
        g(ia) = 1.0 / theta[std::size_t(post.rest[ia])] * post.dinv(ia);
        g(ib) = e / theta[std::size_t(post.rest[ib])] * post.dinv(ib);
        const double var_log = sum.residual_variance * g.dot(post.c_pinv * g);
        u.std = std::abs(u.value) * std::sqrt(std::max(var_log, 0.0));
      }
    sum.unidentifiable = held_groups;
    sum.unidentifiable.insert(sum.unidentifiable.end(), post.groups.begin(), post.groups.end());
    {
      std::vector<double> values(nfree);
      for (std::size_t i = 0; i < nfree; ++i) values[i] = sum.parameters[i].value;
      for (auto& u : sum.unidentifiable)
        best_combination(&u, info, post.rest, free_names, theta, values, sum.residual_variance, opt.rank_tolerance);
    }

    // Standard errors: ceres::Covariance (SuiteSparse QR) with the
    // non-identifiable parameters held, scaled by the residual variance. The
    // free member of a set held at the start is included: its standard error
    // (the others known) is that of the set's combination.
    std::vector<bool> in_covariance = post.identifiable;
    std::vector<const double*> cov_blocks;
    for (std::size_t i = 0; i < nfree; ++i) {
      if (in_covariance[i]) cov_blocks.push_back(&theta[i]);
      else if (!held[i]) problem->SetParameterBlockConstant(&theta[i]);
    }
    std::vector<double> var_theta(nfree, kNaN);
    if (!cov_blocks.empty()) {
      ceres::Covariance::Options copt;
      copt.algorithm_type = ceres::SPARSE_QR;
      copt.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
      copt.num_threads = opt.num_threads;
      ceres::Covariance cov(copt);
      std::vector<std::pair<const double*, const double*>> pairs;
      for (const double* b : cov_blocks) pairs.emplace_back(b, b);
      if (cov.Compute(pairs, problem.get())) {
        sum.covariance_ok = true;
        sum.covariance_message = "ceres::Covariance, SPARSE_QR (SuiteSparse), scaled by the residual variance";
        for (std::size_t i = 0; i < nfree; ++i) {
          if (!in_covariance[i]) continue;
          double v = 0.0;
          cov.GetCovarianceBlock(&theta[i], &theta[i], &v);
          var_theta[i] = v * sum.residual_variance;
        }
      } else {
        // Fall back to the Schur-complement information (the same quantity by a second route).
        sum.covariance_message =
            "ceres::Covariance failed (Jacobian numerically rank deficient); standard errors from the "
            "pseudo-inverse of the reduced information matrix";
        const long nr = long(post.rest.size());
        for (long a = 0; a < nr; ++a) {
          const std::size_t i = std::size_t(post.rest[a]);
          if (in_covariance[i]) var_theta[i] = post.c_pinv(a, a) * post.dinv(a) * post.dinv(a) * sum.residual_variance;
        }
      }
    }
    if (opt.bootstrap_replicates > 0) bootstrap(in_covariance);
    for (std::size_t i = 0; i < nfree; ++i) {
      auto& e = sum.parameters[i];
      e.held = held[i];
      e.identifiable = identifiable[i];
      if (!in_covariance[i] || !std::isfinite(var_theta[i])) continue;
      const double sd = std::sqrt(std::max(var_theta[i], 0.0)) * ctx.scale[i];
      if (!identifiable[i]) {
        // The free member of a set held at the start: the combination's error.
        for (std::size_t g = 0; g < held_groups.size(); ++g) {
          auto& u = sum.unidentifiable[g];
          if (u.names.size() != 2 || u.names[0] != e.name) continue;
          const double ex = name_combination(&u);
          u.value = e.value * std::pow(sum.parameters[free_index(u.names[1])].value, ex);
          u.std = std::abs(u.value) * sd / std::max(std::abs(e.value), 1e-300);
        }
        continue;
      }
      e.std = sd;
      e.ci_low = e.value - 1.959963984540054 * e.std;
      e.ci_high = e.value + 1.959963984540054 * e.std;
    }
  }
}

void Identification::diagnose_excitation() {
  const double gap = opt.gap_factor * sum.median_step;
  for (std::size_t l = 0; l < contexts.size(); ++l) {
    std::vector<Segment> mine;
    for (std::size_t s = 0; s < sum.segments.size(); ++s)
      if (log_of_segment[s] == int(l)) mine.push_back(sum.segments[s]);
    ExcitationStats e = excitation_stats(log, mine, sum.fitted, sum.fitted_terms_of_log[l], gap);
    e.log = sum.log_names[l];
    sum.excitation.push_back(e);
  }
  if (nfree == 0) return;
  const auto& seg = segment_information();
  const std::size_t nwin = joined.windows.size();
  sum.information_share.assign(nfree, std::vector<double>(nwin, 0.0));
  for (std::size_t i = 0; i < nfree; ++i) {
    double total = 0.0;
    for (std::size_t s = 0; s < seg.size(); ++s) {
      sum.information_share[i][std::size_t(sum.segments[s].window)] += seg[s].information(long(i), long(i));
      total += seg[s].information(long(i), long(i));
    }
    for (double& v : sum.information_share[i]) v = total > 0.0 ? v / total : 0.0;
  }
  // Inertias and K_τ informed mostly by weakly excited logs.
  const char* axis_name[3] = {"roll", "pitch", "yaw"};
  for (std::size_t i = 0; i < nfree; ++i) {
    const IdentParam id = opt.free[i].id;
    const int axis = id == IdentParam::Jxx ? 0 : id == IdentParam::Jyy ? 1 : (id == IdentParam::Jzz || id == IdentParam::K_tau) ? 2 : -1;
    // Parameters the data do not inform are reported as such already.
    if (axis < 0 || held[i] || !sum.parameters[i].identifiable) continue;
    std::vector<double> share_of_log(contexts.size(), 0.0);
    for (std::size_t w = 0; w < nwin; ++w) share_of_log[std::size_t(joined.log_of_window[w])] += sum.information_share[i][w];
    double weak = 0.0;
    std::string which;
    for (std::size_t l = 0; l < contexts.size(); ++l) {
      const ExcitationStats& e = sum.excitation[l];
      if (!(e.ratio(axis) > opt.weak_excitation_ratio)) continue;
      weak += share_of_log[l];
      char ratio[64] = "unbounded (no rotor torque variation)";
      if (std::isfinite(e.ratio(axis))) std::snprintf(ratio, sizeof ratio, "%.2f", e.ratio(axis));
      char buf[360];
      std::snprintf(buf, sizeof buf, "%s%s gives %.0f %% of its information with unexplained/rotor torque spread %s on %s "
                    "(correlation %.2f)",
                    which.empty() ? "" : "; ", e.log.empty() ? "the log" : e.log.c_str(), 100.0 * share_of_log[l], ratio,
                    axis_name[axis], e.correlation(axis));
      which += buf;
    }
    if (weak >= 0.5)
      sum.warnings.push_back(free_names[i] + " is informed mainly by weakly excited data (" + which + " > " +
                             std::to_string(opt.weak_excitation_ratio).substr(0, 4) +
                             "): unmeasured torques rival the commanded ones there, and under closed-loop flight the "
                             "controller's opposition to them biases the estimate; fit it on a flight that excites the " +
                             axis_name[axis] + " axis");
  }
}

void Identification::bootstrap(const std::vector<bool>& in) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<long> idx;
  for (std::size_t i = 0; i < nfree; ++i)
    if (in[i]) idx.push_back(long(i));
  if (idx.empty()) return;
  const long n = long(idx.size());
  const std::vector<SegmentInformation>& seg = segment_information();
  // Blocks: runs of consecutive segments of one window, about bootstrap_block seconds long.
  const int per_block = std::max(1, int(std::lround(opt.bootstrap_block / opt.segment_length)));
  std::vector<std::vector<std::size_t>> blocks;
  for (std::size_t s = 0; s < sum.segments.size(); ++s) {
    const bool fresh = blocks.empty() || sum.segments[s].window != sum.segments[blocks.back().front()].window ||
                       int(blocks.back().size()) >= per_block;
    if (fresh) blocks.emplace_back();
    blocks.back().push_back(s);
  }
  // The priors are not data: their information and gradient enter every replicate unchanged.
  Eigen::MatrixXd h_prior = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd g_prior = Eigen::VectorXd::Zero(n);
  for (long a = 0; a < n; ++a) {
    const FreeParameter& f = opt.free[std::size_t(idx[a])];
    if (!(f.prior_std > 0.0)) continue;
    const double sc = ctx.scale[std::size_t(idx[a])];
    const double jac = sc / f.prior_std;
    h_prior(a, a) = jac * jac;
    g_prior(a) = jac * (theta[std::size_t(idx[a])] * sc - f.prior_mean) / f.prior_std;
  }
  // Per block, its information and its gradient corrected for its own
  // leverage: at the solution a block's residuals are fitted partly by the
  // block itself (its segment states and its share of θ), which shrinks its
  // gradient; g̃_b = H (H − I_b)⁻¹ g_b is the gradient the block would have
  // at the fit without it (the linearised leave-block-out fit, as a
  // jackknife over blocks uses), so the resampled spread is not too narrow.
  std::vector<Eigen::MatrixXd> block_info;
  std::vector<Eigen::VectorXd> block_grad;
  Eigen::MatrixXd h_all = h_prior;
  for (const auto& b : blocks) {
    Eigen::MatrixXd ib = Eigen::MatrixXd::Zero(n, n);
    Eigen::VectorXd gb = Eigen::VectorXd::Zero(n);
    for (std::size_t s : b)
      for (long a = 0; a < n; ++a) {
        gb(a) += seg[s].gradient(idx[a]);
        for (long c = 0; c < n; ++c) ib(a, c) += seg[s].information(idx[a], idx[c]);
      }
    h_all += ib;
    block_info.push_back(ib);
    block_grad.push_back(gb);
  }
  if (opt.bootstrap_leverage_correction)
    for (std::size_t b = 0; b < blocks.size(); ++b) {
      const Eigen::LDLT<Eigen::MatrixXd> without(h_all - block_info[b]);
      if (without.info() == Eigen::Success && without.vectorD().minCoeff() > 0.0)
        block_grad[b] = h_all * without.solve(block_grad[b]);
    }
  std::mt19937_64 rng(opt.bootstrap_seed);
  std::uniform_int_distribution<std::size_t> pick(0, blocks.size() - 1);
  std::vector<std::vector<double>> draws(static_cast<std::size_t>(n));
  int failed = 0;
  for (int replicate = 0; replicate < opt.bootstrap_replicates; ++replicate) {
    Eigen::MatrixXd h = h_prior;
    Eigen::VectorXd g = g_prior;
    for (std::size_t k = 0; k < blocks.size(); ++k) {
      const std::size_t drawn = pick(rng);
      h += block_info[drawn];
      g += block_grad[drawn];
    }
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(h);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0.0)) { ++failed; continue; }
    const Eigen::VectorXd step = ldlt.solve(g);
    for (long a = 0; a < n; ++a)
      draws[std::size_t(a)].push_back((theta[std::size_t(idx[a])] - step(a)) * ctx.scale[std::size_t(idx[a])]);
  }
  for (long a = 0; a < n; ++a) {
    std::vector<double>& d = draws[std::size_t(a)];
    if (d.size() < 2) continue;
    double mean = 0.0, ss = 0.0;
    for (double v : d) mean += v;
    mean /= double(d.size());
    for (double v : d) ss += (v - mean) * (v - mean);
    ParameterEstimate& e = sum.parameters[std::size_t(idx[a])];
    e.boot_std = std::sqrt(ss / double(d.size() - 1));
    std::sort(d.begin(), d.end());
    const auto quantile = [&](double q) {
      const double pos = q * double(d.size() - 1);
      const std::size_t lo = std::size_t(pos);
      const double frac = pos - double(lo);
      return lo + 1 < d.size() ? d[lo] * (1.0 - frac) + d[lo + 1] * frac : d[lo];
    };
    e.boot_low = quantile(0.025);
    e.boot_high = quantile(0.975);
  }
  sum.bootstrap_replicates = opt.bootstrap_replicates - failed;
  sum.bootstrap_block_segments = per_block;
  sum.bootstrap_blocks = int(blocks.size());
  sum.bootstrap_message = "segment block bootstrap: " + std::to_string(sum.bootstrap_replicates) + " replicates (" +
                          std::to_string(failed) + " with singular information dropped), " +
                          std::to_string(blocks.size()) + " blocks of up to " + std::to_string(per_block) +
                          " consecutive segments resampled with replacement, each replicate one Gauss-Newton step "
                          "from the solution; 95 % intervals are the 2.5 and 97.5 percentiles";
  sum.bootstrap_seconds = seconds_since(start);
}

}  // namespace

IdentificationSummary identify(const FlightLog& log, const IdentificationOptions& opt) {
  return identify(std::vector<LogInput>{{"", log, opt.windows}}, opt);
}

IdentificationSummary identify(const std::vector<LogInput>& logs, const IdentificationOptions& opt) {
  const auto start = std::chrono::steady_clock::now();
  IdentificationSummary sum;
  std::string why;
  if (logs.empty()) { sum.message = "invalid options: no log to fit"; return sum; }
  for (const auto& l : logs) {
    if (!l.log.is_valid(&why)) {
      sum.message = "invalid log" + (l.name.empty() ? std::string() : " " + l.name) + ": " + why;
      return sum;
    }
    sum.log_names.push_back(l.name);
  }
  if (!opt.is_valid(&why)) { sum.message = "invalid options: " + why; return sum; }
  for (const auto& f : opt.free)
    if (f.log >= int(logs.size())) {
      sum.message = "invalid options: " + std::string(param_name(f.id)) + " belongs to log " + std::to_string(f.log) +
                    " of " + std::to_string(logs.size());
      return sum;
    }
  JoinedLogs joined = join_logs(logs);
  // A later log's windows start after the largest delay it may be given, so
  // that no delayed command reaches back across the join into the previous flight.
  double reach = opt.terms.delay;
  for (const auto& f : opt.free)
    if (f.id == IdentParam::delay) reach = std::max(reach, std::isfinite(f.upper) ? f.upper : 0.25);
  for (std::size_t w = 0; w < joined.windows.size(); ++w) {
    const std::size_t l = std::size_t(joined.log_of_window[w]);
    if (l > 0) joined.windows[w].first = std::max(joined.windows[w].first, joined.log.t[joined.first_sample[l]] + reach);
  }
  IdentificationOptions cut = opt;
  cut.windows = joined.windows;
  sum.median_step = median_step(joined.log);
  sum.segments = cut_segments(joined.log, cut);
  for (std::size_t w = 0; w < joined.windows.size(); ++w) {
    const std::size_t l = std::size_t(joined.log_of_window[w]);
    sum.windows.emplace_back(joined.windows[w].first - joined.offset[l], joined.windows[w].second - joined.offset[l]);
  }
  sum.log_of_window = joined.log_of_window;
  for (std::size_t l = 0; l < logs.size(); ++l) {
    const bool used = std::any_of(sum.segments.begin(), sum.segments.end(),
                                  [&](const Segment& s) { return joined.log_of_window[std::size_t(s.window)] == int(l); });
    if (!used) {
      sum.message = "no usable data" + (logs.size() > 1 ? " in log " + logs[l].name : std::string()) +
                    ": the windows hold no run of at least " + std::to_string(opt.min_segment_samples) +
                    " samples with motors on";
      if (logs.size() == 1) sum.segments.clear();
      return sum;
    }
  }
  Identification id(joined, logs, opt, &sum);
  id.estimate_noise();
  id.choose_start();
  id.build_problem();
  id.configure_solver();
  id.hold_unidentifiable_at_start();
  id.solve();
  id.summarise_fit();
  const auto cov_start = std::chrono::steady_clock::now();
  id.standard_errors();
  id.diagnose_excitation();
  sum.covariance_seconds = seconds_since(cov_start);
  sum.seconds = seconds_since(start);
  return sum;
}

}  // namespace qcd::design
