// Identifiability (issue 6): the information matrix with the segment states
// eliminated, which parameters it informs and which it cannot separate, and
// the combination a non-separable pair is known as.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "design/identify/internal.hpp"

namespace qcd::design::identify_detail {

Eigen::MatrixXd reduced_information(SegmentCache* cache, const std::vector<std::unique_ptr<SegmentCost>>& evaluators,
                                    std::vector<std::array<double, 7>>* states, std::vector<double>* theta,
                                    std::vector<SegmentInformation>* per_segment) {
  const std::size_t nfree = theta->size();
  Eigen::MatrixXd info = Eigen::MatrixXd::Zero(long(nfree), long(nfree));
  cache->PrepareForEvaluation(true, true);
  for (std::size_t s = 0; s < evaluators.size(); ++s) {
    const int rows = evaluators[s]->num_residuals();
    const std::vector<std::size_t>& global = evaluators[s]->context().global;
    const std::size_t nloc = global.size();
    std::vector<double> res(static_cast<std::size_t>(rows));
    Eigen::Matrix<double, Eigen::Dynamic, 7, Eigen::RowMajor> js(rows, 7);
    Eigen::MatrixXd jp = Eigen::MatrixXd::Zero(rows, long(nfree));
    std::vector<std::vector<double>> jcols(nloc, std::vector<double>(std::size_t(rows)));
    std::vector<const double*> params(1 + nloc);
    std::vector<double*> jacs(1 + nloc);
    params[0] = (*states)[s].data();
    jacs[0] = js.data();
    for (std::size_t i = 0; i < nloc; ++i) { params[1 + i] = &(*theta)[global[i]]; jacs[1 + i] = jcols[i].data(); }
    if (!cache->lookup(s, params.data(), res.data(), jacs.data()))
      evaluators[s]->Evaluate(params.data(), res.data(), jacs.data());
    for (std::size_t i = 0; i < nloc; ++i)
      for (int r = 0; r < rows; ++r) jp(r, long(global[i])) = jcols[i][std::size_t(r)];
    const Eigen::Matrix<double, 7, 7> hss = js.transpose() * js;
    const Eigen::Matrix<double, 7, Eigen::Dynamic> hsp = js.transpose() * jp;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 7, 7>> eig(hss);
    const double lmax = std::max(eig.eigenvalues().maxCoeff(), 1e-300);
    Eigen::Matrix<double, 7, 7> hss_pinv = Eigen::Matrix<double, 7, 7>::Zero();
    for (int i = 0; i < 7; ++i)
      if (eig.eigenvalues()(i) > 1e-14 * lmax)
        hss_pinv += eig.eigenvectors().col(i) * eig.eigenvectors().col(i).transpose() / eig.eigenvalues()(i);
    const Eigen::MatrixXd info_s = jp.transpose() * jp - hsp.transpose() * hss_pinv * hsp;
    info += info_s;
    if (per_segment) {
      // The reduced gradient: the segment state's part eliminated as in the information.
      const Eigen::Map<const Eigen::VectorXd> r(res.data(), rows);
      const Eigen::Matrix<double, 7, 1> gs = js.transpose() * r;
      per_segment->push_back({0.5 * (info_s + info_s.transpose()), jp.transpose() * r - hsp.transpose() * (hss_pinv * gs)});
    }
  }
  return 0.5 * (info + info.transpose());
}

Identifiability analyse_identifiability(const Eigen::MatrixXd& info, const std::vector<long>& considered,
                                        const std::vector<double>& theta, const std::vector<std::string>& names,
                                        double variance, const IdentificationOptions& opt) {
  Identifiability out;
  out.identifiable.assign(theta.size(), false);
  // Relative to the value, or for a parameter whose bounds admit zero (a
  // bias, a delay, a polynomial coefficient) to the larger of the value and
  // its scale (θ = 1).
  const auto reference = [&](long i) {
    const double v = std::abs(theta[std::size_t(i)]);
    return opt.free[std::size_t(i)].lower > 0.0 ? std::max(v, 1e-300) : std::max(v, 1.0);
  };
  const double sigma = std::sqrt(std::max(variance, 0.0));
  for (long i : considered) {
    const double ii = info(i, i);
    const double rel = ii > 0.0 ? sigma / std::sqrt(ii) / reference(i)
                                : std::numeric_limits<double>::infinity();
    if (rel < opt.max_relative_std) {
      out.rest.push_back(i);
      out.identifiable[std::size_t(i)] = true;
      continue;
    }
    Unidentifiable u;
    u.names = {names[std::size_t(i)]};
    u.null_direction = {1.0};
    u.reason = names[std::size_t(i)] + " is not informed by the data (conditional relative standard error " +
               (std::isfinite(rel) ? std::to_string(rel) : std::string("infinite")) + ")";
    out.groups.push_back(u);
  }
  const long nr = long(out.rest.size());
  Eigen::MatrixXd c(nr, nr);
  out.dinv.resize(nr);
  for (long a = 0; a < nr; ++a) out.dinv(a) = 1.0 / std::sqrt(info(out.rest[a], out.rest[a]));
  for (long a = 0; a < nr; ++a)
    for (long b = 0; b < nr; ++b) c(a, b) = info(out.rest[a], out.rest[b]) * out.dinv(a) * out.dinv(b);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(c);
  out.c_pinv = Eigen::MatrixXd::Zero(nr, nr);
  // The directions the data do not fix, in log-parameters, with what each eigenvalue says.
  std::vector<Eigen::VectorXd> null_dirs;
  std::vector<double> null_l, null_move;
  for (long k = 0; k < nr; ++k) {
    const double l = eig.eigenvalues()(k);
    const Eigen::VectorXd v = eig.eigenvectors().col(k);
    // Relative change of each parameter at one standard error along v.
    Eigen::VectorXd rel(nr);
    for (long a = 0; a < nr; ++a)
      rel(a) = sigma * v(a) * out.dinv(a) / reference(out.rest[a]);
    const double move = l > 0.0 ? rel.cwiseAbs().maxCoeff() / std::sqrt(l) : std::numeric_limits<double>::infinity();
    if (l >= opt.rank_tolerance && move <= opt.max_relative_std) {
      out.c_pinv += v * v.transpose() / l;
      continue;
    }
    // Null direction in log-parameters: δ log p_a ∝ rel_a (sign of θ_a kept).
    Eigen::VectorXd dlog(nr);
    for (long a = 0; a < nr; ++a) dlog(a) = rel(a) * (theta[std::size_t(out.rest[a])] < 0 ? -1.0 : 1.0);
    if (dlog.norm() > 0.0) dlog.normalize();
    null_dirs.push_back(dlog);
    null_l.push_back(l);
    null_move.push_back(move);
  }
  // Several such directions span a subspace whose eigenvectors mix its
  // independent sets at random (Jxx, Jyy and K_tau/Jzz of yaw-only data):
  // the reduced column echelon form of the subspace, pivoting on the largest
  // entry, gives a basis of directions each touching as few parameters as
  // possible, one set per direction.
  const long m = long(null_dirs.size());
  Eigen::MatrixXd w(nr, m);
  for (long j = 0; j < m; ++j) w.col(j) = null_dirs[std::size_t(j)];
  if (m > 1) {
    std::vector<bool> pivot_row(std::size_t(nr), false);
    for (long j = 0; j < m; ++j) {
      long row = -1, col = -1;
      double best = 0.0;
      for (long cc = j; cc < m; ++cc)
        for (long r = 0; r < nr; ++r)
          if (!pivot_row[std::size_t(r)] && std::abs(w(r, cc)) > best) { best = std::abs(w(r, cc)); row = r; col = cc; }
      if (row < 0) break;
      w.col(j).swap(w.col(col));
      std::swap(null_l[std::size_t(j)], null_l[std::size_t(col)]);
      std::swap(null_move[std::size_t(j)], null_move[std::size_t(col)]);
      w.col(j) /= w(row, j);
      for (long cc = 0; cc < m; ++cc)
        if (cc != j) w.col(cc) -= w(row, cc) * w.col(j);
      pivot_row[std::size_t(row)] = true;
    }
    for (long j = 0; j < m; ++j) {
      for (long r = 0; r < nr; ++r)
        if (std::abs(w(r, j)) < 1e-9) w(r, j) = 0.0;
      if (w.col(j).norm() > 0.0) w.col(j).normalize();
    }
  }
  for (long k = 0; k < m; ++k) {
    const Eigen::VectorXd dlog = w.col(k);
    const double l = null_l[std::size_t(k)], move = null_move[std::size_t(k)];
    Unidentifiable u;
    const double vmax = dlog.cwiseAbs().maxCoeff();
    for (long a = 0; a < nr; ++a) {
      if (!(std::abs(dlog(a)) > 0.05 * vmax)) continue;
      u.names.push_back(names[std::size_t(out.rest[a])]);
      u.null_direction.push_back(dlog(a));
      out.identifiable[std::size_t(out.rest[a])] = false;
    }
    std::string list;
    for (std::size_t i = 0; i < u.names.size(); ++i)
      list += (i == 0 ? "" : (i + 1 == u.names.size() ? " and " : ", ")) + u.names[i];
    std::ostringstream why_not;
    if (u.names.size() == 1)
      why_not << list << " is not informed by the data (a direction of the information with eigenvalue " << l;
    else
      why_not << list << " cannot be separated by these data (normalised information eigenvalue " << l;
    if (std::isfinite(move)) why_not << "; one standard error along this direction changes them by up to " << 100.0 * move << " %";
    why_not << ")";
    u.reason = why_not.str();
    out.groups.push_back(u);
  }
  return out;
}

double name_combination(Unidentifiable* u) {
  double e = -u->null_direction[0] / u->null_direction[1];
  if (std::abs(e + 1.0) < 0.05) {
    u->combination = u->names[0] + "/" + u->names[1];
    return -1.0;
  }
  if (std::abs(e - 1.0) < 0.05) {
    u->combination = u->names[0] + "*" + u->names[1];
    return 1.0;
  }
  std::ostringstream o;
  o << u->names[0] << "*" << u->names[1] << "^" << e;
  u->combination = o.str();
  return e;
}

void best_combination(Unidentifiable* u, const Eigen::MatrixXd& info, const std::vector<long>& rest,
                      const std::vector<std::string>& names, const std::vector<double>& theta,
                      const std::vector<double>& values, double variance, double rank_tolerance) {
  if (u->names.size() < 3) return;
  const auto index_of = [&](const std::string& n) {
    return long(std::find(names.begin(), names.end(), n) - names.begin());
  };
  std::vector<long> set = rest;
  for (const auto& n : u->names)
    if (std::find(set.begin(), set.end(), index_of(n)) == set.end()) set.push_back(index_of(n));
  const long ns = long(set.size());
  Eigen::VectorXd dinv(ns);
  for (long a = 0; a < ns; ++a) dinv(a) = 1.0 / std::sqrt(std::max(info(set[a], set[a]), 1e-300));
  Eigen::MatrixXd c(ns, ns);
  for (long a = 0; a < ns; ++a)
    for (long b = 0; b < ns; ++b) c(a, b) = info(set[a], set[b]) * dinv(a) * dinv(b);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(c);
  Eigen::MatrixXd pinv = Eigen::MatrixXd::Zero(ns, ns);
  for (long k = 0; k < ns; ++k)
    if (eig.eigenvalues()(k) >= rank_tolerance)
      pinv += eig.eigenvectors().col(k) * eig.eigenvectors().col(k).transpose() / eig.eigenvalues()(k);
  const auto pos = [&](long i) { return long(std::find(set.begin(), set.end(), i) - set.begin()); };
  const long a = index_of(u->names[0]);
  struct Pair {
    std::string text;
    double value, rel;
  };
  std::vector<Pair> pairs;
  for (std::size_t m = 1; m < u->names.size(); ++m) {
    const long b = index_of(u->names[m]);
    Unidentifiable two;
    two.names = {u->names[0], u->names[m]};
    two.null_direction = {u->null_direction[0], u->null_direction[m]};
    const double e = name_combination(&two);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(ns);
    g(pos(a)) = 1.0 / theta[std::size_t(a)] * dinv(pos(a));
    g(pos(b)) = e / theta[std::size_t(b)] * dinv(pos(b));
    const double var_log = variance * g.dot(pinv * g);
    pairs.push_back({two.combination, values[std::size_t(a)] * std::pow(values[std::size_t(b)], e),
                     std::sqrt(std::max(var_log, 0.0))});
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& x, const Pair& y) { return x.rel < y.rel; });
  u->combination = pairs.front().text;
  u->value = pairs.front().value;
  u->std = std::abs(pairs.front().value) * pairs.front().rel;
  std::ostringstream others;
  others << "; the best determined pair is " << pairs.front().text << " (relative error " << 100.0 * pairs.front().rel
         << " %)";
  for (std::size_t k = 1; k < pairs.size(); ++k)
    others << (k == 1 ? ", then " : ", ") << pairs[k].text << " (" << 100.0 * pairs[k].rel << " %)";
  u->reason += others.str();
}

}  // namespace qcd::design::identify_detail
