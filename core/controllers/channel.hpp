#pragma once
/// What one channel law sees at a control instant (SPEC §5 channel model
/// ξ̈ = f + β·u + d) and what it returns.
#include "core/controllers/controller.hpp"

namespace qcd {

template <class T>
struct ChannelInput {
  T e = T(0);        ///< e = ξd − ξ
  T e_dot = T(0);    ///< ė = ξ̇d − ξ̇
  T ref_acc = T(0);  ///< ξ̈d
  T f = T(0);        ///< the nominal drift f(x)
  T beta = T(1);     ///< the nominal input gain β
  bool hold = false; ///< conditional anti-windup: freeze s and feed integrals a zero
  /// Smooth anti-windup of design runs: when `gated`, the integrals and s
  /// integrate `gate`·(their input), gate ∈ (0, 1] (see position_loop).
  bool gated = false;
  T gate = T(1);

  /// What an integrator of the law (∫e, I^a e, the filter state s) is fed instead of x.
  T integrand(const T& x) const { return hold ? T(0.0) : gated ? T(gate * x) : x; }
};

template <class T>
struct ChannelOutput {
  T u = T(0);      ///< the channel input
  T s = T(0);      ///< sliding variable (see ChannelTelemetry)
  T s_dot = T(0);  ///< its rate
};

/// The rate the first-order laws report for their sliding variable: the
/// backward difference (s_k − s_{k−1})/h, 0 at the first step.
template <class T>
class BackwardRate {
 public:
  explicit BackwardRate(double h) : h_(h) {}
  T operator()(const T& s) {
    const T rate = started_ ? T((s - previous_) / h_) : T(0.0);
    previous_ = s;
    started_ = true;
    return rate;
  }

 private:
  double h_;
  T previous_ = T(0.0);
  bool started_ = false;
};

}  // namespace qcd
