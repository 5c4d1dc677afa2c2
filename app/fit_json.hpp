#pragma once
/// fit.json's document (`qcd synthesize CASE.yaml --fit DATA.csv`): the one
/// path the CLI (app/synthesize_command.cpp) and the Python module (qcd.fit)
/// share.
#include <nlohmann/json.hpp>

#include "design/fit.hpp"

namespace qcd::app {

/// Fitted values with their standard deviations and 95 % intervals (null
/// where the covariance failed), costs, residuals, iterations, the gradient check.
nlohmann::json fit_json(const design::FitSummary& s);

}  // namespace qcd::app
