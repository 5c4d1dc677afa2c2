// Robustness margins by bisection, and the falsification points of a box.
#include "verify/certify/internal.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <map>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "core/distributed.hpp"
#include "verify/falsify.hpp"

namespace qcd::verify {


ParamBox scaled_box(const ParamPoint& nominal, const std::vector<int>& which, double delta) {
  ParamBox b;
  b.lower = b.upper = nominal;
  for (int j : which) {
    const double a = nominal[j] * (1.0 - delta), c = nominal[j] * (1.0 + delta);
    b.lower[j] = std::min(a, c);
    b.upper[j] = std::max(a, c);
  }
  return b;
}


MarginResult certify_margin(const CertifyOptions& options, const std::vector<int>& which, double delta_max,
                            double tolerance, DplusCache* shared) {
  MarginResult r;
  const ParamPoint nominal = options.nominal();
  DplusCache local;
  DplusCache& cache = shared ? *shared : local;
  auto certified = [&](double delta, ParamBox* box) {
    CertifyOptions o = options;
    o.box = scaled_box(nominal, which, delta);
    o.progress = nullptr;
    *box = o.box;
    ++r.steps;
    return certify(o, &cache).verdict == Label::holds;
  };
  ParamBox box;
  if (!certified(0.0, &box)) {
    r.delta = 0.0;
    r.delta_upper = 0.0;
    r.box = box;
    return r;
  }
  r.box = box;
  if (certified(delta_max, &box)) {
    r.delta = r.delta_upper = delta_max;
    r.saturated = true;
    r.box = box;
    return r;
  }
  double lo = 0.0, hi = delta_max;
  // Agreed between MPI ranks: each step is a collective paving.
  while (hi - lo > tolerance && !distributed_agree_stop(options.interrupt)) {
    const double mid = 0.5 * (lo + hi);
    if (certified(mid, &box)) {
      lo = mid;
      r.box = box;
    } else {
      hi = mid;
    }
  }
  r.delta = lo;
  r.delta_upper = hi;
  return r;
}

std::vector<ParamPoint> falsification_points(const ParamBox& box, int count, unsigned long seed) {
  std::vector<int> free;
  for (int j = 0; j < kParamCount; ++j)
    if (box.upper[j] > box.lower[j]) free.push_back(j);
  std::vector<ParamPoint> pts;
  const std::size_t nc = free.size() <= 10 ? (std::size_t(1) << free.size()) : 0;
  for (std::size_t mask = 0; mask < nc; ++mask) {
    ParamPoint p = box.lower;
    for (std::size_t k = 0; k < free.size(); ++k)
      p[free[k]] = (mask >> k) & 1 ? box.upper[free[k]] : box.lower[free[k]];
    pts.push_back(p);
  }
  // Then Sobol points with a seeded shift (verify/falsify.hpp's sobol_points).
  const std::vector<double> lo(box.lower.begin(), box.lower.end()), hi(box.upper.begin(), box.upper.end());
  for (const std::vector<double>& x : sobol_points(lo, hi, count, seed)) {
    ParamPoint p;
    std::copy(x.begin(), x.end(), p.begin());
    pts.push_back(p);
  }
  return pts;
}

}  // namespace qcd::verify
