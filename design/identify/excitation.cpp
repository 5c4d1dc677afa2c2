// Excitation diagnostics (issue 18): how much each log excites the
// rotational dynamics beyond the torques the model does not explain, and
// which parameters take their information from weakly excited data.
#include <cmath>

#include "core/rotors.hpp"
#include "design/identify/internal.hpp"
#include "design/robust_stats.hpp"

namespace qcd::design::identify_detail {

namespace {

/// 1.4826·MAD about the median of a copy of v (the caller keeps v for the correlation).
double spread_about_median(std::vector<double> v) { return v.empty() ? 0.0 : detail::normal_mad(&v); }

}  // namespace

ExcitationStats excitation_stats(const FlightLog& log, const std::vector<Segment>& segments, const QuadParams& p,
                                 const ModelTerms& terms, double gap) {
  ExcitationStats out;
  const auto a = lagged_commands(log, p.actuator.motor_lag, gap, terms.delay);
  const std::vector<RateSample> rates = local_rate_derivatives(log, segments, 20);
  const Vec3<double> j(p.Jxx, p.Jyy, p.Jzz);
  const Mat4<double> mixing = wrench_matrix(p.layout);
  std::vector<double> tau[3], un[3];
  Vec3<double> ms = Vec3<double>::Zero();
  for (const RateSample& r : rates) {
    const Vec4<double> ak = a[r.k].cwiseMax(0.0).cwiseMin(1.0);
    const Vec4<double> f = rotor_thrusts(p.actuator, ak) * terms.thrust_scale;
    const Vec3<double> t = (mixing * f).tail<3>() + terms.torque_bias;  // rows τx, τy, τz of the body wrench
    const double omega_bar = net_rotor_speed(p.layout, rotor_speeds(p.actuator, ak));
    const Vec3<double> w = log.gyro[r.k];
    const Vec3<double> gyroscopic = p.Jr * Vec3<double>(w(1) * omega_bar, -w(0) * omega_bar, 0.0);
    const Vec3<double> u = j.cwiseProduct(r.wd) + w.cross(j.cwiseProduct(w)) - gyroscopic - t;
    for (int ax = 0; ax < 3; ++ax) {
      tau[ax].push_back(t(ax));
      un[ax].push_back(u(ax));
    }
    ms += w.cwiseAbs2();
  }
  out.samples = long(rates.size());
  if (rates.empty()) return out;
  out.rate_rms = (ms / double(rates.size())).cwiseSqrt();
  for (int ax = 0; ax < 3; ++ax) {
    out.torque_spread(ax) = spread_about_median(tau[ax]);
    out.unexplained_spread(ax) = spread_about_median(un[ax]);
    out.ratio(ax) = out.torque_spread(ax) > 0.0 ? out.unexplained_spread(ax) / out.torque_spread(ax)
                                                : std::numeric_limits<double>::infinity();
    double mt = 0.0, mu = 0.0;
    for (std::size_t i = 0; i < tau[ax].size(); ++i) { mt += tau[ax][i]; mu += un[ax][i]; }
    mt /= double(tau[ax].size());
    mu /= double(un[ax].size());
    double stu = 0.0, stt = 0.0, suu = 0.0;
    for (std::size_t i = 0; i < tau[ax].size(); ++i) {
      stu += (tau[ax][i] - mt) * (un[ax][i] - mu);
      stt += (tau[ax][i] - mt) * (tau[ax][i] - mt);
      suu += (un[ax][i] - mu) * (un[ax][i] - mu);
    }
    out.correlation(ax) = stt > 0.0 && suu > 0.0 ? stu / std::sqrt(stt * suu) : 0.0;
  }
  return out;
}

}  // namespace qcd::design::identify_detail
