#pragma once
/// The `bound` section of a case file (issue 7): the box of SPEC §8 over
/// which `qcd bound` brackets the worst-case lumped disturbance d⁺_i.
///
///   vehicle: paper                 # the nominal parameters p̂ the controller uses
///   duration: 15                   # optional; the default horizon
///   bound:
///     horizon: 15                  # T (s): t ∈ [0, T]
///     channels: [phi, theta, psi, z, x, y]
///     disturbances:                # SPEC §3 amplitudes: a number or [lo, hi]
///       s_en: 1.0
///       A_ae: 1.0
///       A_sn: 1.0                  # noise term ∈ [0, A_sn]
///       wind: {peak: 3.0, direction_deg: 45, c_w: 0.3, c_wm: 0.01}
///     states:   {phi: [-0.61, 0.61], theta_dot: [-5, 5], x_dot: [-3, 3], …}   # rad, rad/s, m/s; absent: 0
///     inputs:   {u_z: [0, 22], u_phi: [-2, 2], u_theta: [-2, 2], u_psi: [-0.2, 0.2]}
///     omega_bar: [-200, 200]       # rad/s
///     parameters: {m: [0.896, 1.344], Jxx: {relative: 0.2}, l: {relative: 0.05}, …}
///     options: {relative_gap: 1e-3, max_boxes: 2000000, time_limit: 300, seed: 1,
///               ipopt: {starts: 8, tol: 1e-9, max_iter: 200, print_level: 0},
///               physical_only: true}   # only vehicles with Jxx + Jyy >= Jzz and companions (SPEC §8)
///
/// Every range is a number (fixed) or [lower, upper]; parameters also accept
/// {relative: r} for nominal·[1 − r, 1 + r]. Errors are InputError naming the
/// file, line and key.
#include <string>

#include <nlohmann/json.hpp>

#include "app/case_file.hpp"
#include "verify/bound.hpp"

namespace qcd::app {

struct BoundCase {
  std::string path;
  std::string name;
  verify::BoundProblem problem;
  verify::BoundOptions options;
};

/// bounds.json (SPEC §10) of a bound.
nlohmann::json bounds_json(const verify::BoundSummary& s, bool physical_only);

/// Loads a case file with a `bound` section.
BoundCase load_bound_case(const std::string& path);
/// The `bound` section of a file already read as a case (its vehicle is the nominal).
BoundCase bound_case_of(const Case& c);
/// The same from YAML text (`origin` names it in errors).
BoundCase parse_bound_case(const std::string& text, const std::string& origin);

/// The `parameters` key of a bound or certify section: false when it is
/// absent or `nominal` (the nominal point alone, asked for by name), true when
/// it is a mapping of ranges to read. An empty mapping or any other value is
/// an InputError at the key; `nominal_alone` ends its hint ("to certify the
/// nominal point alone").
bool has_parameter_ranges(const YamlReader& section, const std::string& nominal_alone);

}  // namespace qcd::app
