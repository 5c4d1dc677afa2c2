#pragma once
/// The `falsification` section of a closed-loop case (SPEC §11, issue 16):
/// the search space and budget of `qcd falsify`. The case's `requirements:`
/// are what is falsified; with a `bound.states` envelope X the requirement
/// `envelope: always (envelope >= 0)` is added (unless `envelope: false`).
///
///   falsification:
///     space:                        # each dimension opt-in
///       m: {relative: 0.2}          # a registry parameter: [lower, upper] or {relative: r}
///       T_m: [0, 0.03]              # vehicle: m, Jxx, Jyy, Jzz, l, Jr, kf, km, T_m, T_s
///       s_en: [0, 0.3]              # disturbances: s_en, A_ae, A_sn, wind, gust_start
///       gust_heading: [0, 360]      # deg from +x toward +y
///       initial: {x: [-0.1, 0.1]}   # offsets added to the case's initial state
///     envelope: true
///     screen: 64                    # Sobol points (plus the centre)
///     starts: 2                     # descents per requirement
///     iterations: 15                # Ipopt iterations per descent
///     budget: {simulations: 400, seconds: 600}
///     temperature: 1e-3             # τ of the smooth robustness
///     surrogate_layer: 0.1          # Φ of the tanh that replaces sign(·) in the descents' Jet runs (0: none)
///     seed: 1
///     threads: 2
///
/// Errors are InputError naming file, line and key.
#include <string>
#include <vector>

#include "app/case_file.hpp"
#include "verify/falsify.hpp"

namespace qcd::app {

struct FalsifyCase {
  std::string path, name;
  Case simulation;
  verify::FalsifyOptions options;
};

FalsifyCase load_falsify_case(const std::string& path);

/// The search scenario of a closed-loop case (its plant, controller,
/// trajectory, disturbances, run and initial state).
verify::FalsifyScenario falsify_scenario(const Case& c);

class YamlReader;
/// The dimensions of a `space:` mapping (the keys above), checked against
/// the closed-loop case `c` (a gust dimension needs a gust).
std::vector<verify::SearchDimension> read_search_space(const Case& c, const YamlReader& space);

}  // namespace qcd::app
