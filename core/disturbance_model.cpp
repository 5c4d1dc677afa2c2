#include "core/disturbance_model.hpp"

#include <sstream>

namespace qcd {

bool DisturbanceOptions::is_valid(std::string* error) const {
  std::ostringstream problems;
  const auto check = [&](bool ok, const std::string& what) {
    if (!ok) problems << (problems.tellp() > 0 ? "; " : "") << what;
  };
  const auto nonneg = [](double v) { return std::isfinite(v) && v >= 0.0; };
  check(nonneg(aero_amplitude), "aero_amplitude must be a finite number >= 0");
  check(nonneg(sensor_amplitude), "sensor_amplitude must be a finite number >= 0");
  check(nonneg(external_scale), "external_scale must be a finite number >= 0");
  check(std::isfinite(external_phase), "external_phase must be finite");
  check(std::isfinite(aero_phase), "aero_phase must be finite");
  check(nonneg(gust.peak), "gust.peak must be a finite number >= 0");
  check(std::isfinite(gust.start), "gust.start must be finite");
  check(std::isfinite(gust.ramp) && gust.ramp > 0.0, "gust.ramp must be a finite number > 0");
  check(gust.direction.allFinite() && gust.direction.norm() > 0.0, "gust.direction must be a finite nonzero vector");
  check(nonneg(gust.drag), "gust.drag must be a finite number >= 0");
  check(nonneg(gust.moment), "gust.moment must be a finite number >= 0");
  if (dryden.enabled) {
    check(std::isfinite(dryden.altitude) && dryden.altitude > 0.0 && dryden.altitude <= 304.8,
          "dryden.altitude must be in (0, 304.8] m (MIL-HDBK-1797 low-altitude form)");
    check(nonneg(dryden.wind_at_6m), "dryden.wind_at_6m must be a finite number >= 0");
    check(nonneg(dryden.airspeed), "dryden.airspeed must be a finite number >= 0 (0: the mean wind)");
    check(dryden.direction.allFinite() && dryden.direction.head<2>().norm() > 0.0,
          "dryden.direction must have a nonzero horizontal part");
  }
  for (std::size_t i = 0; i < measurement_sigma.size(); ++i)
    check(nonneg(measurement_sigma[i]),
          "measurement_sigma of " + std::string(kStateNames[i]) + " must be a finite number >= 0");
  if (problems.tellp() == 0) return true;
  if (error != nullptr) *error = problems.str();
  return false;
}

}  // namespace qcd
