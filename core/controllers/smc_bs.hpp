#pragma once
/// SMC-BS (seed refs. [14]/[19]; SPEC §5), one channel.
#include "core/controllers/channel.hpp"

namespace qcd {

/// s = ε = ė + η e, u = (ξ̈d − f + η ė)/β + λ s + k·sign(s).
/// s_dot is the backward difference of s (0 at t = 0).
template <class T>
class SmcBsChannel {
 public:
  SmcBsChannel(const ChannelGains<T>& g, Switching sw, const T& boundary_layer, double h)
      : g_(g), sw_(sw), phi_(boundary_layer), rate_(h) {}

  ChannelOutput<T> step(const ChannelInput<T>& in) {
    const T s = in.e_dot + g_.eta * in.e;
    ChannelOutput<T> out;
    out.u = (in.ref_acc - in.f + g_.eta * in.e_dot) / in.beta + g_.lambda * s + g_.k * switching_function(sw_, s, phi_);
    out.s = s;
    out.s_dot = rate_(s);
    return out;
  }

 private:
  ChannelGains<T> g_;
  Switching sw_;
  T phi_;
  BackwardRate<T> rate_;
};

}  // namespace qcd
