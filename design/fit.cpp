#include "design/fit.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <Eigen/Dense>

#include "design/design_cost.hpp"
#include "core/timing.hpp"

namespace qcd::design {

bool FitOptions::is_valid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!space.is_valid(error)) return false;
  std::string why;
  if (!disturbances.is_valid(&why)) return fail(why);
  if (!(sim.dt_ctrl > 0.0) || sim.substeps < 1) return fail("dt_ctrl and substeps must be positive");
  if (data.t.size() < 2) return fail("data: expected at least two samples, found " + std::to_string(data.t.size()));
  if (data.states.size() != data.t.size()) return fail("data: times and states differ in length");
  for (std::size_t i = 0; i < data.t.size(); ++i) {
    if (!std::isfinite(data.t[i]) || !data.states[i].allFinite())
      return fail("data: non-finite value in sample " + std::to_string(i + 1));
    if (i > 0 && !(data.t[i] > data.t[i - 1]))
      return fail("data: times must increase, sample " + std::to_string(i + 1) + " is not after the previous one");
  }
  for (int s : states)
    if (s < 0 || s >= kStateSize) return fail("states: index out of range");
  for (int i = 0; i < kStateSize; ++i)
    if (!(sigma[std::size_t(i)] > 0.0 && std::isfinite(sigma[std::size_t(i)])))
      return fail("sigma." + std::string(kStateNames[std::size_t(i)]) + ": expected a positive number");
  if (max_iterations < 0 || num_threads < 1) return fail("max_iterations >= 0 and threads >= 1 expected");
  return true;
}

FitSummary fit(const FitOptions& options) {
  std::string error;
  FitSummary out;
  if (!options.is_valid(&error)) {  // a reported result, not an exception (issue 21)
    out.termination = "invalid options: " + error;
    return out;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const Parameterisation param(options.space);
  out.names = param.names();
  out.jet_size = jet_size_for(param.size());

  detail::FitResiduals model;
  model.plant = options.plant;
  model.reference = &options.reference;
  model.disturbances = options.disturbances;
  model.sim = options.sim;
  model.x0 = options.data.states.front();
  model.states = options.states;
  if (model.states.empty())
    for (int i = 0; i < kStateSize; ++i) model.states.push_back(i);
  for (int s : model.states) model.inv_sigma.push_back(1.0 / options.sigma[std::size_t(s)]);
  const double dt = options.sim.dt_ctrl, origin = options.data.t.front();
  for (std::size_t j = 1; j < options.data.size(); ++j) {  // sample 0 is the initial state itself
    const double u = (options.data.t[j] - origin) / dt;
    long k = long(std::floor(u + 1e-9));
    double f = u - double(k);
    if (f < 1e-9) f = 0.0;
    model.step.push_back(k);
    model.frac.push_back(f);
    std::vector<double> row;
    for (int s : model.states) row.push_back(options.data.states[j](s));
    model.data.push_back(std::move(row));
  }
  // The run ends at the last sample (one step later when it falls between instants).
  model.sim.duration = double(model.frac.back() == 0.0 ? model.step.back() : model.step.back() + 1) * dt;

  std::vector<double> x = param.initial_raw();
  const std::vector<double> lo = param.raw_lower(), hi = param.raw_upper();
  out.initial_values = param.values(x.data());
  ceres::Problem problem;
  ceres::CostFunction* cost = detail::fit_cost(&param, &model).release();
  problem.AddResidualBlock(cost, nullptr, x.data());
  if (options.check_gradient) {
    out.gradient_check = detail::check_jacobian({cost}, out.names, x, lo, hi, options.num_threads);
    if (options.progress)
      std::fprintf(stderr, "fit: Jacobian vs central differences at the first iterate: worst relative difference %.3g (%s)\n",
                   out.gradient_check.worst_relative_difference, out.gradient_check.worst_parameter.c_str());
  }
  detail::Progress progress(&out.iterations, options.progress, options.interrupt, &out.partial, "fit:");
  const detail::SolveOutcome summary = detail::solve_bounded(&problem, &x, lo, hi, options.max_iterations,
                                                             options.function_tolerance, options.num_threads,
                                                             options.line_search, &progress);
  summary.copy_to(&out);
  out.values = param.values(x.data());
  out.final = param.config<double>(x.data());
  out.residuals = cost->num_residuals();
  out.rms_residual = std::sqrt(2.0 * summary.final_cost / std::max(1, out.residuals));

  // Covariance of the raw vector, then of the values by the delta method —
  // only at a usable solution: where Ceres could not evaluate the residuals
  // (a run that diverges) there is no Jacobian, and Ceres' dense SVD of it
  // crashes (seen: SIGSEGV in JacobiSVD::compute from a start that diverges).
  const int n = param.size();
  out.std.assign(std::size_t(n), std::numeric_limits<double>::quiet_NaN());
  if (!out.usable || !(summary.final_cost >= 0.0) || !std::isfinite(summary.final_cost)) {
    out.seconds = seconds_since(t0);
    return out;
  }
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = -1;
  co.num_threads = options.num_threads;
  ceres::Covariance covariance(co);
  std::vector<std::pair<const double*, const double*>> blocks = {{x.data(), x.data()}};
  if (covariance.Compute(blocks, &problem)) {
    Eigen::MatrixXd c(n, n);
    covariance.GetCovarianceBlock(x.data(), x.data(), c.data());  // row-major; symmetric
    const std::vector<double> jv = param.value_jacobian(x.data());
    const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J(jv.data(), n, n);
    const int dof = out.residuals - n;
    out.residual_scale = options.sigma_known || dof <= 0 ? 1.0 : std::sqrt(2.0 * summary.final_cost / dof);
    const Eigen::MatrixXd cv = J * c * J.transpose() * (out.residual_scale * out.residual_scale);
    for (int i = 0; i < n; ++i) out.std[std::size_t(i)] = std::sqrt(std::max(0.0, cv(i, i)));
    out.covariance_ok = true;
  }
  out.seconds = seconds_since(t0);
  return out;
}

}  // namespace qcd::design
