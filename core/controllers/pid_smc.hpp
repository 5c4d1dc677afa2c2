#pragma once
/// PID-SMC (seed ref. [15]; SPEC §5), one channel.
#include "core/controllers/channel.hpp"

namespace qcd {

/// σ = kp e + ki ∫e + kd ė, u = [kp ė + ki e + kd(ξ̈d − f)]/(β kd) + λσ + k·sign(σ).
/// The integral is the rectangle rule including the current sample,
/// ∫e(t_k) = ∫e(t_{k−1}) + h·e_k (the full-memory GL integral of order 1).
/// s_dot is the backward difference of σ (0 at t = 0).
template <class T>
class PidSmcChannel {
 public:
  PidSmcChannel(const ChannelGains<T>& g, Switching sw, const T& boundary_layer, double h)
      : g_(g), sw_(sw), phi_(boundary_layer), h_(h), rate_(h) {}

  ChannelOutput<T> step(const ChannelInput<T>& in) {
    const T de = in.integrand(in.e);  // d/dt ∫e
    if (!in.hold) integral_ = integral_ + T(h_) * de;
    const T sigma = g_.kp * in.e + g_.ki * integral_ + g_.kd * in.e_dot;
    ChannelOutput<T> out;
    out.u = (g_.kp * in.e_dot + g_.ki * de + g_.kd * (in.ref_acc - in.f)) / (in.beta * g_.kd) + g_.lambda * sigma +
            g_.k * switching_function(sw_, sigma, phi_);
    out.s = sigma;
    out.s_dot = rate_(sigma);
    return out;
  }

 private:
  ChannelGains<T> g_;
  Switching sw_;
  T phi_;
  double h_;
  BackwardRate<T> rate_;
  T integral_ = T(0.0);
};

}  // namespace qcd
