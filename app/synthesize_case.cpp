#include "app/synthesize_case.hpp"

#include <cmath>
#include <filesystem>

#include "app/csv.hpp"
#include "app/errors.hpp"
#include "app/yaml_reader.hpp"

namespace qcd::app {

namespace {

using design::Gain;
using design::kGainCount;
using design::kGainNames;

int state_index(const std::string& name) {
  for (int i = 0; i < kStateSize; ++i)
    if (kStateNames[std::size_t(i)] == name) return i;
  return -1;
}

std::string gain_list() {
  std::string s;
  for (auto n : kGainNames) s += (s.empty() ? "" : ", ") + std::string(n);
  return s;
}

/// A list of gain names at `key` of r, applied to the channels in `channels`.
void read_free_list(const YamlReader& r, const std::string& key, design::ParameterSpace* space, int first, int last) {
  if (!r.is_sequence(key)) r.fail(key, "a list of gain names (" + gain_list() + ")", "another value");
  const YAML::Node list = r.node(key);
  for (int c = first; c <= last; ++c)
    for (auto& b : space->gains[std::size_t(c)]) b.free = false;
  for (std::size_t i = 0; i < list.size(); ++i) {
    Gain g{};
    const std::string name = list[i].IsScalar() ? list[i].as<std::string>() : std::string("(not a name)");
    if (!design::parse_gain(name, &g)) r.fail(key, "gain names out of " + gain_list(), "'" + name + "'");
    for (int c = first; c <= last; ++c) space->gains[std::size_t(c)][std::size_t(g)].free = true;
  }
}

void read_range(const YamlReader& r, const std::string& key, design::ParameterBound* b) {
  const std::vector<double> v = r.numbers(key, 2);
  b->lower = v[0];
  b->upper = v[1];
}

void read_bounds_map(const YamlReader& r, design::ParameterSpace* space, int first, int last) {
  for (int i = 0; i < kGainCount; ++i) {
    const std::string name(kGainNames[std::size_t(i)]);
    if (!r.has(name)) continue;
    design::ParameterBound tmp;
    read_range(r, name, &tmp);
    for (int c = first; c <= last; ++c) {
      auto& b = space->gains[std::size_t(c)][std::size_t(i)];
      b.lower = tmp.lower;
      b.upper = tmp.upper;
    }
  }
  r.finish();
}

/// Keys shared by `synthesis` and `fit`.
design::ParameterSpace read_space(const YamlReader& s, const ControllerConfig<double>& initial, bool fit) {
  design::ParameterSpace space;
  space.initial = initial;
  const bool pfoid = initial.type == ControllerType::pfoid_smc_bs;
  // Defaults: every gain the law uses is free, within generous bounds.
  const double lo[kGainCount] = {0.0, 0.0, 0.01, 0.0, 0.0, 0.0, 0.01, 0.01};
  const double hi[kGainCount] = {1e3, 1e3, 1e2, 1e2, 1e3, 1e3, 1e2, 1e2};
  for (int c = 0; c < kChannelCount; ++c)
    for (int i = 0; i < kGainCount; ++i)
      space.gains[std::size_t(c)][std::size_t(i)] = {design::gain_used(initial.type, Gain(i)), lo[i], hi[i]};
  space.order_a.free = space.order_b.free = pfoid;
  space.enforce_stability = s.boolean("enforce_stability", !fit);
  space.margin = s.positive_number("margin", space.margin, true);
  if (s.has("d_plus")) {
    const YamlReader d = s.map("d_plus");
    for (int c = 0; c < kChannelCount; ++c) space.d_plus(c) = d.positive_number(std::string(kChannelNames[std::size_t(c)]), 0.0, true);
    d.finish();
  }
  if (s.has("free")) {
    if (s.is_sequence("free")) {
      read_free_list(s, "free", &space, 0, kChannelCount - 1);
    } else {
      const YamlReader f = s.map("free");
      for (int c = 0; c < kChannelCount; ++c)
        for (auto& b : space.gains[std::size_t(c)]) b.free = false;
      if (f.has("all")) read_free_list(f, "all", &space, 0, kChannelCount - 1);
      for (int c = 0; c < kChannelCount; ++c) {
        const std::string name(kChannelNames[std::size_t(c)]);
        if (f.has(name)) read_free_list(f, name, &space, c, c);
      }
      f.finish();
    }
  }
  if (s.has("orders")) {
    const YamlReader o = s.map("orders");
    const bool free = o.boolean("free", pfoid);
    space.order_a.free = space.order_b.free = free;
    if (o.has("a")) read_range(o, "a", &space.order_a);
    if (o.has("b")) read_range(o, "b", &space.order_b);
    o.finish();
  }
  if (s.has("bounds")) {
    const YamlReader b = s.map("bounds");
    if (b.has("all")) read_bounds_map(b.map("all"), &space, 0, kChannelCount - 1);
    for (int c = 0; c < kChannelCount; ++c) {
      const std::string name(kChannelNames[std::size_t(c)]);
      if (b.has(name)) read_bounds_map(b.map(name), &space, c, c);
    }
    b.finish();
  }
  std::string why;
  if (!space.is_valid(&why)) throw InputError(s.where() + ": " + why);
  return space;
}

/// A scenario entry's trajectory and disturbances, parsed by the closed-loop
/// case reader (app/closed_loop_case.hpp) on a mapping that holds the case's
/// controller and the entry's (or else the case's) sections.
ClosedLoopSpec scenario_spec(const Case& c, const YamlReader& entry) {
  YAML::Node view(YAML::NodeType::Map);
  view["controller"] = c.document["controller"];
  const YAML::Node traj = entry.has("trajectory") ? entry.node("trajectory") : c.document["trajectory"];
  view["trajectory"] = traj;
  if (entry.has("disturbances")) view["disturbances"] = entry.node("disturbances");
  else if (c.has_section("disturbances")) view["disturbances"] = c.document["disturbances"];
  const ControllerFile* file = c.closed_loop && c.closed_loop->file ? &*c.closed_loop->file : nullptr;
  return read_closed_loop(YamlReader(view, entry.file(), entry.path()), c.vehicle, c.sim.dt_ctrl, c.base_dir, file);
}

std::vector<design::DesignScenario> read_scenarios(const Case& c) {
  if (!c.has_section("scenarios"))
    throw InputError(c.path + ": synthesis needs a 'scenarios' list (each with its trajectory and disturbances)");
  const YAML::Node list = c.document["scenarios"];
  const std::string where = c.path + ":" + std::to_string(list.Mark().line + 1) + ":" + std::to_string(list.Mark().column + 1) +
                            ": key 'scenarios'";
  if (!list.IsSequence()) throw InputError(where + ": expected a list of scenarios, found another value");
  if (list.size() == 0) throw InputError(where + ": expected at least one scenario, found an empty list");
  std::vector<design::DesignScenario> out;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string path = "scenarios[" + std::to_string(i) + "]";
    if (!list[i].IsMap())
      throw InputError(c.path + ":" + std::to_string(list[i].Mark().line + 1) + ": key '" + path +
                       "': expected a mapping (name, trajectory, disturbances, duration, mass_scale, motor_lag, weight)");
    const YamlReader e(list[i], c.path, path);
    design::DesignScenario s;
    s.name = e.text("name", "scenario" + std::to_string(i + 1));
    s.sim = c.sim;
    s.sim.duration = e.positive_number("duration", c.sim.duration);
    std::string why;
    if (!s.sim.is_valid(&why)) e.fail("duration", why);
    check_run_length(s.sim, e.where("duration"));
    s.plant = c.vehicle;
    s.plant.m *= e.positive_number("mass_scale", 1.0);
    // SPEC §2's motor lag T_m on this scenario's vehicle (the thrust lags its command).
    s.plant.actuator.motor_lag = e.positive_number("motor_lag", s.plant.actuator.motor_lag, true);
    if (s.plant.actuator.motor_lag > 0.0 && s.plant.actuator.motor_lag < s.sim.dt_ctrl / s.sim.substeps)
      e.fail("motor_lag", "0 or a lag of at least one plant step (" + exact_text(s.sim.dt_ctrl / s.sim.substeps) + " s)",
             exact_text(s.plant.actuator.motor_lag));
    s.weight = e.positive_number("weight", 1.0);
    const ClosedLoopSpec spec = scenario_spec(c, e);
    s.trajectory = spec.trajectory;
    s.disturbances = spec.disturbances;
    s.x0 = c.initial_state;
    e.finish();
    out.push_back(std::move(s));
  }
  return out;
}

const ControllerConfig<double>& closed_loop_controller(const Case& c) {
  if (!c.closed_loop)
    throw InputError(c.path + ": key 'controller': expected a closed-loop controller (pfoid_smc_bs, pid_smc, smc_bs), found '" +
                     c.controller + "'");
  return c.closed_loop->controller;
}

}  // namespace

namespace {
/// `line_search: cubic | quadratic` (design/synthesize.hpp LineSearch).
design::LineSearch read_line_search(const YamlReader& s) {
  const std::string v = s.text("line_search", "cubic");
  if (v == "cubic") return design::LineSearch::cubic;
  if (v == "quadratic") return design::LineSearch::quadratic;
  s.fail("line_search", "cubic or quadratic", "'" + v + "'");
  return design::LineSearch::cubic;
}
}  // namespace

design::SynthesisOptions read_synthesis(const Case& c) {
  const ControllerConfig<double>& initial = closed_loop_controller(c);
  design::SynthesisOptions o;
  YAML::Node empty(YAML::NodeType::Map);
  const YamlReader s = c.has_section("synthesis") ? case_section(c, "synthesis") : YamlReader(empty, c.path, "synthesis");
  if (c.has_section("synthesis") && !c.document["synthesis"].IsMap())
    throw InputError(c.path + ": key 'synthesis': expected a mapping");
  o.space = read_space(s, initial, false);
  o.scenarios = read_scenarios(c);
  o.dt_ctrl = s.positive_number("dt_ctrl", 0.0, true);
  o.boundary_layer = s.positive_number("boundary_layer", 0.0, true);
  o.fractional_tolerance = s.positive_number("fractional_tolerance", o.fractional_tolerance);
  o.samples = int(s.integer("samples", o.samples, 1, 1000000));
  o.max_iterations = int(s.integer("max_iterations", o.max_iterations, 0, 100000));
  o.function_tolerance = s.positive_number("function_tolerance", o.function_tolerance);
  o.num_threads = int(s.integer("threads", o.num_threads, 1, 64));
  o.check_gradient = s.boolean("gradient_check", o.check_gradient);
  o.line_search = read_line_search(s);
  if (s.has("weights")) {
    const YamlReader w = s.map("weights");
    if (w.has("tracking")) {
      if (w.is_scalar("tracking")) {
        o.weights.tracking.setConstant(w.positive_number("tracking", true));
      } else {
        const YamlReader t = w.map("tracking");
        for (int ch = 0; ch < kChannelCount; ++ch)
          o.weights.tracking(ch) = t.positive_number(std::string(kChannelNames[std::size_t(ch)]), 1.0, true);
        t.finish();
      }
    }
    o.weights.effort = w.positive_number("effort", 0.0, true);
    o.weights.chattering = w.positive_number("chattering", 0.0, true);
    o.weights.normalise_tracking = w.boolean("normalise_tracking", false);
    w.finish();
  }
  s.finish();
  if (o.dt_ctrl > 0.0)
    for (const auto& sc : o.scenarios)
      if (o.dt_ctrl < sc.sim.dt_ctrl / sc.sim.substeps)
        s.fail("dt_ctrl", "a design period at least the plant step of every scenario", std::to_string(o.dt_ctrl));
  std::string why;
  if (!o.is_valid(&why)) throw InputError(c.path + ": synthesis: " + why);
  return o;
}

design::FitOptions read_fit(const Case& c, const std::string& data_path) {
  const ControllerConfig<double>& initial = closed_loop_controller(c);
  design::FitOptions o;
  YAML::Node empty(YAML::NodeType::Map);
  const YamlReader s = c.has_section("fit") ? case_section(c, "fit") : YamlReader(empty, c.path, "fit");
  o.space = read_space(s, initial, true);
  o.plant = c.vehicle;
  o.disturbances = c.closed_loop->disturbances;
  o.sim = c.sim;
  o.max_iterations = int(s.integer("max_iterations", o.max_iterations, 0, 100000));
  o.function_tolerance = s.positive_number("function_tolerance", o.function_tolerance);
  o.num_threads = int(s.integer("threads", o.num_threads, 1, 64));
  o.check_gradient = s.boolean("gradient_check", o.check_gradient);
  o.line_search = read_line_search(s);
  o.sigma_known = s.boolean("sigma_known", false);
  if (s.has("states")) {
    if (!s.is_sequence("states")) s.fail("states", "a list of state names", "another value");
    const YAML::Node list = s.node("states");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string name = list[i].IsScalar() ? list[i].as<std::string>() : "(not a name)";
      const int idx = state_index(name);
      if (idx < 0) s.fail("states", "state names (phi, phi_dot, …, y_dot)", "'" + name + "'");
      o.states.push_back(idx);
    }
  }
  if (s.has("sigma")) {
    if (s.is_scalar("sigma")) {
      o.sigma.fill(s.positive_number("sigma"));
    } else {
      const YamlReader g = s.map("sigma");
      for (int i = 0; i < kStateSize; ++i)
        o.sigma[std::size_t(i)] = g.positive_number(std::string(kStateNames[std::size_t(i)]), o.sigma[std::size_t(i)]);
      g.finish();
    }
  }
  const std::string reference = s.text("reference", "data");
  if (reference != "data" && reference != "case") s.fail("reference", "data or case", "'" + reference + "'");
  std::string file = data_path;
  if (file.empty()) {
    if (!s.has("data")) throw InputError(c.path + ": --fit needs a data CSV (the flag or fit.data)");
    std::filesystem::path p = s.text("data");
    if (p.is_relative()) p = std::filesystem::path(c.base_dir) / p;
    file = p.string();
  }
  s.finish();

  std::vector<std::string> required = {"t"};
  for (auto n : kStateNames) required.emplace_back(n);
  if (reference == "data") required.insert(required.end(), {"x_ref", "y_ref", "z_ref"});
  const CsvTable table = read_csv(file, required);
  o.data.t = table.column("t");
  std::vector<std::vector<double>> cols;
  for (auto n : kStateNames) cols.push_back(table.column(std::string(n)));
  for (std::size_t r = 0; r < o.data.t.size(); ++r) {
    Vec12<double> x;
    for (int i = 0; i < kStateSize; ++i) x(i) = cols[std::size_t(i)][r];
    o.data.states.push_back(x);
  }
  for (std::size_t r = 1; r < o.data.t.size(); ++r)
    if (!(o.data.t[r] > o.data.t[r - 1]))
      throw InputError(file + ": row " + std::to_string(r + 1) + ": column 't' must increase, found " +
                       std::to_string(o.data.t[r]) + " after " + std::to_string(o.data.t[r - 1]));
  if (o.data.t.size() < 2) throw InputError(file + ": expected at least two rows of data, found " + std::to_string(o.data.t.size()));
  if (reference == "case") {
    o.reference = c.closed_loop->trajectory;
  } else {
    std::vector<double> t;
    std::vector<Vec3<double>> pos;
    const auto xr = table.column("x_ref"), yr = table.column("y_ref"), zr = table.column("z_ref");
    std::vector<double> psi;
    bool has_psi = false;
    for (const auto& col : table.columns) has_psi = has_psi || col == "psi_ref";
    if (has_psi) psi = table.column("psi_ref");
    for (std::size_t r = 0; r < o.data.t.size(); ++r) {
      t.push_back(o.data.t[r] - o.data.t[0]);
      pos.emplace_back(xr[r], yr[r], zr[r]);
    }
    try {
      o.reference = SplineTrajectory(t, pos, psi);
    } catch (const std::invalid_argument& e) {
      throw InputError(file + ": reference columns: " + e.what());
    }
  }
  std::string why;
  if (!o.is_valid(&why)) throw InputError(file + ": " + why);
  return o;
}

namespace {
bool evaluated(double cost) { return std::isfinite(cost) && cost >= 0.0; }
}  // namespace

std::string synthesis_no_result(const design::SynthesisSummary& s) {
  if (s.partial) return "";
  std::string diverged;
  for (const auto& e : s.before)
    if (e.result.status != SimStatus::ok)
      diverged += (diverged.empty() ? "; scenario " : ", ") + e.name + " diverges at t = " +
                  exact_text(e.result.diverged_at) + " s with them";
  if (!evaluated(s.initial_cost)) return "the starting gains cannot be evaluated (" + s.termination + diverged + ")";
  if (!evaluated(s.final_cost)) return "the synthesis ended at a non-finite cost (" + s.termination + ")";
  return "";
}

std::string fit_no_result(const design::FitSummary& s) {
  if (s.partial) return "";
  if (!evaluated(s.initial_cost)) return "the starting gains cannot be evaluated (" + s.termination + ")";
  if (!evaluated(s.final_cost)) return "the fit ended at a non-finite cost (" + s.termination + ")";
  return "";
}

ControllerFile synthesized_controller_file(const ControllerConfig<double>& final, const Case& c) {
  ControllerFile file;
  file.config = final;
  file.config.smooth_limits = false;
  file.dt_ctrl = c.sim.dt_ctrl;
  return file;
}

}  // namespace qcd::app
