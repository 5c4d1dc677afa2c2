#pragma once
/// `qcd montecarlo`'s campaign from a case and montecarlo.json's document:
/// the one path the CLI (app/montecarlo_command.cpp) and the Python module
/// (qcd.montecarlo) share.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/falsify_case.hpp"
#include "verify/montecarlo.hpp"

namespace qcd::app {

/// The campaign of a falsification case: its space and requirements, `runs`
/// points drawn by `sampling` ("sobol" or "random"), threads > 0 overriding
/// the case's. Throws InputError (naming `case_path`) when it is invalid.
verify::MonteCarloOptions montecarlo_options(const FalsifyCase& fc, const std::string& case_path, long runs,
                                             const std::string& sampling, int threads);

/// montecarlo.json's document of a finished (or interrupted) campaign, and
/// the report's rows of the same numbers.
struct MonteCarloTables {
  nlohmann::json document;
  std::vector<std::vector<std::string>> requirement_rows, metric_rows;
  std::string verdict;
  long diverged = 0;
};
MonteCarloTables montecarlo_tables(const std::string& case_path, const std::string& sampling,
                                   const verify::MonteCarloOptions& o, const verify::MonteCarloSummary& sum);

}  // namespace qcd::app
