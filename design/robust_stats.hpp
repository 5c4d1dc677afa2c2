#pragma once
/// Internal to qcd::design: the robust statistics identification uses, once
/// each (the noise level of a signal, the residual spread, Huber weights).
#include <algorithm>
#include <cmath>
#include <vector>

namespace qcd::design::detail {

/// The upper median v[n/2] of a non-empty sample; reorders *v (nth_element).
inline double upper_median(std::vector<double>* v) {
  std::nth_element(v->begin(), v->begin() + long(v->size() / 2), v->end());
  return (*v)[v->size() / 2];
}

/// 1.4826 · median |v − median v|, the median absolute deviation scaled to
/// a normal σ; *v is overwritten with the absolute deviations.
inline double normal_mad(std::vector<double>* v) {
  const double med = upper_median(v);
  for (double& x : *v) x = std::abs(x - med);
  return 1.4826 * upper_median(v);
}

/// One reweighting step of iteratively reweighted least squares with the
/// Huber loss: cut c = 3 · 1.4826 · median|r| (3 robust σ about 0), weights
/// w = min(1, c/|r|) into *w, and the Huber cost Σ ρ(r) returned
/// (ρ = r² inside the cut, 2c|r| − c² outside).
inline double huber_reweight(const std::vector<double>& res, std::vector<double>* w) {
  std::vector<double> absr(res.size());
  for (std::size_t r = 0; r < res.size(); ++r) absr[r] = std::abs(res[r]);
  const double cut = 3.0 * 1.4826 * std::max(upper_median(&absr), 1e-300);
  double sse = 0.0;
  for (std::size_t r = 0; r < res.size(); ++r) {
    const double e = std::abs(res[r]);
    (*w)[r] = e <= cut ? 1.0 : cut / e;
    sse += e <= cut ? e * e : 2.0 * cut * e - cut * cut;
  }
  return sse;
}

}  // namespace qcd::design::detail
