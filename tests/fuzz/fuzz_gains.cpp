// libFuzzer target: the controller-file reader (SPEC §14, DIR/gains.yaml) must
// either return a controller or throw InputError — never crash, hang or throw
// anything else. Whatever it accepts must be finite and inside the documented
// ranges, and must survive a write / read round trip unchanged, bit for bit
// (same_controller compares every field).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "app/controller_file.hpp"
#include "app/errors.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const qcd::app::ControllerFile f = qcd::app::parse_controller_file(text, "fuzz.yaml");
    for (const auto& c : f.config.gains) {
      const double v[] = {c.kp, c.ki, c.kd, c.kf, c.lambda, c.k, c.gamma, c.eta, c.a, c.b};
      for (double x : v)
        if (!std::isfinite(x)) std::abort();
      if (!(c.a > 0.0 && c.a <= 1.0) || !(c.b > 0.0 && c.b < 1.0)) std::abort();
    }
    if (!(f.dt_ctrl > 0.0 && f.dt_ctrl <= 0.1)) std::abort();
    const qcd::app::ControllerFile back =
        qcd::app::parse_controller_file(qcd::app::controller_file_yaml(f, "round trip"), "round-trip.yaml");
    if (!qcd::app::same_controller(f, back)) std::abort();
  } catch (const qcd::app::InputError&) {
  }
  return 0;
}
