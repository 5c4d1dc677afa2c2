// One code path for double, ceres::Jet and intervals (issue 2; STYLE: Sophus-style
// explicit instantiation so every template compiles for every scalar).
#include <gtest/gtest.h>

#include <ceres/jet.h>

#include <random>

#include "core/euler_model.hpp"
#include "core/plant.hpp"
#include "core/rigid_body_model.hpp"
#include "core/simulate.hpp"
#include "verify/interval.hpp"

namespace qcd {

using Jet16 = ceres::Jet<double, 16>;
using verify::Interval;

// Explicit instantiations: each must compile for each scalar.
template Vec12<double> euler_derivative<double>(const QuadParamsTpl<double>&, const Vec12<double>&,
                                                const Vec4<double>&, const double&, const Vec6<double>&);
template Vec12<Jet16> euler_derivative<Jet16>(const QuadParamsTpl<Jet16>&, const Vec12<Jet16>&, const Vec4<Jet16>&,
                                              const Jet16&, const Vec6<Jet16>&);
template Vec12<Interval> euler_derivative<Interval>(const QuadParamsTpl<Interval>&, const Vec12<Interval>&,
                                                    const Vec4<Interval>&, const Interval&, const Vec6<Interval>&);
template PlantVec<Jet16> plant_derivative<Jet16>(const QuadParamsTpl<Jet16>&, const PlantVec<Jet16>&,
                                                 const ActuatorHold<Jet16>&, const Vec6<Jet16>&);
template PlantVec<Interval> plant_derivative<Interval>(const QuadParamsTpl<Interval>&, const PlantVec<Interval>&,
                                                       const ActuatorHold<Interval>&, const Vec6<Interval>&);
template RigidVec<Jet16> rigid_body_derivative<Jet16>(const QuadParamsTpl<Jet16>&, const RigidVec<Jet16>&,
                                                      const RotorOutput<Jet16>&, const Vec3<Jet16>&,
                                                      const Vec3<Jet16>&);
template RigidVec<Interval> rigid_body_derivative<Interval>(const QuadParamsTpl<Interval>&, const RigidVec<Interval>&,
                                                            const RotorOutput<Interval>&, const Vec3<Interval>&,
                                                            const Vec3<Interval>&);
template ActuatorCommand<Jet16> actuator_command<Jet16>(const RotorLayoutTpl<Jet16>&, const ActuatorTpl<Jet16>&,
                                                        const Vec4<Jet16>&);

namespace {

// The free variables: 12 states, then m, Jxx, Jr, l (parameters).
constexpr int kFree = 16;

template <class T>
Vec12<T> evaluate(const Eigen::Matrix<T, kFree, 1>& v, const Vec4<double>& u, double omega_bar) {
  QuadParamsTpl<T> p = paper_params().cast<T>();
  p.m = v(12);
  p.Jxx = v(13);
  p.Jr = v(14);
  p.l = v(15);
  const Vec12<T> x = v.template head<12>();
  return euler_derivative<T>(p, x, u.cast<T>(), T(omega_bar), Vec6<T>::Zero());
}

Eigen::Matrix<double, kFree, 1> base_point() {
  Eigen::Matrix<double, kFree, 1> v;
  v << 0.2, 0.4, -0.3, 0.8, 0.5, -1.2, 1.0, 0.3, -0.5, 0.7, 0.2, -0.4, 1.12, 0.0119, 8.5e-4, 0.23;
  return v;
}

TEST(ScalarTypes, JetJacobianMatchesCentralDifferences) {
  const Vec4<double> u(11.5, 0.02, -0.01, 0.003);
  const double omega_bar = 30.0;
  const Eigen::Matrix<double, kFree, 1> v0 = base_point();
  Eigen::Matrix<Jet16, kFree, 1> vj;
  for (int i = 0; i < kFree; ++i) vj(i) = Jet16(v0(i), i);
  const Vec12<Jet16> fj = evaluate<Jet16>(vj, u, omega_bar);
  for (int j = 0; j < kFree; ++j) {
    const double h = 1e-6 * std::max(1.0, std::abs(v0(j))) * (j >= 12 ? 1e-2 : 1.0);
    Eigen::Matrix<double, kFree, 1> vp = v0, vm = v0;
    vp(j) += h;
    vm(j) -= h;
    const Vec12<double> fd = (evaluate<double>(vp, u, omega_bar) - evaluate<double>(vm, u, omega_bar)) / (2 * h);
    for (int i = 0; i < 12; ++i) {
      const double ad = fj(i).v(j);
      EXPECT_NEAR(ad, fd(i), 1e-6 * std::max(1.0, std::abs(fd(i))))
          << "d(" << kStateNames[i] << "_dot)/d(var " << j << ")";
    }
  }
}

TEST(ScalarTypes, IntervalEnclosesSampledDynamics) {
  std::mt19937_64 rng(20261214);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const Vec4<double> u(11.5, 0.02, -0.01, 0.003);
  const double omega_bar = 30.0;
  const Eigen::Matrix<double, kFree, 1> center = base_point();
  int samples = 0;
  for (int box = 0; box < 20; ++box) {
    Eigen::Matrix<double, kFree, 1> lo, hi;
    for (int i = 0; i < kFree; ++i) {
      const double w = (i >= 12 ? 0.2 * std::abs(center(i)) : 1.0) * unit(rng);
      lo(i) = center(i) - w * unit(rng);
      hi(i) = center(i) + w * unit(rng);
    }
    Eigen::Matrix<Interval, kFree, 1> vi;
    for (int i = 0; i < kFree; ++i) vi(i) = Interval(lo(i), hi(i));
    const Vec12<Interval> enclosure = evaluate<Interval>(vi, u, omega_bar);
    for (int s = 0; s < 500; ++s) {
      Eigen::Matrix<double, kFree, 1> v;
      for (int i = 0; i < kFree; ++i) v(i) = lo(i) + (hi(i) - lo(i)) * unit(rng);
      const Vec12<double> f = evaluate<double>(v, u, omega_bar);
      for (int i = 0; i < 12; ++i) {
        ASSERT_LE(enclosure(i).lower(), f(i)) << "box " << box << " state " << kStateNames[i];
        ASSERT_GE(enclosure(i).upper(), f(i)) << "box " << box << " state " << kStateNames[i];
      }
      ++samples;
    }
  }
  EXPECT_EQ(samples, 10000);
}

}  // namespace
}  // namespace qcd
