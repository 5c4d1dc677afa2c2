#include "app/identify_case.hpp"

#include <cmath>
#include <filesystem>
#include <limits>

#include "app/case_file.hpp"
#include "app/csv.hpp"
#include "app/errors.hpp"
#include "app/yaml_reader.hpp"

namespace qcd::app {

namespace {

using design::FreeParameter;
using design::IdentParam;

double unit_scale(const YamlReader& r, const std::string& key, const std::string& fallback,
                  const std::vector<std::pair<std::string, double>>& units) {
  const std::string u = r.text(key, fallback);
  std::string list;
  for (const auto& [name, scale] : units) {
    if (u == name) return scale;
    list += (list.empty() ? "" : ", ") + name;
  }
  r.fail(key, "one of " + list, "'" + u + "'");
}

std::vector<std::string> column_names(const YamlReader& r, const std::string& key, std::size_t n,
                                      const std::vector<std::string>& fallback) {
  if (!r.has(key)) return fallback;
  const YAML::Node list = r.node(key);
  if (!list.IsSequence() || list.size() != n)
    r.fail(key, "a list of " + std::to_string(n) + " column names",
           list.IsSequence() ? std::to_string(list.size()) + " names" : "another kind of value");
  std::vector<std::string> out;
  for (std::size_t i = 0; i < n; ++i) {
    if (!list[i].IsScalar()) r.fail(key, "column names (text)", "a non-scalar entry " + std::to_string(i + 1));
    out.push_back(list[i].as<std::string>());
  }
  return out;
}

LogColumns read_columns(const YamlReader& d) {
  LogColumns c;
  c.time = d.text("time", c.time);
  c.time_scale = unit_scale(d, "time_unit", "s", {{"s", 1.0}, {"ms", 1e-3}, {"us", 1e-6}});
  c.gyro = column_names(d, "gyro", 3, c.gyro);
  c.gyro_scale = unit_scale(d, "gyro_unit", "rad/s", {{"rad/s", 1.0}, {"deg/s", M_PI / 180.0}});
  c.accel_z = d.text("accel_z", c.accel_z);
  c.accel_scale = unit_scale(d, "accel_unit", "m/s^2", {{"m/s^2", 1.0}, {"g", 9.81}});
  c.motors = column_names(d, "motors", 4, c.motors);
  c.motor_full_scale = d.positive_number("motor_full_scale", c.motor_full_scale);
  d.finish();
  return c;
}

FreeParameter read_free(const YamlReader& f, IdentParam id, const QuadParams& vehicle, const design::ModelTerms& terms) {
  FreeParameter p;
  p.id = id;
  if (f.has("initial")) p.initial = f.number("initial");
  p.lower = f.number("lower", p.lower);
  p.upper = f.number("upper", p.upper);
  if (!(p.lower < p.upper)) f.fail("upper", "a bound above lower = " + std::to_string(p.lower), std::to_string(p.upper));
  if (id == IdentParam::delay && !f.has("lower")) p.lower = 0.0;
  if (id == IdentParam::delay && p.lower < 0.0) f.fail("lower", "a delay bound >= 0", std::to_string(p.lower));
  const double x0 = std::isnan(p.initial) ? design::get_param(vehicle, terms, id) : p.initial;
  if (x0 < p.lower || x0 > p.upper)
    f.fail(f.has("initial") ? "initial" : "lower",
           "the start value within [lower, upper] = [" + std::to_string(p.lower) + ", " + std::to_string(p.upper) + "]",
           std::to_string(x0));
  if (f.has("prior")) {
    const YamlReader pr = f.map("prior");
    p.prior_mean = pr.number("mean");
    p.prior_std = pr.positive_number("std");
    pr.finish();
  }
  f.finish();
  return p;
}

std::vector<FreeParameter> read_free_list(const YamlReader& s, const QuadParams& vehicle, const design::ModelTerms& terms) {
  std::vector<FreeParameter> out;
  if (!s.has("free")) s.fail("free", "a mapping of the parameters to estimate (" + design::param_names_list() + ")");
  auto parse_name = [&](const std::string& name) {
    IdentParam id;
    if (!design::parse_param(name, &id)) s.fail("free", "parameter names among " + design::param_names_list(), "'" + name + "'");
    for (const auto& f : out)
      if (f.id == id) s.fail("free", "each parameter at most once", "'" + name + "' twice");
    return id;
  };
  if (s.is_sequence("free")) {
    const YAML::Node list = s.node("free");
    for (const auto& n : list) {
      if (!n.IsScalar()) s.fail("free", "parameter names", "a non-scalar entry");
      FreeParameter f;
      f.id = parse_name(n.as<std::string>());
      if (f.id == IdentParam::delay) f.lower = 0.0;
      out.push_back(f);
    }
  } else {
    const YamlReader m = s.map("free");
    for (const auto& kv : m.yaml()) {
      const std::string name = kv.first.as<std::string>();
      const IdentParam id = parse_name(name);
      if (kv.second.IsNull()) {
        m.node(name);
        FreeParameter f;
        f.id = id;
        if (f.id == IdentParam::delay) f.lower = 0.0;
        out.push_back(f);
      } else {
        out.push_back(read_free(m.map(name), id, vehicle, terms));
      }
    }
    m.finish();
  }
  if (out.size() > std::size_t(design::kMaxIdentifiedParameters))
    s.fail("free", "at most " + std::to_string(design::kMaxIdentifiedParameters) + " parameters", std::to_string(out.size()));
  return out;
}

/// The list at `windows` of s.
std::vector<std::pair<double, double>> read_window_list(const YamlReader& s) {
  std::vector<std::pair<double, double>> out;
  const YAML::Node list = s.node("windows");
  const std::string expected = "a list of [t0, t1] pairs (s, log time base) with t0 < t1";
  if (!list.IsSequence() || list.size() == 0) s.fail("windows", expected, "another kind of value");
  for (std::size_t i = 0; i < list.size(); ++i) {
    const YAML::Node w = list[i];
    double a = 0, b = 0;
    try {
      if (!w.IsSequence() || w.size() != 2) throw YAML::Exception(w.Mark(), "");
      a = w[0].as<double>();
      b = w[1].as<double>();
    } catch (const YAML::Exception&) {
      s.fail("windows", expected, "entry " + std::to_string(i + 1) + " is not a pair of numbers");
    }
    if (!std::isfinite(a) || !std::isfinite(b) || !(a < b))
      s.fail("windows", expected, "entry " + std::to_string(i + 1) + " = [" + std::to_string(a) + ", " + std::to_string(b) + "]");
    out.emplace_back(a, b);
  }
  return out;
}

std::vector<std::pair<double, double>> read_windows(const YamlReader& s) {
  if (!s.has("windows")) return {};
  return read_window_list(s);
}

std::vector<ReferenceCurve> read_reference_curves(const YamlReader& s) {
  std::vector<ReferenceCurve> out;
  if (!s.has("reference_curves")) return out;
  const YamlReader m = s.map("reference_curves");
  for (const auto& kv : m.yaml()) {
    const std::string name = kv.first.as<std::string>();
    const std::vector<double> c = m.numbers(name, 3);
    out.push_back({name, c[0], c[1], c[2]});
  }
  m.finish();
  return out;
}

std::string resolve_file(const YamlReader& r, const std::string& key, const std::string& case_path) {
  return read_existing_file(r, key, std::filesystem::path(case_path).parent_path(), "CSV flight log");
}

void read_logs(const YamlReader& s, IdentifyCase* c) {
  if (s.has("windows"))
    s.fail("windows", "no top-level windows when the logs are listed (each entry of 'logs' has its own)", "both");
  const YAML::Node list = s.node("logs");
  if (!list.IsSequence() || list.size() == 0) s.fail("logs", "a list of logs, each {name, file, windows, free}", "another kind of value");
  const std::size_t shared = c->options.free.size();
  for (std::size_t i = 0; i < list.size(); ++i) {
    const YamlReader e = s.item("logs", i);
    LogSpec l;
    l.name = e.text("name");
    for (const auto& other : c->logs)
      if (other.name == l.name) e.fail("name", "a name no other log has", "'" + l.name + "' twice");
    l.file = resolve_file(e, "file", c->path);
    if (e.has("windows")) l.windows = read_window_list(e);
    if (e.has("free")) {
      // The log's own nuisance terms (model terms only).
      for (auto& f : read_free_list(e, c->options.vehicle, c->options.terms)) {
        if (!design::is_model_term(f.id))
          e.fail("free", "model terms only (tau_bx, tau_by, tau_bz, delay, thrust_scale): the vehicle parameters are shared",
                 "'" + std::string(param_name(f.id)) + "'");
        for (std::size_t k = 0; k < shared; ++k)
          if (c->options.free[k].id == f.id)
            e.fail("free", "a term not also freed shared under identification.free", "'" + std::string(param_name(f.id)) + "'");
        f.log = int(i);
        c->options.free.push_back(f);
      }
    }
    e.finish();
    c->logs.push_back(l);
  }
}

void read_validation(const YamlReader& s, IdentifyCase* c) {
  const YamlReader v = s.map("validation");
  c->validation_horizon = v.positive_number("horizon", c->validation_horizon);
  if (v.has("reference")) {
    c->reference_vehicle = read_vehicle(v, "reference");
    c->reference_name = c->reference_vehicle.name.empty() ? "reference" : c->reference_vehicle.name;
    if (c->reference_vehicle.actuator.kind != ActuatorKind::command)
      v.fail("reference", "a vehicle with actuator kind 'command'",
             "actuator kind '" + std::string(to_string(c->reference_vehicle.actuator.kind)) + "'");
  }
  if (v.has("logs")) {
    const YAML::Node list = v.node("logs");
    if (!list.IsSequence() || list.size() == 0)
      v.fail("logs", "a list of held-out data, each {log: NAME, windows} or {name, file, windows}", "another kind of value");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const YamlReader e = v.item("logs", i);
      ValidationSpec spec;
      if (e.has("log")) {
        spec.name = e.text("log");
        for (std::size_t k = 0; k < c->logs.size(); ++k)
          if (c->logs[k].name == spec.name) spec.fitted_log = int(k);
        if (spec.fitted_log < 0) {
          std::string names;
          for (const auto& l : c->logs) names += (names.empty() ? "" : ", ") + l.name;
          e.fail("log", "the name of a log under identification.logs (" + (names.empty() ? "none listed" : names) + ")",
                 "'" + spec.name + "'");
        }
        spec.file = e.has("file") ? resolve_file(e, "file", c->path) : c->logs[std::size_t(spec.fitted_log)].file;
      } else {
        spec.name = e.text("name", "validation " + std::to_string(i + 1));
        spec.file = resolve_file(e, "file", c->path);
      }
      if (e.has("windows")) spec.windows = read_window_list(e);
      if (spec.fitted_log >= 0) {
        // Held out means not fitted: no overlap with the log's fitted windows.
        const auto& fitted = c->logs[std::size_t(spec.fitted_log)].windows;
        for (const auto& [a, b] : spec.windows)
          for (const auto& [fa, fb] : fitted)
            if (a < fb && fa < b)
              e.fail("windows", "windows not fitted (held out): disjoint from " + spec.name + "'s fitted windows",
                     "[" + exact_text(a) + ", " + exact_text(b) + "] overlaps [" + exact_text(fa) + ", " + exact_text(fb) + "]");
        if (spec.windows.empty() && !fitted.empty())
          e.fail("windows", "the held-out windows of " + spec.name + " (the whole log overlaps its fitted windows)", "none");
      }
      e.finish();
      c->validation.push_back(spec);
    }
  }
  v.finish();
}

}  // namespace

IdentifyCase load_identify_case(const std::string& path) {
  const YamlReader root = YamlReader::open(path);
  IdentifyCase c;
  c.path = path;
  c.name = root.text("name", std::filesystem::path(path).stem().string());
  c.description = root.text("description", "");
  if (!root.has("vehicle")) root.fail_missing("vehicle");
  auto& o = c.options;
  o.vehicle = read_vehicle(root, "vehicle");
  {
    const YAML::Node v = root.yaml()["vehicle"];
    const YAML::Node a = v.IsMap() ? v["actuator"] : YAML::Node();
    c.motor_lag_given = a.IsDefined() && a.IsMap() && a["motor_lag"].IsDefined();
  }
  if (o.vehicle.actuator.kind != ActuatorKind::command)
    root.fail("vehicle", "a vehicle with actuator kind 'command' (logged normalised motor commands)",
              "actuator kind '" + std::string(to_string(o.vehicle.actuator.kind)) + "'");
  if (!root.has("identification")) root.fail_missing("identification", "section");
  const YamlReader s = root.map("identification");
  if (s.has("data")) c.columns = read_columns(s.map("data"));
  o.windows = read_windows(s);
  o.segment_length = s.positive_number("segment_length", o.segment_length);
  o.gap_factor = s.positive_number("gap_factor", o.gap_factor);
  if (o.gap_factor <= 1.0) s.fail("gap_factor", "a number > 1", std::to_string(o.gap_factor));
  o.min_segment_samples = int(s.integer("min_segment_samples", o.min_segment_samples, 2, 1000000));
  if (s.has("loss")) {
    const YamlReader l = s.map("loss");
    const std::string kind = l.text("kind", "huber");
    if (kind == "huber") o.loss = design::RobustLoss::huber;
    else if (kind == "cauchy") o.loss = design::RobustLoss::cauchy;
    else if (kind == "none") o.loss = design::RobustLoss::none;
    else l.fail("kind", "one of huber, cauchy, none", "'" + kind + "'");
    o.loss_scale = l.positive_number("scale", o.loss_scale);
    l.finish();
  }
  const std::string solver = s.text("linear_solver", "sparse_schur");
  if (solver == "sparse_schur") o.linear_solver = design::LinearSolver::sparse_schur;
  else if (solver == "sparse_normal_cholesky") o.linear_solver = design::LinearSolver::sparse_normal_cholesky;
  else s.fail("linear_solver", "sparse_schur or sparse_normal_cholesky", "'" + solver + "'");
  o.max_iterations = int(s.integer("max_iterations", o.max_iterations, 0, 100000));
  o.nonmonotonic_steps = s.boolean("nonmonotonic_steps", o.nonmonotonic_steps);
  // Ceres' convergence tests: relative cost change, relative step, max gradient.
  o.function_tolerance = s.positive_number("function_tolerance", o.function_tolerance);
  o.parameter_tolerance = s.positive_number("parameter_tolerance", o.parameter_tolerance);
  o.gradient_tolerance = s.positive_number("gradient_tolerance", o.gradient_tolerance);
  o.num_threads = int(s.integer("threads", o.num_threads, 1, 256));
  o.equation_error_guess = s.boolean("equation_error_guess", o.equation_error_guess);
  o.rank_tolerance = s.positive_number("rank_tolerance", o.rank_tolerance);
  if (o.rank_tolerance >= 1.0) s.fail("rank_tolerance", "a number in (0, 1)", std::to_string(o.rank_tolerance));
  if (s.has("model")) {
    // Fixed values of the model terms beyond the vehicle (free ones start there).
    const YamlReader mt = s.map("model");
    if (mt.has("torque_bias")) {
      const std::vector<double> b = mt.numbers("torque_bias", 3);
      o.terms.torque_bias = Vec3<double>(b[0], b[1], b[2]);
    }
    o.terms.delay = mt.number("delay", 0.0);
    if (!(o.terms.delay >= 0.0) || !std::isfinite(o.terms.delay))
      mt.fail("delay", "a command delay >= 0 (s)", std::to_string(o.terms.delay));
    mt.finish();
  }
  if (s.has("noise")) {
    const YamlReader nz = s.map("noise");
    const std::string method = nz.text("method", "sensor");
    if (method == "sensor") o.noise_from_residuals = false;
    else if (method == "residuals") o.noise_from_residuals = true;
    else nz.fail("method", "sensor (second differences) or residuals (spread of a first fit's residuals)", "'" + method + "'");
    o.first_stage_iterations = int(nz.integer("first_stage_iterations", o.first_stage_iterations, 1, 100000));
    nz.finish();
  }
  if (s.has("bootstrap")) {
    const YamlReader b = s.map("bootstrap");
    o.bootstrap_replicates = int(b.integer("replicates", 1000, 0, 1000000));
    o.bootstrap_block = b.positive_number("block", o.bootstrap_block);
    o.bootstrap_seed = (unsigned long)b.integer("seed", 1, 0, 4294967295L);
    b.finish();
  }
  o.free = read_free_list(s, o.vehicle, o.terms);
  if (s.has("logs")) read_logs(s, &c);
  if (s.has("validation")) read_validation(s, &c);
  c.reference_curves = read_reference_curves(s);
  s.finish();
  root.finish();
  std::string why;
  if (!o.is_valid(&why)) throw InputError(root.where("identification") + ": " + why);
  return c;
}

std::vector<std::string> log_column_names(const LogColumns& columns) {
  std::vector<std::string> required{columns.time, columns.accel_z};
  required.insert(required.end(), columns.gyro.begin(), columns.gyro.end());
  required.insert(required.end(), columns.motors.begin(), columns.motors.end());
  return required;
}

design::FlightLog read_flight_log(const std::string& csv_path, const LogColumns& columns) {
  return flight_log_of(read_csv(csv_path, log_column_names(columns)), columns);
}

design::FlightLog flight_log_of(const CsvTable& table, const LogColumns& columns) {
  const std::string& csv_path = table.path;
  const std::size_t jt = table.column_index(columns.time), ja = table.column_index(columns.accel_z);
  std::size_t jg[3], jm[4];
  for (int i = 0; i < 3; ++i) jg[i] = table.column_index(columns.gyro[i]);
  for (int i = 0; i < 4; ++i) jm[i] = table.column_index(columns.motors[i]);
  design::FlightLog log;
  log.t.reserve(table.rows.size());
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    const auto& row = table.rows[r];
    const double t = row[jt] * columns.time_scale;
    if (!log.t.empty() && !(t > log.t.back()))
      throw InputError(csv_path + ": data row " + std::to_string(r + 1) + ": column '" + columns.time +
                       "' must increase strictly, found " + std::to_string(row[jt]) + " after " +
                       std::to_string(log.t.back() / columns.time_scale));
    log.t.push_back(t);
    log.gyro.emplace_back(row[jg[0]] * columns.gyro_scale, row[jg[1]] * columns.gyro_scale, row[jg[2]] * columns.gyro_scale);
    log.specific_force_z.push_back(row[ja] * columns.accel_scale);
    Vec4<double> u;
    for (int i = 0; i < 4; ++i) {
      u(i) = row[jm[i]] / columns.motor_full_scale;
      if (u(i) < 0.0 || u(i) > 1.0 + 1e-12)
        throw InputError(csv_path + ": data row " + std::to_string(r + 1) + ": column '" + columns.motors[i] +
                         "': expected a command within [0, motor_full_scale = " +
                         std::to_string(columns.motor_full_scale) + "], found " + std::to_string(row[jm[i]]));
    }
    log.command.push_back(u);
  }
  if (log.size() < 2) throw InputError(csv_path + ": need at least 2 data rows, found " + std::to_string(log.size()));
  return log;
}

void check_windows(const IdentifyCase& c, const design::FlightLog& log, const std::string& csv_path) {
  const YamlReader root = YamlReader::open(c.path);
  check_windows(root.map("identification").where("windows"), c.options.windows, log, csv_path);
}

void check_windows(const std::string& where, const std::vector<std::pair<double, double>>& windows,
                   const design::FlightLog& log, const std::string& csv_path) {
  for (std::size_t i = 0; i < windows.size(); ++i) {
    const auto [a, b] = windows[i];
    if (b <= log.t.front() || a >= log.t.back())
      throw InputError(where + ": window " + std::to_string(i + 1) + " [" + exact_text(a) + ", " + exact_text(b) +
                       "] s lies outside the log " + csv_path + ", which spans [" + exact_text(log.t.front()) + ", " +
                       exact_text(log.t.back()) + "] s");
  }
}

}  // namespace qcd::app
