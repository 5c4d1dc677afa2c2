// The `qcd` Python module's compiled part (issue 23): the library — case
// loading and validation, closed-loop runs, metrics, one seed scenario,
// bound, certify, falsify, montecarlo, synthesize, fit, design, identify,
// export, fracop — for
// notebooks. python/qcd/__init__.py wraps it (dictionary cases, result
// objects, KeyboardInterrupt). Every long call runs with the GIL released
// on a worker thread while the calling thread checks Python's signals; a
// KeyboardInterrupt sets the library's interrupt flag, the call ends as the
// CLI's Ctrl-C does (keeping what it has, marked partial) and the wrapper
// raises qcd.Interrupted carrying that partial result.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "app/bound_case.hpp"
#include "app/case_file.hpp"
#include "app/certificate_json.hpp"
#include "app/certify_case.hpp"
#include "app/closed_loop_case.hpp"
#include "app/commands.hpp"
#include "app/design_case.hpp"
#include "app/errors.hpp"
#include "app/falsification_json.hpp"
#include "app/falsify_case.hpp"
#include "app/fit_json.hpp"
#include "app/fracop.hpp"
#include "app/controller_file.hpp"
#include "app/identify_case.hpp"
#include "app/montecarlo_json.hpp"
#include "app/reproduce_scenario.hpp"
#include "app/requirements_case.hpp"
#include "app/synthesize_case.hpp"
#include "app/yaml_reader.hpp"
#include "core/metrics.hpp"
#include "core/open_loop.hpp"
#include "core/simulate.hpp"
#include "design/fit.hpp"
#include "design/synthesize.hpp"
#include "loop/design_loop.hpp"
#include "verify/bound.hpp"
#include "verify/certification.hpp"
#include "verify/falsify.hpp"
#include "verify/montecarlo.hpp"

namespace py = pybind11;
using nlohmann::json;

namespace {

using namespace qcd;

py::object to_python(const json& j) {
  switch (j.type()) {
    case json::value_t::null: return py::none();
    case json::value_t::boolean: return py::bool_(j.get<bool>());
    case json::value_t::number_integer: return py::int_(j.get<long long>());
    case json::value_t::number_unsigned: return py::int_(j.get<unsigned long long>());
    case json::value_t::number_float: return py::float_(j.get<double>());
    case json::value_t::string: return py::str(j.get<std::string>());
    case json::value_t::array: {
      py::list l;
      for (const auto& e : j) l.append(to_python(e));
      return l;
    }
    case json::value_t::object: {
      py::dict d;
      for (auto it = j.begin(); it != j.end(); ++it) d[py::str(it.key())] = to_python(it.value());
      return d;
    }
    default: return py::none();
  }
}


// ---------------------------------------------------------------------------
// Running library work interruptibly.

/// Never two Ipopt solves at once in one process (Ipopt 3.11's MUMPS is not
/// thread-safe): bound, certify, design and falsify take this lock.
std::mutex g_solver_mutex;

/// Runs work(&stop) on a worker thread with the GIL released; the calling
/// thread checks Python's signals every 20 ms and sets `stop` on a
/// KeyboardInterrupt. Returns whether it was interrupted; rethrows the
/// work's exception, and any other exception a signal handler raised.
template <class Work>
bool interruptible(Work&& work) {
  std::atomic<bool> stop{false};
  std::exception_ptr error;
  bool interrupted = false;
  bool python_error = false;
  {
    std::mutex m;
    std::condition_variable cv;
    bool done = false;
    py::gil_scoped_release release;
    std::thread worker([&] {
      try {
        work(&stop);
      } catch (...) {
        error = std::current_exception();
      }
      const std::lock_guard<std::mutex> lock(m);
      done = true;
      cv.notify_one();
    });
    std::unique_lock<std::mutex> lock(m);
    while (!done) {
      cv.wait_for(lock, std::chrono::milliseconds(20));
      if (done) break;
      lock.unlock();
      {
        py::gil_scoped_acquire acquire;
        if (!python_error && PyErr_CheckSignals() != 0) {
          if (PyErr_ExceptionMatches(PyExc_KeyboardInterrupt)) {
            PyErr_Clear();
            interrupted = true;
          } else {
            python_error = true;  // left set: raised after the work has stopped
          }
          stop = true;
        }
      }
      lock.lock();
    }
    lock.unlock();
    worker.join();
  }
  if (python_error) throw py::error_already_set();
  if (error) std::rethrow_exception(error);
  return interrupted;
}

/// What the wrapper gets back from every long call: the result document (a
/// Python dict), a one-paragraph text for the repr, and whether a
/// KeyboardInterrupt stopped it.
py::object gains_dict(const std::array<ChannelGains<double>, kChannelCount>& gains);

/// With `gains`, the document's "gains" is their mapping (gains_dict).
py::tuple outcome(const json& doc, const std::string& text, bool interrupted,
                  const std::array<ChannelGains<double>, kChannelCount>* gains = nullptr) {
  py::object d = to_python(doc);
  if (gains) d["gains"] = gains_dict(*gains);
  return py::make_tuple(d, text, interrupted);
}

// ---------------------------------------------------------------------------
// Cases

/// A loaded case. A case given as text (a dictionary) is registered in
/// memory under `path` for as long as the object lives, so that every
/// command's loader reads it as it reads a file.
class PyCase {
 public:
  PyCase(std::string path, bool in_memory, std::string text)
      : path_(std::move(path)), in_memory_(in_memory), text_(std::move(text)) {
    if (in_memory_) app::register_case_text(path_, text_);
    try {
      // Each kind of case file validated by its own loader, as the CLI's
      // commands do: an identification case has no run to simulate.
      if (app::YamlReader::open(path_).has("identification")) {
        const app::IdentifyCase ic = app::load_identify_case(path_);
        name_ = ic.name;
        description_ = ic.description;
      } else {
        case_ = app::load_case(path_);
        name_ = case_->name;
        description_ = case_->description;
      }
    } catch (...) {
      if (in_memory_) app::unregister_case_text(path_);
      throw;
    }
  }
  ~PyCase() {
    if (in_memory_) app::unregister_case_text(path_);
  }
  PyCase(const PyCase&) = delete;
  PyCase& operator=(const PyCase&) = delete;

  /// The simulation case; an identification case has none.
  const app::Case& c() const {
    if (!case_)
      throw app::InputError(path_ + ": an identification case (it has no run to simulate): use qcd.identify");
    return *case_;
  }
  bool is_identification() const { return !case_; }
  const std::string& name() const { return name_; }
  const std::string& description() const { return description_; }
  const std::string& path() const { return path_; }
  const std::string& text() const { return text_; }
  bool in_memory() const { return in_memory_; }

 private:
  std::string path_;
  bool in_memory_;
  std::string text_;
  std::optional<app::Case> case_;
  std::string name_, description_;
};

/// A YAML node as Python values: mappings → dict, sequences → list, plain
/// scalars typed as YAML 1.2's core schema reads them (null, bool, int,
/// float), quoted ones str.
py::object yaml_to_python(const YAML::Node& n) {
  if (!n || n.IsNull()) return py::none();
  if (n.IsMap()) {
    py::dict d;
    for (const auto& kv : n) d[py::str(kv.first.Scalar())] = yaml_to_python(kv.second);
    return d;
  }
  if (n.IsSequence()) {
    py::list l;
    for (const auto& e : n) l.append(yaml_to_python(e));
    return l;
  }
  const std::string& v = n.Scalar();
  if (n.Tag() == "!") return py::str(v);  // quoted
  if (v == "~" || v == "null" || v == "Null" || v == "NULL") return py::none();
  if (v == "true" || v == "True" || v == "TRUE") return py::bool_(true);
  if (v == "false" || v == "False" || v == "FALSE") return py::bool_(false);
  try {
    std::size_t used = 0;
    const long long i = std::stoll(v, &used, 10);
    if (used == v.size()) return py::int_(i);
  } catch (const std::exception&) {
  }
  try {
    std::size_t used = 0;
    const double x = std::stod(v, &used);
    if (used == v.size()) return py::float_(x);
  } catch (const std::exception&) {
  }
  return py::str(v);
}

/// The gains as the `gains:` mapping of a controller file holds (app/controller_file.hpp's format,
/// read back: the same doubles, the same keys).
py::object gains_dict(const std::array<ChannelGains<double>, kChannelCount>& gains) {
  return yaml_to_python(YAML::Load("gains:\n" + app::gains_mapping_yaml(gains, "  "))["gains"]);
}

std::atomic<long> g_dict_cases{0};

std::shared_ptr<PyCase> case_from_path(const std::string& path) {
  return std::make_shared<PyCase>(path, false, std::string());
}

std::shared_ptr<PyCase> case_from_text(const std::string& text, const std::string& base_dir) {
  const long n = ++g_dict_cases;
  const std::string name = (std::filesystem::path(base_dir) / ("<dict " + std::to_string(n) + ">")).string();
  return std::make_shared<PyCase>(name, true, text);
}

std::string case_repr(const PyCase& pc) {
  const std::string from = pc.in_memory() ? "a dictionary" : "'" + pc.path() + "'";
  if (pc.is_identification()) return "qcd.Case('" + pc.name() + "', identification, from " + from + ")";
  const app::Case& c = pc.c();
  std::string sections;
  for (const auto& k : app::kSectionKeys)
    if (c.has_section(k)) sections += (sections.empty() ? "" : ", ") + k;
  char buf[256];
  std::snprintf(buf, sizeof buf, "%g s at dt_ctrl %g s", c.sim.duration, c.sim.dt_ctrl);
  return "qcd.Case('" + c.name + "', controller " + c.controller + ", " + buf + ", sections [" + sections + "], from " +
         from + ")";
}

// ---------------------------------------------------------------------------
// Runs

/// A closed-loop or open-loop run: its trajectory.csv columns as one
/// row-major float64 array the numpy views share, and summary.json's document.
struct PyRun {
  std::vector<std::string> columns;
  std::vector<double> data;  ///< rows × columns, row-major
  std::size_t rows = 0;
  json summary;
  std::string text;
};

py::tuple simulate_case(const std::shared_ptr<PyCase>& pc) {
  auto run = std::make_shared<PyRun>();
  app::Case c = pc->c();
  const app::CaseRequirements requirements = app::read_requirements(c);
  const bool interrupted = interruptible([&](std::atomic<bool>* stop) {
    c.sim.interrupt = stop;
    if (!c.closed_loop) {
      run->columns = app::open_loop_columns();
      OpenLoopInputs<double> inputs(c.inputs.times, c.inputs.inputs);
      NoDisturbance<double> none;
      const SimResult r = qcd::simulate(c.vehicle, c.sim, c.initial_state, inputs, none, [&](const StepView<double>& s) {
        run->data.push_back(s.t);
        for (int i = 0; i < 12; ++i) run->data.push_back(s.state(i));
        for (int i = 0; i < 4; ++i) run->data.push_back(s.rotors.inputs(i));
        for (int i = 0; i < 4; ++i) run->data.push_back(s.rotors.speeds(i));
      });
      run->summary = app::summary_json(r, json::object());
      if (r.interrupted) run->summary["partial"] = true;
      run->text = r.status == SimStatus::ok ? "ok, " + std::to_string(r.steps) + " steps" : "diverged: " + r.reason;
    } else {
      run->columns = app::closed_loop_columns();
      const app::ClosedLoopOutcome o = app::run_closed_loop_case(c);
      for (const auto& row : app::closed_loop_rows(o.record)) run->data.insert(run->data.end(), row.begin(), row.end());
      const bool ok = o.result.status == SimStatus::ok && !o.result.interrupted;
      run->summary = app::summary_json(
          o.result, app::metrics_json(ok ? o.metrics : std::array<ChannelMetrics, kChannelCount>{}));
      run->summary["controller"] = std::string(to_string(c.closed_loop->controller.type));
      if (!requirements.list.empty() && !o.result.interrupted)
        run->summary["requirements"] = app::requirements_json(
            requirements.list, app::requirement_table(o.record, app::closed_loop_rows(o.record), requirements.envelope),
            o.result);
      run->summary["warnings"] = c.closed_loop->warnings;
      if (o.result.interrupted) run->summary["partial"] = true;
      run->text = o.result.interrupted ? "PARTIAL (interrupted), no metrics"
                  : ok                  ? "ok, " + std::to_string(o.result.steps) + " steps\n" + app::metrics_table(o.metrics)
                                        : "diverged at t = " + std::to_string(o.result.diverged_at) + " s (" +
                                              o.result.reason + "), no metrics";
    }
    run->summary["plant"] = app::plant_description(c.vehicle);
  });
  run->rows = run->columns.empty() ? 0 : run->data.size() / run->columns.size();
  run->summary["trajectory_rows"] = run->rows;
  return py::make_tuple(run, interrupted);
}

py::array run_array(const std::shared_ptr<PyRun>& run) {
  // A view of the run's own buffer: writable, kept alive by the array.
  const py::ssize_t n = py::ssize_t(run->rows), m = py::ssize_t(run->columns.size());
  return py::array_t<double>({n, m}, {m * py::ssize_t(sizeof(double)), py::ssize_t(sizeof(double))},
                             run->data.data(), py::cast(run));
}

// ---------------------------------------------------------------------------
// Metrics of arrays

std::vector<double> vector_of(const py::object& o, const char* name, bool allow_none = false,
                              const std::string& who = "qcd.metrics") {
  if (o.is_none()) {
    if (allow_none) return {};
    throw app::InputError(who + ": argument '" + name + "': expected a 1-D array of numbers, found None");
  }
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(o);
  if (!a || a.ndim() != 1)
    throw app::InputError(who + ": argument '" + name + "': expected a 1-D array of numbers");
  return std::vector<double>(a.data(), a.data() + a.size());
}

py::dict metrics(const py::object& t, const py::object& reference, const py::object& output, const py::object& input,
                 const std::string& kind, double settle_band, double steady_window, double residual_window,
                 double regulation_scale) {
  MetricOptions o;
  o.settle_band = settle_band;
  o.steady_window = steady_window;
  o.residual_window = residual_window;
  o.regulation_scale = regulation_scale;
  if (kind == "automatic") o.kind = ReferenceKind::automatic;
  else if (kind == "step") o.kind = ReferenceKind::step;
  else if (kind == "regulation") o.kind = ReferenceKind::regulation;
  else if (kind == "tracking") o.kind = ReferenceKind::tracking;
  else throw app::InputError("qcd.metrics: argument 'kind': expected automatic, step, regulation or tracking, found '" + kind + "'");
  ChannelMetrics m;
  try {
    m = channel_metrics(vector_of(t, "t"), vector_of(reference, "reference"), vector_of(output, "output"),
                        vector_of(input, "input", true), o);
  } catch (const std::invalid_argument& e) {
    throw app::InputError(std::string("qcd.metrics: ") + e.what());
  }
  const auto opt = [](const std::optional<double>& v) { return v ? py::object(py::float_(*v)) : py::object(py::none()); };
  py::dict d;
  d["kind"] = m.kind == ReferenceKind::step ? "step" : m.kind == ReferenceKind::regulation ? "regulation" : "tracking";
  d["rise_time"] = opt(m.rise_time);
  d["overshoot"] = opt(m.overshoot);
  d["settling_time"] = opt(m.settling_time);
  d["steady_state_error"] = opt(m.steady_state_error);
  d["rmse"] = opt(m.rmse);
  d["control_effort"] = opt(m.control_effort);
  d["chattering"] = opt(m.chattering);
  d["residual_oscillation"] = opt(m.residual_oscillation);
  return d;
}

// ---------------------------------------------------------------------------
// Analyses

py::tuple reproduce(const std::string& case_path) {
  json doc;
  app::ClosedLoopOutcome run;
  const bool interrupted =
      interruptible([&](std::atomic<bool>* stop) { doc = app::reproduce_scenario(case_path, &run, stop); });
  std::string text = doc["controller"].get<std::string>() + " " + doc["scenario"].get<std::string>() + " " +
                     doc["condition"].get<std::string>() + ": " + doc["status"].get<std::string>() + ", " +
                     std::to_string(doc["cells"].size()) + " cells of the seed's tables";
  return outcome(doc, text, interrupted);
}

py::tuple bound(const std::shared_ptr<PyCase>& pc, bool progress) {
  app::BoundCase c = app::bound_case_of(pc->c());
  verify::BoundSummary s;
  if (progress)
    c.options.progress = [](const verify::BoundProgress& p) {
      std::fprintf(stderr, "qcd.bound: %s [%.9g, %.9g], %ld boxes, %.1f s\n",
                   std::string(kChannelNames[std::size_t(p.channel)]).c_str(), p.lower, p.upper, p.boxes, p.seconds);
    };
  const bool interrupted = interruptible([&](std::atomic<bool>* stop) {
    const std::lock_guard<std::mutex> solver(g_solver_mutex);
    c.options.interrupt = stop;
    s = verify::worst_case_bound(c.problem, c.options);
  });
  if (s.channels.empty() && !s.interrupted) throw app::InputError(pc->path() + ": bound: " + s.message);
  return outcome(app::bounds_json(s, c.options.physical_only), s.brief_report(), interrupted);
}

/// Progress lines of the library's loops (certification, design) on stderr.
void log_line(const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); }

void certify_progress(const verify::CertifyProgress& p) {
  std::fprintf(stderr, "qcd.certify: %ld boxes; holds %.1f %%, violated %.1f %%, undecided %.1f %% of P, %.1f s\n",
               p.boxes, 100.0 * p.holds, 100.0 * p.violated, 100.0 * p.undecided, p.seconds);
}

py::tuple certify(const std::shared_ptr<PyCase>& pc, bool progress) {
  const app::CertifyCase cc = app::load_certify_case(pc->path());
  verify::CertificationOptions co = app::certification_options(cc);
  if (progress) {
    co.paving.progress = certify_progress;
    co.log = log_line;
  }
  verify::CertificationSummary sum;
  const bool interrupted = interruptible([&](std::atomic<bool>* stop) {
    const std::lock_guard<std::mutex> solver(g_solver_mutex);
    co.interrupt = stop;
    co.paving.interrupt = stop;
    sum = verify::run_certification(co);
  });
  if (sum.certificate.boxes.empty()) throw app::InputError(pc->path() + ": certify: " + sum.message);
  return outcome(app::certificate_json(sum, co, pc->path()), sum.brief_report(), interrupted);
}

py::tuple falsify(const std::shared_ptr<PyCase>& pc, bool progress) {
  const app::FalsifyCase fc = app::load_falsify_case(pc->path());
  verify::FalsifyOptions o = fc.options;
  if (progress)
    o.progress = [](const verify::FalsifyProgress& p) {
      std::fprintf(stderr, "qcd.falsify: %s, %ld simulations, lowest robustness %.6g, %.1f s\n", p.stage.c_str(),
                   p.simulations, p.best, p.seconds);
    };
  verify::FalsifySummary sum;
  const bool interrupted = interruptible([&](std::atomic<bool>* stop) {
    const std::lock_guard<std::mutex> solver(g_solver_mutex);
    o.interrupt = stop;
    sum = verify::falsify(o);
  });
  if (!sum.is_valid()) throw app::InputError(pc->path() + ": falsification: " + sum.message);
  // falsification.json's fields without the counterexample files the CLI
  // writes ("trajectory" null): each counterexample's point flies it again.
  json reqs = json::object();
  for (std::size_t r = 0; r < sum.requirements.size(); ++r)
    reqs[sum.requirements[r].name] = app::requirement_entry(sum, o, r, "");
  const json doc = app::falsification_document(sum, o, pc->path(), reqs);
  return outcome(doc, sum.brief_report(), interrupted);
}

py::tuple synthesize(const std::shared_ptr<PyCase>& pc, bool progress) {
  design::SynthesisOptions o = app::read_synthesis(pc->c());
  design::SynthesisSummary s;
  const bool interrupted = interruptible([&](std::atomic<bool>* stop) {
    o.interrupt = stop;
    o.progress = progress;
    s = design::synthesize(o);
  });
  if (s.status() == Termination::invalid_options) throw app::InputError(pc->path() + ": synthesis: " + s.termination);
  if (const std::string why = app::synthesis_no_result(s); !why.empty())  // the CLI's exit status 3
    throw app::NoResultError(pc->path() + ": synthesis: no usable result: " + why);
  json values = json::object();
  for (std::size_t i = 0; i < s.names.size(); ++i)
    values[s.names[i]] = {{"initial", s.initial_values[i]}, {"final", s.final_values[i]}};
  // Costs Ceres never evaluated (interrupted before the first iteration) are null, not numbers.
  const json doc = {{"initial_cost", s.usable ? json(s.initial_cost) : json(nullptr)},
                    {"final_cost", s.usable ? json(s.final_cost) : json(nullptr)},
                    {"iterations", s.iterations.size()},
                    {"parameters", values},
                    {"gains_yaml", app::controller_file_yaml(  // the whole law, as `qcd synthesize` writes it
                                       app::synthesized_controller_file(s.final, pc->c()),
                                       "qcd.synthesize " + pc->c().name + (s.partial ? " PARTIAL (interrupted)" : ""))},
                    {"usable", s.usable},
                    {"termination", s.termination},
                    {"partial", s.partial},
                    {"jet_size", s.jet_size},
                    {"seconds", s.seconds}};
  char text[300];
  if (s.usable)
    std::snprintf(text, sizeof text, "%zu free parameters, cost %.6g -> %.6g in %zu iterations (%s)", s.names.size(),
                  s.initial_cost, s.final_cost, s.iterations.size(), s.partial ? "PARTIAL: interrupted" : "completed");
  else
    std::snprintf(text, sizeof text, "%zu free parameters, no usable iterate (%s): the gains are the starting ones",
                  s.names.size(), s.termination.c_str());
  return outcome(doc, text, interrupted, &s.final.gains);
}

py::tuple design_loop(const std::shared_ptr<PyCase>& pc, bool progress) {
  const app::DesignCase dc = app::load_design_case(pc->path());
  loop::DesignLoopOptions o = dc.options;
  if (progress) {
    o.log = log_line;
    o.synthesis.progress = true;
  }
  loop::DesignLoopSummary sum;
  const bool interrupted = interruptible([&](std::atomic<bool>* stop) {
    const std::lock_guard<std::mutex> solver(g_solver_mutex);
    o.interrupt = stop;
    sum = loop::design_loop(o);
  });
  if (!sum.is_valid()) throw app::InputError(pc->path() + ": design: " + sum.message);
  json doc = app::design_json(sum, o, pc->path());
  // The files `qcd design` writes are here as values: the gains (where
  // design.json names gains.yaml) and the final round's certificate.
  const bool has_gains = !doc["gains"].is_null();
  if (!doc["certificate"].is_null())
    doc["certificate"] = app::certificate_json(sum.certification, sum.certification_options, pc->path());
  doc.erase("falsification");
  return outcome(doc, sum.brief_report(), interrupted, has_gains ? &sum.final.gains : nullptr);
}

/// A flight log from numpy columns under the case's column names: the same
/// checks as a CSV's (a missing column names the columns given).
design::FlightLog log_of_arrays(const py::dict& arrays, const app::LogColumns& columns) {
  app::CsvTable table;
  table.path = "data (arrays)";
  std::vector<std::vector<double>> cols;
  std::size_t n = 0;
  for (const auto& item : arrays) {
    const std::string name = py::str(item.first);
    const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(item.second);
    if (!a || a.ndim() != 1)
      throw app::InputError("data (arrays): column '" + name + "': expected a 1-D array of numbers");
    if (!cols.empty() && std::size_t(a.size()) != n)
      throw app::InputError("data (arrays): column '" + name + "': expected " + std::to_string(n) + " values like the "
                            "first column, found " + std::to_string(a.size()));
    n = std::size_t(a.size());
    for (py::ssize_t i = 0; i < a.size(); ++i)
      if (!std::isfinite(a.data()[i]))
        throw app::InputError("data (arrays): column '" + name + "', row " + std::to_string(i + 1) +
                              ": expected a finite number, found " + std::to_string(a.data()[i]));
    table.columns.push_back(name);
    cols.emplace_back(a.data(), a.data() + a.size());
  }
  for (const auto& need : app::log_column_names(columns)) (void)table.column_index(need);
  table.rows.assign(n, std::vector<double>(cols.size()));
  for (std::size_t j = 0; j < cols.size(); ++j)
    for (std::size_t i = 0; i < n; ++i) table.rows[i][j] = cols[j][i];
  return app::flight_log_of(table, columns);
}

py::tuple identify(const std::shared_ptr<PyCase>& pc, const py::object& data, const std::vector<std::string>& validate,
                   bool progress) {
  const app::IdentifyCase c = app::load_identify_case(pc->path());
  if (!c.logs.empty() && !data.is_none())
    throw app::InputError("qcd.identify: data: the case " + pc->path() +
                          " lists its logs under identification.logs; give the logs there or data, not both");
  if (c.logs.empty() && data.is_none())
    throw app::InputError("qcd.identify: data is required (a CSV path or a dict of arrays): the case " + pc->path() +
                          " lists no logs (identification.logs)");
  std::string file;
  std::optional<design::FlightLog> arrays;
  if (!data.is_none()) {
    file = py::isinstance<py::dict>(data) ? std::string("data (arrays)") : std::string(py::str(data));
    if (py::isinstance<py::dict>(data)) arrays = log_of_arrays(data.cast<py::dict>(), c.columns);
  }
  const app::IdentifyLogs logs = app::read_identify_logs(c, file, arrays ? &*arrays : nullptr, validate,
                                                         "qcd.identify: data", "qcd.identify: validate");
  design::IdentificationSummary s;
  std::vector<design::ValidationResult> results;
  const bool interrupted = interruptible([&](std::atomic<bool>* stop) {
    design::IdentificationOptions opt = c.options;
    opt.interrupt = stop;
    opt.progress = progress;
    s = app::identify_logs(c, logs, opt);
    if (s.ok) results = app::validate_fit(c, s, logs.validation, logs.read);
  });
  if (!s.ok) throw app::InputError(pc->path() + ": identification did not run: " + s.message);
  app::add_case_warnings(c, &s);
  std::string text = s.brief_report();
  for (const auto& w : s.warnings) text += "WARNING: " + w + "\n";
  for (const auto& r : results) text += "validation " + r.brief() + "\n";
  return outcome(app::identification_json(c, s, logs.files, results), text, interrupted);
}

/// `source`: a case's path (a registered dictionary case's name too) or a controller file's (SPEC §14).
py::list export_c(const std::string& source, const std::string& out, const std::string& target,
                  const std::string& precision, double horizon, bool allow_diverging) {
  if (precision != "double" && precision != "float")
    throw app::InputError("qcd.export: precision: expected 'double' or 'float', found '" + precision + "'");
  {
    // Not interruptible (two runs, seconds): the GIL is released all the same.
    py::gil_scoped_release release;
    app::run_export(source, target, precision == "float", horizon, out, allow_diverging);
  }
  py::list files;
  for (const char* f : {"qcd_controller.h", "qcd_controller.c", "qcd_vectors.txt", "qcd_replay.c", "qcd_crazyflie.c"})
    if (std::filesystem::exists(std::filesystem::path(out) / f)) files.append((std::filesystem::path(out) / f).string());
  return files;
}

/// `qcd montecarlo`: the same campaign (app/montecarlo_json.hpp) and
/// montecarlo.json's document; no runs.csv or report.
py::tuple montecarlo(const std::shared_ptr<PyCase>& pc, long runs, const std::string& sampling, int threads,
                     bool progress) {
  if (sampling != "sobol" && sampling != "random")
    throw app::InputError("qcd.montecarlo: sampling: expected 'sobol' or 'random', found '" + sampling + "'");
  if (runs < 1) throw app::InputError("qcd.montecarlo: runs: expected at least 1, found " + std::to_string(runs));
  if (threads < 0 || threads > 64)
    throw app::InputError("qcd.montecarlo: threads: expected 1 to 64 (0: the case's), found " + std::to_string(threads));
  const app::FalsifyCase fc = app::load_falsify_case(pc->path());
  verify::MonteCarloOptions o = app::montecarlo_options(fc, pc->path(), runs, sampling, threads);
  if (progress) {
    auto last = std::make_shared<std::chrono::steady_clock::time_point>(std::chrono::steady_clock::now());
    o.progress = [last](long done, long total) {
      const auto now = std::chrono::steady_clock::now();
      if (done != total && std::chrono::duration<double>(now - *last).count() < 2.0) return;
      *last = now;
      std::fprintf(stderr, "qcd.montecarlo: %ld/%ld runs\n", done, total);
    };
  }
  verify::MonteCarloSummary sum;
  const bool interrupted = interruptible([&](std::atomic<bool>* stop) {
    o.base.interrupt = stop;
    sum = verify::monte_carlo(o);
  });
  if (!sum.is_valid()) throw app::InputError(pc->path() + ": " + sum.message);
  const app::MonteCarloTables t = app::montecarlo_tables(pc->path(), sampling, o, sum);
  return outcome(t.document, "Verdict" + std::string(sum.partial() ? " (PARTIAL: interrupted)" : "") + ": " + t.verdict +
                                 "; " + std::to_string(sum.flown) + " runs flown",
                 interrupted);
}

/// `qcd synthesize CASE --fit DATA.csv`: gains and orders fitted to a
/// recorded response (design/fit.hpp), fit.json's document and the gains.
py::tuple fit(const std::shared_ptr<PyCase>& pc, const std::string& data, bool progress) {
  design::FitOptions o = app::read_fit(pc->c(), data);
  design::FitSummary s;
  const bool interrupted = interruptible([&](std::atomic<bool>* stop) {
    o.interrupt = stop;
    o.progress = progress;
    s = design::fit(o);
  });
  if (s.status() == Termination::invalid_options) throw app::InputError(pc->path() + ": fit: " + s.termination);
  if (const std::string why = app::fit_no_result(s); !why.empty())  // the CLI's exit status 3
    throw app::NoResultError(pc->path() + ": fit: no usable result: " + why);
  char text[300];
  std::snprintf(text, sizeof text, "%zu gains and orders fitted, rms whitened residual %.4g sigma, cost %.6g -> %.6g (%s)",
                s.names.size(), s.rms_residual, s.initial_cost, s.final_cost, s.termination.c_str());
  return outcome(app::fit_json(s), text, interrupted, &s.final.gains);
}

/// `qcd fracop`: the operator's value at each sample of f (copied).
py::array_t<double> fracop(const py::object& f, double order, const std::string& kind, const std::string& method,
                           double dt, double tol) {
  const std::vector<double> in = vector_of(f, "f", false, "qcd.fracop");
  const std::vector<double> out = app::apply_fracop(in, order, kind, method, dt, tol, "qcd.fracop: ");
  py::array_t<double> a(py::ssize_t(out.size()));
  std::copy(out.begin(), out.end(), a.mutable_data());
  return a;
}

}  // namespace

PYBIND11_MODULE(_qcd, m) {
  m.doc() =
      "qcd's library for Python, compiled (pybind11). Use it through the qcd package (python/qcd/__init__.py), "
      "which wraps these calls into qcd.Result and qcd.Run objects.";
  m.attr("__version__") = QCD_VERSION;
  static py::exception<app::InputError> input_error(m, "InputError", PyExc_ValueError);
  static py::exception<app::OutputError> output_error(m, "OutputError", PyExc_OSError);
  input_error.attr("__doc__") =
      "Bad input (a case, a data file, an argument): the message names the file, line and key, what was expected and "
      "what was found (the CLI's exit status 2).";
  output_error.attr("__doc__") = "An output that cannot be written: the message names the path (the CLI's exit status 2).";
  static py::exception<app::NoResultError> no_result_error(m, "NoResultError", PyExc_RuntimeError);
  no_result_error.attr("__doc__") =
      "The call ran but has no usable result, e.g. a synthesis or fit whose starting gains cannot be evaluated: the "
      "message says why (the CLI's exit status 3).";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const app::InputError& e) {
      PyErr_SetString(input_error.ptr(), e.what());
    } catch (const app::OutputError& e) {
      PyErr_SetString(output_error.ptr(), e.what());
    } catch (const app::NoResultError& e) {
      PyErr_SetString(no_result_error.ptr(), e.what());
    }
  });

  py::class_<PyCase, std::shared_ptr<PyCase>>(m, "Case",
                                             "A loaded and validated case (qcd.load_case): a YAML file's or a dict's. "
                                             "Every analysis takes one.")
      .def_property_readonly("name", &PyCase::name, "the case's name (default: the file's stem)")
      .def_property_readonly("description", &PyCase::description, "the case's description, or ''")
      .def_property_readonly("is_identification", &PyCase::is_identification,
                             "True for an identification case (qcd.identify; it has no run to simulate)")
      .def_property_readonly("path", &PyCase::path, "the file's path, or '<dict N>' under base_dir for a dict")
      .def_property_readonly("text", &PyCase::text, "a dict case's YAML text (what its messages' lines refer to)")
      .def_property_readonly("from_dict", &PyCase::in_memory, "True when the case was given as a dict")
      .def_property_readonly("controller", [](const PyCase& c) { return c.c().controller; },
                             "the controller's type, or 'open_loop'")
      .def_property_readonly("duration", [](const PyCase& c) { return c.c().sim.duration; }, "the run's duration (s)")
      .def_property_readonly("dt_ctrl", [](const PyCase& c) { return c.c().sim.dt_ctrl; }, "the controller period (s)")
      .def_property_readonly("sections",
                             [](const PyCase& pc) {
                               std::vector<std::string> s;
                               if (pc.is_identification()) return std::vector<std::string>{"identification"};
                               for (const auto& k : app::kSectionKeys)
                                 if (pc.c().has_section(k)) s.push_back(k);
                               return s;
                             },
                             "the optional sections the case has (bound, certify, requirements, …)")
      .def_property_readonly("warnings",
                             [](const PyCase& c) {
                               return !c.is_identification() && c.c().closed_loop ? c.c().closed_loop->warnings
                                                                                  : std::vector<std::string>{};
                             },
                             "the case loader's warnings (a closed-loop case's)")
      .def(
          "to_dict", [](const PyCase& pc) { return yaml_to_python(app::YamlReader::open(pc.path()).yaml()); },
          "the case's keys as Python values (edit and give back to qcd.load_case)")
      .def("__repr__", &case_repr, "name, controller, duration, sections and source");

  py::class_<PyRun, std::shared_ptr<PyRun>>(m, "RunData", "A run's rows and summary (wrapped by qcd.Run)")
      .def_property_readonly("columns", [](const PyRun& r) { return r.columns; }, "trajectory.csv's column names")
      .def_property_readonly("array", &run_array, "rows x columns float64, a writable view of the run's buffer")
      .def_property_readonly("summary", [](const PyRun& r) { return to_python(r.summary); }, "summary.json's document")
      .def_property_readonly("text", [](const PyRun& r) { return r.text; }, "a one-paragraph account of the run");

  m.def("case_from_path", &case_from_path, py::arg("path"), "Loads and validates a case file (qcd.load_case of a path).");
  m.def("case_from_text", &case_from_text, py::arg("text"), py::arg("base_dir"),
        "Loads and validates a case's YAML text, registered as '<dict N>' under base_dir (qcd.load_case of a dict).");
  m.def("simulate", &simulate_case, py::arg("case"),
        "Runs a case as `qcd simulate`: (RunData, interrupted).");
  m.def("metrics", &metrics, py::arg("t"), py::arg("reference"), py::arg("output"), py::arg("input"),
        py::arg("kind"), py::arg("settle_band"), py::arg("steady_window"), py::arg("residual_window"),
        py::arg("regulation_scale"), "SPEC 7 metrics of one channel from arrays (copied): a dict.");
  m.def("reproduce", &reproduce, py::arg("case_path"),
        "One seed scenario as `qcd reproduce` runs it: (document, text, interrupted).");
  m.def("bound", &bound, py::arg("case"), py::arg("progress"), "`qcd bound`: (bounds.json's document, text, interrupted).");
  m.def("certify", &certify, py::arg("case"), py::arg("progress"),
        "`qcd certify`: (certificate.json's document, text, interrupted).");
  m.def("falsify", &falsify, py::arg("case"), py::arg("progress"),
        "`qcd falsify`: (falsification.json's document, text, interrupted).");
  m.def("montecarlo", &montecarlo, py::arg("case"), py::arg("runs"), py::arg("sampling"), py::arg("threads"),
        py::arg("progress"), "`qcd montecarlo`: (montecarlo.json's document, text, interrupted).");
  m.def("synthesize", &synthesize, py::arg("case"), py::arg("progress"),
        "`qcd synthesize`: (synthesis document with the gains, text, interrupted).");
  m.def("fit", &fit, py::arg("case"), py::arg("data"), py::arg("progress"),
        "`qcd synthesize --fit`: (fit.json's document with the gains, text, interrupted).");
  m.def("design", &design_loop, py::arg("case"), py::arg("progress"),
        "`qcd design`: (design.json's document with the gains and certificate, text, interrupted).");
  m.def("identify", &identify, py::arg("case"), py::arg("data"), py::arg("validate"), py::arg("progress"),
        "`qcd identify`: (identification.json's document, text, interrupted).");
  m.def("export", &export_c, py::arg("source"), py::arg("out"), py::arg("target"), py::arg("precision"),
        py::arg("horizon"), py::arg("allow_diverging") = false, "`qcd export`: writes the C flight code into out; the files written.");
  m.def("fracop", &fracop, py::arg("f"), py::arg("order"), py::arg("kind"), py::arg("method"), py::arg("dt"),
        py::arg("tol"), "`qcd fracop`: the fractional operator's value at each sample of f (a float64 array).");
}
