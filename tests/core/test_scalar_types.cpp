// One code path for double, ceres::Jet and intervals (issue 2; STYLE: Sophus-style
// explicit instantiation so every template compiles for every scalar).
#include <gtest/gtest.h>

#include <ceres/jet.h>

#include <random>

#include "core/closed_loop.hpp"
#include "core/controllers/controller.hpp"
#include "core/euler_model.hpp"
#include "core/open_loop.hpp"
#include "core/plant.hpp"
#include "core/rigid_body_model.hpp"
#include "core/simulate.hpp"
#include "verify/interval.hpp"

namespace qcd {

using Jet16 = ceres::Jet<double, 16>;
using verify::Interval;

// Explicit instantiations: each must compile for each scalar.
template Vec12<double> euler_derivative<double, double>(const QuadParamsTpl<double>&, const Vec12<double>&,
                                                const Vec4<double>&, const double&, const Vec6<double>&);
template Vec12<Jet16> euler_derivative<Jet16, Jet16>(const QuadParamsTpl<Jet16>&, const Vec12<Jet16>&, const Vec4<Jet16>&,
                                              const Jet16&, const Vec6<Jet16>&);
template Vec12<Interval> euler_derivative<Interval, Interval>(const QuadParamsTpl<Interval>&, const Vec12<Interval>&,
                                                    const Vec4<Interval>&, const Interval&, const Vec6<Interval>&);
template PlantVec<Jet16> plant_derivative<Jet16, Jet16>(const QuadParamsTpl<Jet16>&, const PlantVec<Jet16>&,
                                                 const ActuatorHold<Jet16>&, const Vec6<Jet16>&);
template PlantVec<Interval> plant_derivative<Interval, Interval>(const QuadParamsTpl<Interval>&, const PlantVec<Interval>&,
                                                       const ActuatorHold<Interval>&, const Vec6<Interval>&);
template RigidVec<Jet16> rigid_body_derivative<Jet16>(const QuadParamsTpl<Jet16>&, const RigidVec<Jet16>&,
                                                      const RotorOutput<Jet16>&, const Vec3<Jet16>&,
                                                      const Vec3<Jet16>&);
template RigidVec<Interval> rigid_body_derivative<Interval>(const QuadParamsTpl<Interval>&, const RigidVec<Interval>&,
                                                            const RotorOutput<Interval>&, const Vec3<Interval>&,
                                                            const Vec3<Interval>&);
template ActuatorCommand<Jet16> actuator_command<Jet16, Jet16>(const RotorLayoutTpl<Jet16>&, const ActuatorTpl<Jet16>&,
                                                        const Vec4<Jet16>&);
// Double parameters with a Jet state (synthesis: only the gains are differentiated).
template PlantVec<Jet16> plant_derivative<double, Jet16>(const QuadParamsTpl<double>&, const PlantVec<Jet16>&,
                                                         const ActuatorHold<Jet16>&, const Vec6<Jet16>&);
template ActuatorCommand<Jet16> actuator_command<double, Jet16>(const RotorLayoutTpl<double>&,
                                                                const ActuatorTpl<double>&, const Vec4<Jet16>&);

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
  return euler_derivative<T, T>(p, x, u.cast<T>(), T(omega_bar), Vec6<T>::Zero());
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

// Parameters held as doubles beside a Jet state (what synthesis runs) against
// the same parameters as Jets with zero derivatives (what it ran before): the
// same closed loop to rounding, values and derivatives, over the first 0.1 s
// (50 periods) of the seed's PFOID-SMC-BS with a 20 ms motor lag, the gains of
// three channels free. The two differ only where a quotient of parameters is
// rounded once (double) or as a product with a reciprocal (Jet): measured
// 4e-16 after one period, 2e-14 after 50; the closed loop then amplifies that
// rounding (1e-10 after 200 periods, 3e-7 at worst over 2 s), so the test
// stops where the difference is still the rounding's.
TEST(ScalarTypes, DoubleParametersBesideJetStateMatchJetParameters) {
  QuadParams plant = paper_params();
  plant.actuator.motor_lag = 0.02;
  ControllerConfig<double> seed = seed_controller_config(ControllerType::pfoid_smc_bs);
  seed.switching = Switching::tanh;  // as synthesis runs it: no relay to amplify a rounding difference
  seed.boundary_layer = 1.0;
  ControllerConfig<Jet16> cfg = seed.cast<Jet16>();
  // kp, kd, lambda, k of z, x and phi: 12 derivative lanes.
  const int channels[] = {kChZ, kChX, kChPhi};
  int lane = 0;
  for (const int c : channels) {
    cfg.gains[c].kp.v[lane++] = 1.0;
    cfg.gains[c].kd.v[lane++] = 1.0;
    cfg.gains[c].lambda.v[lane++] = 1.0;
    cfg.gains[c].k.v[lane++] = 1.0;
  }
  SimOptions opt;
  opt.duration = 0.1;
  opt.dt_ctrl = 2e-3;
  opt.substeps = 2;
  FlightReference<Jet16> target;
  target.pos << Jet16(0.5), Jet16(-0.3), Jet16(1.0);
  const auto reference = [&](double) { return target; };
  const auto run = [&](const auto& params) {
    NoDisturbance<Jet16> none;
    std::vector<PlantVec<Jet16>> states;
    const SimResult r = run_closed_loop(params, cfg, reference, none, opt, Vec12<Jet16>::Zero().eval(),
                                        [&](const ClosedLoopView<Jet16>& v) { states.push_back(v.step.state); });
    EXPECT_EQ(r.status, SimStatus::ok);
    return states;
  };
  const std::vector<PlantVec<Jet16>> mixed = run(plant), uniform = run(plant.cast<Jet16>());
  ASSERT_EQ(mixed.size(), uniform.size());
  ASSERT_EQ(mixed.size(), std::size_t(51));
  double worst = 0.0, largest_derivative = 0.0;
  for (std::size_t k = 0; k < mixed.size(); ++k)
    for (int i = 0; i < 16; ++i) {
      const Jet16& a = mixed[k](i);
      const Jet16& b = uniform[k](i);
      worst = std::max(worst, std::abs(a.a - b.a) / std::max(1.0, std::abs(b.a)));
      for (int j = 0; j < 16; ++j) {
        worst = std::max(worst, std::abs(a.v[j] - b.v[j]) / std::max(1.0, std::abs(b.v[j])));
        largest_derivative = std::max(largest_derivative, std::abs(b.v[j]));
      }
    }
  EXPECT_LT(worst, 1e-13);
  EXPECT_GT(largest_derivative, 1e-3);  // the gains do move the trajectory
}

}  // namespace
}  // namespace qcd
