#pragma once
/// certificate.json (SPEC §10) of a certification, shared by `qcd certify`
/// and `qcd design` (its final round's certificate).
#include <string>

#include <nlohmann/json.hpp>

#include "verify/certification.hpp"

namespace qcd::app {

/// The certificate's document: verdicts, channels at p̂, the paving, margins,
/// the falsification over P, tilt feasibility, inputs and statistics.
nlohmann::json certificate_json(const verify::CertificationSummary& summary,
                                const verify::CertificationOptions& options, const std::string& case_path);

}  // namespace qcd::app
