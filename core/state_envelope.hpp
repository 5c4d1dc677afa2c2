#pragma once
/// X × U of SPEC §8: the state envelope X and the input box U that d⁺
/// assumes, which the `envelope` signal of SPEC §11 measures: a range per
/// state in StateIndex order and per input [u_z, u_φ, u_θ, u_ψ], which the
/// inputs as applied and as commanded must both stay in (lower == upper:
/// not constrained).
#include <array>

namespace qcd {

struct StateEnvelope {
  std::array<double, 12> lower{}, upper{};
  std::array<double, 4> input_lower{}, input_upper{};  ///< U, on the applied and the commanded inputs
};

}  // namespace qcd
