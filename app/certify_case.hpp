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
///     margin: {tolerance: 0.005, max: 0.5, parameters: [m]}   # default: P's uncertain ones
///     falsification: {points: 8, seed: 1, threads: 2}          # points: 0 turns it off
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
#include "verify/certify.hpp"

namespace qcd::app {

struct CertifyCase {
  std::string path, name;
  Case simulation;                    ///< the closed-loop case (falsification runs)
  verify::CertifyOptions options;
  std::vector<int> margin_parameters; ///< CertParam indices
  double margin_tolerance = 0.005, margin_max = 0.5;
  bool margins = true;
  int falsification_points = 8;
  unsigned long falsification_seed = 1;
  int falsification_threads = 2;      ///< worker threads of the simulations (results do not depend on it)
};

CertifyCase load_certify_case(const std::string& path);

}  // namespace qcd::app
