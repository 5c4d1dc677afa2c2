#pragma once
/// X of SPEC §8: the state envelope d⁺ assumes and the `envelope` signal of
/// SPEC §11 measures, a range per state in StateIndex order (lower == upper:
/// not constrained).
#include <array>

namespace qcd {

struct StateEnvelope {
  std::array<double, 12> lower{}, upper{};
};

}  // namespace qcd
