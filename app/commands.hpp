#pragma once
/// One function per `qcd` command; main.cpp only parses arguments and dispatches.
#include <filesystem>
#include <string>
#include <vector>

namespace qcd::app {

/// Exit codes: 0 a result (a diverged run is a reported result), 2 bad input
/// or output path, 3 the command ran but has no usable result (a synthesis
/// or fit that cannot evaluate its start or ends at a non-finite cost), 1 an
/// internal error.
inline constexpr int kExitOk = 0;
inline constexpr int kExitInternal = 1;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitNoResult = 3;

/// `qcd simulate CASE.yaml --out DIR`: writes DIR/trajectory.csv and DIR/summary.json (SPEC §10);
/// closed-loop cases add the metrics table on stdout and, with `plots`, DIR/plots/*.svg.
/// `every` > 1 keeps every every-th control step (and the last) in trajectory.csv; the metrics use all.
int run_simulate(const std::string& case_path, const std::string& out_dir, bool plots = true, int every = 1,
                 int precision = 17);

/// `qcd reproduce [--out DIR] [--cases DIR] [--threads N]`: runs every seed
/// scenario of cases/paper and writes DIR/reproduction.json (SPEC §10),
/// DIR/report.md and DIR/index.html (nothing outside DIR).
int run_reproduce(const std::string& out_dir, const std::string& cases_dir, int threads, bool plots = true);
/// `qcd report --out DIR REPORT_DIR…` (issue 19): DIR/index.html linking each
/// report folder with its one-line verdict from the folder's result file.
/// The only command that writes an index of other commands' outputs.
int run_report(const std::vector<std::string>& report_dirs, const std::string& out_dir);

/// `qcd bound CASE.yaml --out DIR`: brackets d⁺ per channel (SPEC §8), writes
/// DIR/bounds.json (SPEC §10), DIR/bounds.md and DIR/index.html; Ctrl-C keeps what it has ("partial": true).
int run_bound(const std::string& case_path, const std::string& out_dir);

/// `qcd certify CASE.yaml --out DIR` (issue 8): paving, margins and falsification of SPEC §8;
/// writes DIR/certificate.json (SPEC §10), DIR/report.md, DIR/index.html; Ctrl-C keeps what it has ("partial").
int run_certify(const std::string& case_path, const std::string& out_dir);

/// `qcd falsify CASE.yaml --out DIR` (issue 16): SPEC §11's search for the smallest robustness of
/// each requirement; writes DIR/falsification.json, counterexamples/<name>/trajectory.csv,
/// DIR/report.md and DIR/index.html. Ctrl-C keeps the best so far ("partial").
int run_falsify(const std::string& case_path, const std::string& out_dir, bool plots = true);
/// `qcd montecarlo`: `runs` points of the case's falsification space
/// ("sobol" or "random"), threads > 0 overrides the case's.
int run_montecarlo(const std::string& case_path, const std::string& out_dir, long runs, const std::string& sampling,
                   int threads, bool plots = true);

/// `qcd design CASE.yaml --out DIR` (issue 17): SPEC §12's certified design loop; writes
/// DIR/gains.yaml, DIR/certificate.json, DIR/falsification.json, DIR/design.json, DIR/report.md
/// and DIR/index.html. Ctrl-C keeps the best certified gains so far, or none ("partial").
int run_design(const std::string& case_path, const std::string& out_dir);
/// `qcd export` (issue 22): the case's controller, or a controller file's (SPEC §14), as C flight code,
/// with test vectors. A check flight that diverges refuses the export (InputError, exit 2) unless
/// `allow_diverging`, and then the header's first line says so.
int run_export(const std::string& case_path, const std::string& target, bool single, double horizon,
               const std::string& out_dir, bool allow_diverging = false);

/// `qcd synthesize CASE.yaml --out DIR [--fit DATA.csv]` (issue 5): gain synthesis over the
/// case's scenarios, or (with DATA.csv) fitting gains and orders to a recorded response;
/// writes DIR/gains.yaml, DIR/report.md, DIR/index.html and DIR/synthesis.json (fit.json).
/// Ctrl-C stops after the current iteration keeping the best iterate ("partial").
int run_synthesize(const std::string& case_path, const std::string& out_dir, const std::string& fit_data);

/// `qcd fracop --order A --kind rl|caputo --method M --dt H [--tol T]` (SPEC §10):
/// CSV t,f on stdin (t = 0, H, 2H, …) → CSV t,value on stdout.
int run_fracop(double order, const std::string& kind, const std::string& method, double dt, double tol);

/// `qcd identify CASE.yaml --data LOG.csv --out DIR` (issue 6): parameter identification
/// from a flight log; writes DIR/identification.json (SPEC §10), DIR/report.md,
/// DIR/index.html, DIR/fit.csv and DIR/vehicle.yaml. Ctrl-C keeps the best iterate ("partial").
int run_identify(const std::string& case_path, const std::string& data_path, const std::vector<std::string>& validate,
                 const std::string& out_dir);

/// The version string printed by `qcd version`.
std::string version_text();

}  // namespace qcd::app
