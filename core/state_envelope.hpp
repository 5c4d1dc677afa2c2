#pragma once
/// X × U of SPEC §8: the state envelope X and the input box U that d⁺
/// assumes, which the `envelope` signal of SPEC §11 measures: a range per
/// state in StateIndex order and per applied input [u_z, u_φ, u_θ, u_ψ]
/// (lower == upper: not constrained).
#include <array>

namespace qcd {

struct StateEnvelope {
  std::array<double, 12> lower{}, upper{};
  std::array<double, 4> input_lower{}, input_upper{};  ///< U, on the inputs the rotors apply
};

}  // namespace qcd
