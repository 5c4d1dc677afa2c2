// Excitation diagnostics (issue 18): how much each log excites the
// rotational dynamics beyond the torques the model does not explain, and
// which parameters take their information from weakly excited data.
#include <cmath>

#include "design/identify/internal.hpp"
#include "design/robust_stats.hpp"

namespace qcd::design::identify_detail {

namespace {

double spread_about_median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  const double med = v[v.size() / 2];
  for (double& x : v) x -= med;
  return detail::normal_mad(&v);
}

}  // namespace

ExcitationStats excitation_stats(const FlightLog& log, const std::vector<Segment>& segments, const QuadParams& p,
                                 const ModelTerms& terms, double gap) {
  ExcitationStats out;
  const auto a = lagged_commands(log, p.actuator.motor_lag, gap, terms.delay);
  const std::vector<RateSample> rates = local_rate_derivatives(log, segments, 20);
  const Vec3<double> j(p.Jxx, p.Jyy, p.Jzz);
  std::vector<double> tau[3], un[3];
  Vec3<double> ms = Vec3<double>::Zero();
  for (const RateSample& r : rates) {
    const Vec4<double> ak = a[r.k].cwiseMax(0.0).cwiseMin(1.0);
    const Vec4<double> f = rotor_thrusts(p.actuator, ak) * terms.thrust_scale;
    Vec3<double> t = terms.torque_bias;
    double omega_bar = 0.0;
    for (int i = 0; i < 4; ++i) {
      const auto& rot = p.layout.rotors[std::size_t(i)];
      t(0) += rot.position(1) * f(i);
      t(1) -= rot.position(0) * f(i);
      t(2) += p.layout.yaw_per_thrust * rot.spin * f(i);
      omega_bar += p.actuator.omega_max * rot.spin * ak(i);
    }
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
