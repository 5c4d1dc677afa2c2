#pragma once
/// The `scenarios`, `synthesis` and `fit` sections of a case file (issue 5),
/// turned into qcd::design options. Every error is an InputError naming the
/// file, line and key.
///
/// scenarios: a list; each entry may give `name`, `trajectory`,
///   `disturbances` (the same forms as the case's top-level sections, which
///   are the defaults), `duration` (s), `mass_scale` (plant mass factor; the
///   controller keeps its nominal vehicle), `motor_lag` (the plant's T_m, s:
///   the thrust lags its command, SPEC §2), `weight`.
/// synthesis / fit (shared keys): `free` (a list of gain names for every
///   channel, or a mapping channel → list, `all` first), `orders`
///   ({free: bool, a: [lo, hi], b: [lo, hi]}), `bounds` ({all | channel:
///   {gain: [lo, hi]}}), `enforce_stability`, `margin`, `d_plus` ({channel: d⁺}),
///   `max_iterations`, `function_tolerance`, `threads`, `gradient_check`.
/// synthesis only: `dt_ctrl`, `boundary_layer`, `fractional_tolerance`,
///   `samples`, `weights` ({tracking: number | {channel: w}, effort, chattering}).
/// fit only: `data` (CSV path, overridden by --fit), `states` (list of state
///   names), `sigma` ({state: σ} or one number), `sigma_known`, `reference`
///   (`data`: a spline through the CSV's x_ref, y_ref, z_ref[, psi_ref];
///   `case`: the case's trajectory).
#include <string>

#include "app/case_file.hpp"
#include "app/controller_file.hpp"
#include "design/fit.hpp"
#include "design/synthesize.hpp"

namespace qcd::app {

/// Synthesis options of a loaded closed-loop case (needs `scenarios`; the
/// `synthesis` section is optional). Validates everything (InputError).
design::SynthesisOptions read_synthesis(const Case& c);

/// Fit options of a loaded closed-loop case and a recorded response CSV
/// (columns t, the fitted states, and x_ref, y_ref, z_ref unless
/// `reference: case`); `data_path` empty: the `fit` section's `data`.
design::FitOptions read_fit(const Case& c, const std::string& data_path);

/// Why a synthesis that ran has no usable result (exit status 3): its start
/// could not be evaluated (Ceres reports −1 for a cost it never computed),
/// naming the scenarios that diverge with the starting gains, or it ended at
/// a non-finite cost; "" when it has one, or when it was interrupted (a
/// partial result, the start kept).
std::string synthesis_no_result(const design::SynthesisSummary& s);
/// The same for a fit.
std::string fit_no_result(const design::FitSummary& s);

/// The controller file (SPEC §14) of a synthesis or fit of case `c`: its
/// final law (the case's settings with the new gains and orders, the clip and
/// switch of evaluated runs, not a design run's smooth limits) at the case's
/// control period — what the "after" runs flew.
ControllerFile synthesized_controller_file(const ControllerConfig<double>& final, const Case& c);

}  // namespace qcd::app
