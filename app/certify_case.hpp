#pragma once
/// The `certify` section of a case file (issue 8). The file is a closed-loop
/// case (its `controller` gives the gains, its `trajectory` and
/// `disturbances` the falsification runs) with a `bound` section (the
/// (t, x, u) envelope and amplitudes of SPEC §8's d⁺, app/bound_case.hpp) and:
///
///   certify:
///     channels: [phi, theta, psi, z, x, y]
///     parameters:                 # the box P: [lower, upper] or {relative: r}
///       m: {relative: 0.2}        # any of m, Jxx, Jyy, Jzz, l, Jr, kf, s_en, A_ae, A_sn, wind
///     inequalities: [seed, energy]
///     width_limit: 0.0625         # relative to P's width, per dimension
///     max_boxes: 500              # boxes examined: the deterministic budget
///     time_limit: 300             # s: a safety net only (marks the result partial)
///     threads: 2                  # the paving's: a box's channels side by side (same bits for any count)
///     margin: {tolerance: 0.005, max: 0.5, parameters: [m]}   # default: P's uncertain ones
///     falsification: {points: 8, seed: 1, threads: 2, starts: 1, iterations: 5, simulations: 200}
///                                 # qcd falsify's search over P (points: Sobol points besides the
///                                 # centre, the corners and the witnesses; points: 0 and no margin
///                                 # parameters (or margin: {enabled: false}) turn it off); the case's `requirements` and the
///                                 # envelope X (always) are falsified; `space:` (qcd falsify's keys,
///                                 # e.g. {T_m: [0, 0.03]}) adds dimensions beyond P: searched, not certified
///
/// Of the `bound` section's options the certifier uses relative_gap (a d⁺
/// bracket this tight is final) and max_boxes (branch-and-bound boxes per
/// d⁺ sub-search); it runs no Ipopt and ignores the bound's time_limit, so a
/// certificate does not depend on the machine's speed.
///
/// Errors are InputError naming file, line and key.
#include <string>
#include <vector>

#include "app/case_file.hpp"
#include "verify/certification.hpp"

namespace qcd::app {

struct CertifyCase {
  std::string path, name;
  Case simulation;                    ///< the closed-loop case (falsification runs)
  verify::CertifyOptions options;
  verify::MarginOptions margin;               ///< parameters: box indices (default: P's uncertain ones)
  verify::FalsificationBudget falsification;  ///< threads do not change the results
};

CertifyCase load_certify_case(const std::string& path);

/// What `qcd certify` runs for a loaded case: the paving, margins, the
/// falsification over P of the case's requirements (and the envelope), and
/// the tilt feasibility at the controller's tilt limit.
verify::CertificationOptions certification_options(const CertifyCase& c);

}  // namespace qcd::app
