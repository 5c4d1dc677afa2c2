// libFuzzer target: the gains-file reader must either return gains or throw
// InputError — never crash, hang or throw anything else. Whatever it accepts
// must be finite and inside the documented ranges, and must survive a write /
// read round trip unchanged (gains_yaml prints %.17g).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "app/errors.hpp"
#include "app/gains_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto g = qcd::app::parse_gains_text(text, "fuzz.yaml");
    for (const auto& c : g) {
      const double v[] = {c.kp, c.ki, c.kd, c.kf, c.lambda, c.k, c.gamma, c.eta, c.a, c.b};
      for (double x : v)
        if (!std::isfinite(x)) std::abort();
      if (!(c.a > 0.0 && c.a <= 1.0) || !(c.b > 0.0 && c.b < 1.0)) std::abort();
    }
    const auto back = qcd::app::parse_gains_text(qcd::app::gains_yaml(g, "round trip"), "round-trip.yaml");
    for (std::size_t i = 0; i < g.size(); ++i)
      if (back[i].kp != g[i].kp || back[i].ki != g[i].ki || back[i].kd != g[i].kd || back[i].kf != g[i].kf ||
          back[i].lambda != g[i].lambda || back[i].k != g[i].k || back[i].gamma != g[i].gamma ||
          back[i].eta != g[i].eta || back[i].a != g[i].a || back[i].b != g[i].b)
        std::abort();
  } catch (const qcd::app::InputError&) {
  }
  return 0;
}
