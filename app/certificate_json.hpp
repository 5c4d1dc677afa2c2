#pragma once
/// certificate.json (SPEC §10) of a certification, shared by `qcd certify`
/// and `qcd design` (its final round's certificate).
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "verify/certification.hpp"

namespace qcd::app {

/// The certificate's document: verdicts, channels at p̂, the paving, margins,
/// the falsification over P, tilt feasibility, inputs and statistics.
nlohmann::json certificate_json(const verify::CertificationSummary& summary,
                                const verify::CertificationOptions& options, const std::string& case_path);

/// 2-D projections of the paving as SVGs in `dir` (up to three pairs of P's
/// uncertain parameters), leaves as rectangles coloured by label. `form`:
/// verify::kFormSeed or kFormEnergy colours by that form's labels, −1 by the
/// selected forms together; `tag` prefixes the file names. Returns the files
/// written; a plot that failed is a line in `notes`.
std::vector<std::string> paving_plots(const verify::Certificate& cert, const verify::ParamBox& root,
                                      const std::string& dir, int form, const std::string& tag,
                                      std::vector<std::string>* notes);

}  // namespace qcd::app
