#pragma once
/// One seed scenario of `qcd reproduce` on its own (the Python module's
/// qcd.reproduce): a case file of cases/paper run, and its cells of the
/// seed's tables (table3_trajectory1.csv, table4_rmse_helix.csv in the
/// case's folder) beside ours.
#include <atomic>
#include <string>

#include <nlohmann/json.hpp>

#include "app/closed_loop_case.hpp"

namespace qcd::app {

/// {"case", "table", "scenario", "controller", "condition", "uncertainty",
/// "s_en", "status", "cells": [{"channel", "metric", "seed", "ours",
/// "difference"}]}: the rows reproduction.json has for this case (SPEC §10),
/// "ours" null where the run diverged or the metric does not exist, and
/// difference = ours − seed. The run itself in *run. Throws InputError for a
/// case without a `reproduction` section or without its tables. `interrupt`
/// (when given) stops the run: status "not run (interrupted)", ours null.
nlohmann::json reproduce_scenario(const std::string& case_path, ClosedLoopOutcome* run,
                                  const std::atomic<bool>* interrupt = nullptr);

}  // namespace qcd::app
