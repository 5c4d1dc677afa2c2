#pragma once
/// Flight code from a controller configuration (issue 22): the six-channel
/// flight controller of SPEC §5 (PFOID-SMC-BS, PID-SMC or SMC-BS, position
/// loop, tilt limit, conditional anti-windup, attitude command filter) as one
/// self-contained C99 translation unit with every gain, order and filter
/// constant baked in, and the fractional operators as fixed-size SOE states
/// whose weights are computed here for the export's control period and
/// tolerance. No heap, nothing from libc beyond <math.h>.
///
///   ExportSummary s = export_c(options);   // s.files: qcd_controller.h/.c, …
///
/// The generated step function performs the library's arithmetic in the
/// library's order (core/controllers/, core/fractional/soe.hpp), so in
/// double it reproduces FlightController::command to rounding; in float it
/// is the same algorithm in single precision.
#include <string>
#include <vector>

#include "core/controllers/controller.hpp"

namespace qcd::codegen {

enum class Precision { single, double_precision };

struct ExportOptions {
  ControllerConfig<double> config;  ///< gains, orders, switching, limits, nominal vehicle
  double dt = 1e-3;                 ///< control period (s) the weights and filter are computed for
  Precision precision = Precision::double_precision;
  /// The SOE operators keep their tolerance (config.fractional.tolerance)
  /// over this much flight time (s); beyond it the oldest memory fades.
  double horizon_seconds = 600.0;
  std::string provenance;           ///< one line for the generated files' header comment
  /// When not empty, the first line of qcd_controller.h: "/* WARNING: <warning> */" (e.g. a check flight that
  /// diverged, exported only on request).
  std::string warning;

  /// Checks the controller (valid gains, kd ≠ 0, orders in range, design-only
  /// smooth limits off), the period and the operators' realisability.
  bool is_valid(std::string* error) const;
};

struct GeneratedFile {
  std::string name, text;
};

struct ExportSummary {
  bool ok = false;
  std::string message;               ///< why nothing was generated, when !ok
  std::vector<GeneratedFile> files;  ///< qcd_controller.h, qcd_controller.c, qcd_replay.c
  int operators = 0;                 ///< SOE operators (PFOID-SMC-BS: 12)
  int exponentials = 0;              ///< summed over the operators
  long state_bytes = 0;              ///< sizeof(qcd_controller) on a target with 4-byte int
  long constant_bytes = 0;           ///< the tables of constants (.rodata)
};

ExportSummary export_c(const ExportOptions& options);

/// The SOE step count the weights keep their promise over (horizon_seconds / dt).
long export_horizon_steps(const ExportOptions& options);

}  // namespace qcd::codegen
