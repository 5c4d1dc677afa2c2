#pragma once
/// A design case (issue 17): a certify case (vehicle, controller with the
/// starting gains, trajectory, disturbances, requirements, `bound` with X and
/// U, `certify` with P) plus the synthesis's `scenarios` and `synthesis`
/// sections (app/synthesize_case.hpp: which gains are free and their bounds)
/// and
///
///   design:
///     form: energy        # or seed: the §8 inequalities the synthesis keeps
///     margin: 0.05        # k ≥ (1 + margin)·d⁺/min β over P
///     max_rounds: 3
///     envelope_growth: 1.25     # a left range of X × U grows to this factor past the excursion
///     requirement_weight: 10    # settle(z|x|y, …) requirements as hinge penalties in the cost (0: off)
///     settle_target: 0.5        # … aiming at this fraction of the requirement's band
///
/// Errors are InputError naming file, line and key.
#include <string>

#include <nlohmann/json.hpp>

#include "app/certify_case.hpp"
#include "app/controller_file.hpp"
#include "loop/design_loop.hpp"

namespace qcd::app {

struct DesignCase {
  std::string path, name;
  CertifyCase certify;
  loop::DesignLoopOptions options;
};

DesignCase load_design_case(const std::string& path);

/// Whether `qcd design` writes gains.yaml: never uncertified gains of an
/// interrupted loop presented as its result.
inline bool writes_gains(const loop::DesignLoopSummary& sum) { return !sum.partial() || sum.final_certified; }
/// Whether the loop's gains come from a round with a certificate (written
/// as certificate.json and falsification.json).
inline bool has_final_certificate(const loop::DesignLoopSummary& sum) {
  return sum.final_round > 0 && !sum.certification.certificate.boxes.empty();
}

/// design.json (SPEC §12) of a loop run on the case at `case_path`; it names
/// gains.yaml, certificate.json and falsification.json where `qcd design` writes them.
nlohmann::json design_json(const loop::DesignLoopSummary& sum, const loop::DesignLoopOptions& o,
                           const std::string& case_path);

/// The controller file (SPEC §14) `qcd design` writes as gains.yaml: the
/// loop's final law at the case's control period, with the certificate's box
/// and what it covers when the final round has a certificate.
ControllerFile designed_controller_file(const loop::DesignLoopSummary& sum, const DesignCase& dc);

}  // namespace qcd::app
