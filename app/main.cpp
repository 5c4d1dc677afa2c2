// The `qcd` command: parses arguments and dispatches to app/ (no physics here).
#include <cstdlib>
#include <exception>
#include <fstream>
#include <functional>
#include <filesystem>
#include <iostream>
#include <set>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include <unistd.h>

#include "app/commands.hpp"
#include "app/errors.hpp"
#include "core/distributed.hpp"
#include "reports/gnuplot.hpp"

namespace {

// The job every MPI rank must agree on (core/distributed.hpp): the
// arguments, and the bytes of every file they name (a case that differs on
// another node is caught before its numbers are mixed in).
std::string job_fingerprint(int argc, char** argv) {
  std::string f;
  for (int i = 1; i < argc; ++i) {
    f += argv[i];
    f += '\0';
    std::error_code ec;
    if (std::filesystem::is_regular_file(argv[i], ec)) {
      std::ifstream in(argv[i], std::ios::binary);
      f += std::string(std::istreambuf_iterator<char>(in), {});
      f += '\0';
    }
  }
  return std::to_string(std::hash<std::string>{}(f)) + ":" + std::to_string(f.size());
}

int run(int argc, char** argv);

}  // namespace

// Under mpirun every rank runs the command (core/distributed.hpp); rank 0
// alone writes the output directory, the others write to a scratch
// directory removed at the end, and a rank other than 0 that fails ends the
// job at once (MPI_Abort names it) instead of leaving rank 0 waiting.
int main(int argc, char** argv) {
  qcd::distributed_start(&argc, &argv, job_fingerprint(argc, argv));
  const int status = run(argc, argv);
  if (qcd::distributed_rank() > 0 && status != 0) {
    qcd::distributed_print_error("failed with exit status " + std::to_string(status) + "; ending the job");
    qcd::distributed_abort(status);
  }
  qcd::distributed_stop();
  return status;
}

namespace {

// Where a rank other than 0 writes: a private directory, removed at exit.
std::string scratch_out() {
  static std::string dir;
  if (dir.empty()) {
    std::string templ = (std::filesystem::temp_directory_path() / "qcd-rank-XXXXXX").string();
    if (mkdtemp(templ.data()) == nullptr) throw std::runtime_error("cannot create a scratch directory in /tmp");
    dir = templ;
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    });
  }
  return dir;
}

// A command that reads a case file and writes an output directory: its
// positional `case` (must exist) and its required `--out`.
CLI::App* case_command(CLI::App& app, const std::string& name, const std::string& what, const std::string& case_help,
                       std::string* case_path, std::string* out) {
  CLI::App* c = app.add_subcommand(name, what);
  c->add_option("case", *case_path, case_help)->required()->check(CLI::ExistingFile);
  c->add_option("--out", *out, "output directory")->required();
  return c;
}

int run(int argc, char** argv) {
  using namespace qcd::app;
  CLI::App app{"qcd: design and certify robust quadcopter flight controllers"};
  app.require_subcommand(1);

  app.add_subcommand("version", "print the version and the libraries qcd was built with")
      ->callback([] { std::cout << version_text() << "\n"; });
  app.set_version_flag("--version", [] { return version_text(); }, "print the version and exit");

  std::string case_path, out_dir;
  auto* simulate = case_command(app, "simulate", "simulate a case: DIR/trajectory.csv, DIR/summary.json", "case file (YAML)",
                                &case_path, &out_dir);
  bool no_plots = false;
  simulate->add_flag("--no-plots", no_plots, "skip the gnuplot SVG plots of closed-loop runs");
  int sim_every = 1;
  simulate->add_option("--every", sim_every, "write every N-th control step to trajectory.csv (and the last); metrics use all")
      ->check(CLI::Range(1, 1000000));
  int sim_precision = 17;
  simulate->add_option("--precision", sim_precision,
                       "significant digits of trajectory.csv's numbers (17: every double exact; metrics unaffected)")
      ->check(CLI::Range(1, 17));

  std::string repro_out = "reports/out/reproduction", repro_cases;
  int repro_threads = 2;
  bool repro_no_plots = false;
  auto* reproduce = app.add_subcommand(
      "reproduce", "run every seed scenario (cases/paper): DIR/reproduction.json, DIR/report.md, DIR/index.html");
  reproduce->add_option("--out", repro_out, "output directory (default reports/out/reproduction)");
  reproduce->add_option("--cases", repro_cases, "folder of the seed's case files and tables (default cases/paper)");
  reproduce->add_option("--threads", repro_threads, "worker threads, one run per task")->check(CLI::Range(1, 64));
  reproduce->add_flag("--no-plots", repro_no_plots, "skip the comparison figures");

  std::string bound_case, bound_out;
  auto* bound = case_command(app, "bound", "bracket the worst-case lumped disturbance d+ per channel: DIR/bounds.json",
                             "case file (YAML) with a 'bound' section", &bound_case, &bound_out);

  std::string cert_case, cert_out;
  auto* certify = case_command(app, "certify",
                               "pave a parameter box with the stability inequalities of SPEC 8: DIR/certificate.json, DIR/index.html",
                               "case file (YAML) with 'controller', 'bound' and 'certify' sections", &cert_case, &cert_out);

  std::string fals_case, fals_out;
  bool fals_no_plots = false;
  auto* falsify = case_command(
      app, "falsify", "search the case's uncertainty for the worst robustness of its requirements (SPEC 11): DIR/falsification.json",
      "case file (YAML) with 'controller', 'requirements' and 'falsification'", &fals_case, &fals_out);
  falsify->add_flag("--no-plots", fals_no_plots, "skip the SVG figures");

  std::string design_case, design_out;
  auto* design = case_command(app, "design",
                              "the certified design loop of SPEC 12: gains certified over the box and falsification-clean: "
                              "DIR/design.json, DIR/gains.yaml",
                              "case file (YAML) with 'bound', 'certify', 'scenarios' and 'synthesis'", &design_case, &design_out);

  std::string synth_case, synth_out, synth_fit;
  auto* synthesize = case_command(
      app, "synthesize", "optimise controller gains (and fractional orders) over the case's scenarios: DIR/gains.yaml, DIR/report.md",
      "case file (YAML) with 'scenarios' and a 'synthesis' (or 'fit') section", &synth_case, &synth_out);
  synthesize->add_option("--fit", synth_fit, "fit gains and orders to this recorded response (CSV: t, states, x_ref, y_ref, z_ref)")
      ->check(CLI::ExistingFile);

  std::string ident_case, ident_data, ident_out;
  auto* identify = case_command(
      app, "identify", "identify vehicle parameters from a flight log: DIR/identification.json, DIR/report.md, DIR/vehicle.yaml",
      "case file (YAML) with an 'identification' section", &ident_case, &ident_out);
  std::vector<std::string> ident_validate;
  identify->add_option("--data", ident_data, "flight log (CSV); for a case that lists no identification.logs")
      ->check(CLI::ExistingFile);
  identify->add_option("--validate", ident_validate,
                       "held-out flight log (CSV) to predict with the fitted set, the reference and 'hold' (repeatable)")
      ->check(CLI::ExistingFile);

  std::string mc_case, mc_out, mc_sampling = "sobol";
  long mc_runs = 1000;
  int mc_threads = 0;
  bool mc_no_plots = false;
  auto* montecarlo = case_command(app, "montecarlo",
                                  "fly runs drawn from the case's falsification space: DIR/runs.csv, DIR/montecarlo.json "
                                  "(failure probabilities with Clopper-Pearson intervals), DIR/index.html",
                                  "case file (YAML) with 'controller', 'requirements' and 'falsification.space'", &mc_case, &mc_out);
  montecarlo->add_option("--runs", mc_runs, "number of runs (default 1000)")->check(CLI::Range(1L, 10000000L));
  montecarlo->add_option("--sampling", mc_sampling, "sobol (default) or random")->check(CLI::IsMember({"sobol", "random"}));
  montecarlo->add_option("--threads", mc_threads, "threads (default: the case's falsification.threads)")->check(CLI::Range(1, 64));
  montecarlo->add_flag("--no-plots", mc_no_plots, "skip the SVG figures");

  std::vector<std::string> report_dirs;
  std::string report_out;
  auto* report = app.add_subcommand(
      "report", "write DIR/index.html linking report folders written by other commands, each with its verdict");
  report->add_option("reports", report_dirs, "report folders (each with an index.html and its result file)")->required();
  report->add_option("--out", report_out, "output directory for index.html")->required();

  std::string export_case, export_out, export_target = "c";
  bool export_float = false, export_double = false;
  double export_horizon = 600.0;
  bool export_allow_diverging = false;
  auto* exporter = case_command(app, "export",
                                "the case's controller as allocation-free C99 flight code: DIR/qcd_controller.h/.c, "
                                "DIR/qcd_vectors.txt (test vectors), DIR/qcd_replay.c and DIR/qcd_crazyflie.c (docs/export.md)",
                                "closed-loop case file (YAML) whose controller is exported, or a controller file "
                                "(DIR/gains.yaml of synthesize or design: the whole law, SPEC 14)",
                                &export_case, &export_out);
  exporter->add_option("--target", export_target, "c (the only target)")->check(CLI::IsMember({"c"}));
  auto* as_float = exporter->add_flag("--float", export_float, "single precision (qcd_real = float)");
  exporter->add_flag("--double", export_double, "double precision (the default)")->excludes(as_float);
  exporter->add_flag("--allow-diverging", export_allow_diverging,
                     "export even when a check flight diverges (the header's first line then says so); without it "
                     "such an export is refused with exit 2");
  exporter->add_option("--horizon", export_horizon, "flight time (s) the SOE operators keep their tolerance over (default 600)")
      ->check(CLI::Range(1.0, 1e7));

  double frac_order = 0.0, frac_dt = 0.0, frac_tol = 1e-6;
  std::string frac_kind, frac_method;
  auto* fracop = app.add_subcommand(
      "fracop", "apply a fractional operator (SPEC 6) to CSV columns t,f on stdin; writes t,value on stdout");
  fracop->add_option("--order", frac_order, "order alpha (< 0: the integral of order -alpha)")->required();
  fracop->add_option("--kind", frac_kind, "rl or caputo")->required();
  fracop->add_option("--method", frac_method, "gl, gl_short, oustaloup, oustaloup_refined or soe")->required();
  fracop->add_option("--dt", frac_dt, "sample step H (s); t must be 0, H, 2H, ...")->required();
  fracop->add_option("--tol", frac_tol, "soe tolerance (default 1e-6)");

  // The exit status of every command (README "Exit status"), in each command's --help too.
  const std::string exit_status =
      "Exit status: 0 a result (files written; a diverged run, a failed certificate, a falsified requirement and a "
      "partial result after Ctrl-C are results), 2 bad input or output path (the message names the file, line and "
      "key; nothing written as a result), 3 no usable result (the command ran, but e.g. a synthesis or fit cannot "
      "evaluate its start), 1 internal error.";
  app.footer(exit_status);
  for (CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) sub->footer(exit_status);

  // A first word that is no option and no command names itself and the list
  // (CLI11 alone would say "A subcommand is required").
  if (argc > 1 && argv[1][0] != '-') {
    std::set<std::string> names;
    std::string list;
    for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
      names.insert(sub->get_name());
      list += (list.empty() ? "" : ", ") + sub->get_name();
    }
    if (!names.count(argv[1])) {
      std::cerr << "qcd: error: unknown command '" << argv[1] << "'; the commands are " << list
                << " (qcd --help)\n";
      return kExitBadInput;
    }
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitBadInput;
  }

  if (qcd::distributed_rank() > 0) {
    qcd::distributed_quiet();
    qcd::reports::set_figures_off(true);
    int k = 0;
    for (std::string* out : {&out_dir, &repro_out, &bound_out, &cert_out, &fals_out, &design_out, &synth_out,
                             &ident_out, &mc_out, &report_out, &export_out})
      *out = scratch_out() + "/out" + std::to_string(k++);
  }

  const auto say = [](const std::string& line) { qcd::distributed_print_error(line); };
  try {
    if (*fracop) return run_fracop(frac_order, frac_kind, frac_method, frac_dt, frac_tol);
    if (*simulate) return run_simulate(case_path, out_dir, !no_plots, sim_every, sim_precision);
    if (*reproduce) return run_reproduce(repro_out, repro_cases, repro_threads, !repro_no_plots);
    if (*bound) return run_bound(bound_case, bound_out);
    if (*certify) return run_certify(cert_case, cert_out);
    if (*falsify) return run_falsify(fals_case, fals_out, !fals_no_plots);
    if (*montecarlo) return run_montecarlo(mc_case, mc_out, mc_runs, mc_sampling, mc_threads, !mc_no_plots);
    if (*synthesize) return run_synthesize(synth_case, synth_out, synth_fit);
    if (*design) return run_design(design_case, design_out);
    if (*identify) return run_identify(ident_case, ident_data, ident_validate, ident_out);
    if (*report) return run_report(report_dirs, report_out);
    if (*exporter)
      return run_export(export_case, export_target, export_float, export_horizon, export_out, export_allow_diverging);
  } catch (const InputError& e) {
    say(std::string("qcd: error: ") + e.what());
    return kExitBadInput;
  } catch (const OutputError& e) {
    say(std::string("qcd: error: cannot write the output: ") + e.what());
    return kExitBadInput;
  } catch (const NoResultError& e) {
    say(std::string("qcd: no usable result: ") + e.what());
    return kExitNoResult;
  } catch (const std::filesystem::filesystem_error& e) {
    say("qcd: error: cannot write the output: " + e.path1().string() + ": " + e.code().message());
    return kExitBadInput;
  } catch (const qcd::RankFailure& e) {
    // Every rank has the message; rank 0 says it.
    if (qcd::distributed_rank() == 0) say(std::string("qcd: error: ") + e.what() + " (the job stopped; nothing was written as a result)");
    return 1;
  } catch (const std::exception& e) {
    say(std::string("qcd: internal error: ") + e.what());
    return 1;
  }
  return kExitOk;
}

}  // namespace
