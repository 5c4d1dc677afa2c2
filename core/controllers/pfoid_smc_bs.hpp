#pragma once
/// PFOID-SMC-BS, the seed's proposal (SPEC §5), one channel.
#include <utility>

#include "core/controllers/channel.hpp"

namespace qcd {

/// One channel of PFOID-SMC-BS. `Op` is a fractional operator with its rate,
/// `step(const T& sample)` returning `.value` and `.rate` (the time
/// derivative of the value) at the current sample, as
/// qcd::FractionalOperatorWithRate<T>: `integral` realises I^a (order −a) on
/// e, so its rate is D^(1−a) e; `caputo` realises I^(1−b) (order b − 1) on ė,
/// so its value is the Caputo D^b e and its rate D^(1+b) e (SPEC §5).
///
/// Discrete realisation (dt = h): everything is sampled at t_k; the filter
/// state follows ṡ = −γ s + σ by explicit Euler, s_{k+1} = s_k + h·ṡ_k, s_0 = 0.
template <class T, class Op>
class PfoidSmcBsChannel {
 public:
  PfoidSmcBsChannel(const ChannelGains<T>& g, Switching sw, const T& boundary_layer, Reaching reaching, double h,
                    Op integral, Op caputo)
      : g_(g), sw_(sw), phi_(boundary_layer), reaching_(reaching), h_(h),
        integral_(std::move(integral)), caputo_(std::move(caputo)), rate_(h) {}

  ChannelOutput<T> step(const ChannelInput<T>& in) {
    // SPEC §5: σ = kp e + ki I^a e + kd ε + kf D^b e, ε = ė + η e.
    const auto integral = integral_.step(in.integrand(in.e));
    const auto caputo = caputo_.step(in.e_dot);
    const T ia = integral.value, d_ia = integral.rate;  // I^a e, D^(1−a) e
    const T db = caputo.value, d_db = caputo.rate;      // D^b e, D^(1+b) e
    const T eps = in.e_dot + g_.eta * in.e;
    const T sigma = g_.kp * in.e + g_.ki * ia + g_.kd * eps + g_.kf * db;
    // The part of σ̇ the control can cancel: kp ė + ki D^(1−a)e + kf D^(1+b)e + kd(ξ̈d − f + η ė).
    const T known = g_.kp * in.e_dot + g_.ki * d_ia + g_.kf * d_db + g_.kd * (in.ref_acc - in.f + g_.eta * in.e_dot);
    const T bkd = in.beta * g_.kd;
    ChannelOutput<T> out;
    if (reaching_ == Reaching::second_order) {
      const T s_dot = -g_.gamma * s_ + sigma;
      out.u = (-g_.gamma * s_dot + known) / bkd + g_.lambda * s_ + g_.k * switching_function(sw_, s_dot, phi_);
      out.s = s_;
      out.s_dot = s_dot;
      if (!in.hold) s_ = s_ + T(h_) * in.integrand(s_dot);
    } else {
      out.u = known / bkd + g_.lambda * sigma + g_.k * switching_function(sw_, sigma, phi_);
      out.s = sigma;
      out.s_dot = rate_(sigma);
    }
    return out;
  }

 private:
  ChannelGains<T> g_;
  Switching sw_;
  T phi_;
  Reaching reaching_;
  double h_;
  Op integral_, caputo_;
  BackwardRate<T> rate_;
  T s_ = T(0.0);
};

}  // namespace qcd
