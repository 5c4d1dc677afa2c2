#include "app/case_file.hpp"

#include <cstdio>
#include <filesystem>

#include "app/csv.hpp"
#include "app/controller_file.hpp"
#include "app/errors.hpp"
#include "app/vehicle_file.hpp"
#include "app/yaml_reader.hpp"

namespace qcd::app {

namespace {

std::string join_names(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

void read_actuator(const YamlReader& v, QuadParams* p) {
  if (!v.has("actuator")) return;
  auto set_kind = [&](const std::string& text, const std::string& key, const YamlReader& r) {
    if (!parse_actuator_kind(text, &p->actuator.kind))
      r.fail(key, "one of ideal, quadratic, command", "'" + text + "'");
  };
  if (v.is_scalar("actuator")) {
    set_kind(v.text("actuator"), "actuator", v);
    return;
  }
  const YamlReader a = v.map("actuator");
  if (a.has("kind")) set_kind(a.text("kind"), "kind", a);
  if (a.has("time_constant"))
    a.fail("time_constant",
           "'motor_lag' (T_m, the thrust lags its command) or, for ideal rotors, 'speed_lag' (T_s, only the "
           "rotor speeds in Omega-bar lag; SPEC section 2)",
           "the old key 'time_constant'");
  // SPEC §2's two lags: the motor lag applies to every kind; the speed lag
  // only to `ideal` rotors without a motor lag (otherwise Ω̄ already comes
  // from the lagged thrust).
  if (a.has("speed_lag") && p->actuator.kind != ActuatorKind::ideal)
    a.fail("speed_lag", "no speed lag on a '" + std::string(to_string(p->actuator.kind)) +
                            "' actuator: its rotor speeds follow the thrust, lagged by 'motor_lag'");
  p->actuator.motor_lag = a.positive_number("motor_lag", p->actuator.motor_lag, true);
  p->actuator.speed_lag = a.positive_number("speed_lag", p->actuator.speed_lag, true);
  if (p->actuator.kind == ActuatorKind::ideal && a.has("speed_lag") && p->actuator.motor_lag > 0.0)
    a.fail("speed_lag", "only one of 'motor_lag' and 'speed_lag' on ideal rotors: with a motor lag the rotor "
                        "speeds follow the lagged thrust and a speed lag has no meaning");
  p->actuator.omega_max = a.positive_number("omega_max", p->actuator.omega_max);
  p->actuator.c0 = a.number("c0", p->actuator.c0);
  p->actuator.c1 = a.number("c1", p->actuator.c1);
  p->actuator.c2 = a.number("c2", p->actuator.c2);
  a.finish();
}

void read_rotors(const YamlReader& v, QuadParams* p) {
  const YAML::Node list = v.node("rotors");
  if (!list.IsSequence() || list.size() != 4)
    v.fail("rotors", "a list of 4 rotors, each {position: [x, y, z], spin: 1 or -1}",
           list.IsSequence() ? std::to_string(list.size()) + " rotors" : "another kind of value");
  for (std::size_t i = 0; i < 4; ++i) {
    if (!list[i].IsMap()) v.fail("rotors", "rotor " + std::to_string(i + 1) + " to be a mapping {position, spin}");
    const YamlReader r(list[i], v.file(), v.path() + ".rotors[" + std::to_string(i) + "]");
    const std::vector<double> pos = r.numbers("position", 3);
    p->layout.rotors[i].position << pos[0], pos[1], pos[2];
    const long spin = r.integer("spin", 0, -1, 1);
    if (spin == 0) r.fail("spin", "+1 (clockwise seen from above) or -1", "0 or nothing");
    p->layout.rotors[i].spin = int(spin);
    r.finish();
  }
}

}  // namespace

namespace {

/// The file a scalar at `key` names (a vehicle or controller file), resolved
/// against `base` unless absolute; InputError at the key, with `expected`, when
/// it is no file. (read_existing_file's message, "expected an existing …",
/// would not list the key's other forms, which these keys have.)
std::string referenced_file(const YamlReader& root, const std::string& key, const std::filesystem::path& base,
                            const std::string& expected) {
  const std::string name = root.text(key);
  std::filesystem::path file(name);
  if (file.is_relative()) file = base / file;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) root.fail(key, expected, "'" + name + "' (no such file: " + file.string() + ")");
  return file.string();
}

}  // namespace

std::string vehicle_file_path(const YamlReader& root, const std::string& key) {
  if (!root.is_scalar(key) || !names_a_file(root.text(key))) return "";
  return referenced_file(root, key, std::filesystem::path(root.file()).parent_path(),
                         "a named vehicle (" + join_names(named_param_sets()) +
                             "), a mapping of values, or a vehicle file (relative to " + root.file() + ")");
}

QuadParams read_vehicle(const YamlReader& root, const std::string& key) {
  QuadParams p;
  if (root.is_scalar(key)) {
    const std::string name = root.text(key);
    if (names_a_file(name)) return read_vehicle_file(vehicle_file_path(root, key)).vehicle;
    if (!named_params(name, &p))
      root.fail(key, "a named vehicle (" + join_names(named_param_sets()) +
                         "), a mapping of values, or a vehicle file (path ending in .yaml)", "'" + name + "'");
    return p;
  }
  const YamlReader v = root.map(key);
  p = paper_params();
  if (v.has("preset")) {
    const std::string name = v.text("preset");
    if (!named_params(name, &p)) v.fail("preset", "one of " + join_names(named_param_sets()), "'" + name + "'");
  } else {
    p.name = "custom";
    p.source = "";
  }
  p.name = v.text("name", p.name);
  p.source = v.text("source", p.source);
  const double l_before = p.l, kf_before = p.kf, km_before = p.km;
  p.m = v.positive_number("m", p.m);
  p.g = v.positive_number("g", p.g);
  p.l = v.positive_number("l", p.l);
  p.Jxx = v.positive_number("Jxx", p.Jxx);
  p.Jyy = v.positive_number("Jyy", p.Jyy);
  p.Jzz = v.positive_number("Jzz", p.Jzz);
  p.Jr = v.positive_number("Jr", p.Jr, true);
  p.kf = v.positive_number("kf", p.kf);
  p.km = v.positive_number("km", p.km, true);
  p.actuator.kf = p.kf;
  read_actuator(v, &p);
  if (v.has("rotors")) {
    read_rotors(v, &p);
    p.layout.yaw_per_thrust = v.positive_number("yaw_per_thrust", p.km / p.kf);
  } else {
    if (v.has("yaw_per_thrust")) v.fail("yaw_per_thrust", "only together with an explicit `rotors` list");
    // A "+" vehicle whose arm or coefficients changed gets its layout re-derived.
    if (p.l != l_before || p.kf != kf_before || p.km != km_before) {
      const auto spins = p.layout.rotors;
      refresh_plus_layout(&p);
      for (int i = 0; i < 4; ++i) p.layout.rotors[i].spin = spins[i].spin;
    }
  }
  v.finish();
  std::string problems;
  if (!is_valid(p, &problems)) throw InputError(root.where(key) + ": physically impossible vehicle: " + problems);
  return p;
}

InputSchedule read_input_csv(const std::string& path) {
  const CsvTable table = read_csv(path, {"t", "u_z", "u_phi", "u_theta", "u_psi"});
  InputSchedule s;
  const std::size_t jt = table.column_index("t");
  const std::size_t ju[4] = {table.column_index("u_z"), table.column_index("u_phi"), table.column_index("u_theta"),
                             table.column_index("u_psi")};
  for (std::size_t i = 0; i < table.rows.size(); ++i) {
    const auto& r = table.rows[i];
    if (!s.times.empty() && !(r[jt] > s.times.back()))
      throw InputError(path + ": data row " + std::to_string(i + 1) + ": column 't' must increase strictly, found " +
                       std::to_string(r[jt]) + " after " + std::to_string(s.times.back()));
    s.times.push_back(r[jt]);
    s.inputs.emplace_back(r[ju[0]], r[ju[1]], r[ju[2]], r[ju[3]]);
  }
  if (s.times.front() > 0.0)
    throw InputError(path + ": column 't' must start at or before 0 so the input is defined from t = 0, found " +
                     std::to_string(s.times.front()));
  return s;
}

namespace {

Vec12<double> read_initial_state(const YamlReader& root) {
  Vec12<double> x = Vec12<double>::Zero();
  if (!root.has("initial_state")) return x;
  if (root.is_sequence("initial_state")) {
    const std::vector<double> v = root.numbers("initial_state", 12);
    for (int i = 0; i < 12; ++i) x(i) = v[i];
    return x;
  }
  const YamlReader s = root.map("initial_state");
  for (int i = 0; i < kStateSize; ++i) x(i) = s.number(std::string(kStateNames[i]), 0.0);
  s.finish();
  return x;
}

InputSchedule read_inputs(const YamlReader& root, const std::filesystem::path& base) {
  const YamlReader in = root.map("inputs");
  InputSchedule s;
  if (in.has("constant") == in.has("csv"))
    throw InputError(in.where() + ": expected exactly one of 'constant' or 'csv'");
  if (in.has("constant")) {
    Vec4<double> u = Vec4<double>::Zero();
    if (in.is_sequence("constant")) {
      const std::vector<double> v = in.numbers("constant", 4);
      u << v[0], v[1], v[2], v[3];
    } else {
      const YamlReader c = in.map("constant");
      for (int i = 0; i < kInputSize; ++i) u(i) = c.number(std::string(kInputNames[i]), 0.0);
      c.finish();
    }
    s.times = {0.0};
    s.inputs = {u};
  } else {
    s = read_input_csv(read_existing_file(in, "csv", base));
  }
  in.finish();
  return s;
}

/// `controller: PATH` (a scalar that is no controller type): the controller
/// file it names, relative to the case; none for a type or a mapping.
std::optional<ControllerFile> read_case_controller_file(const YamlReader& root, const std::filesystem::path& base) {
  if (!root.is_scalar("controller")) return std::nullopt;
  const std::string text = root.text("controller");
  ControllerType type{};
  if (text == "open_loop" || parse_controller_type(text, &type) || !names_a_file(text)) return std::nullopt;
  return read_controller_file(referenced_file(root, "controller", base,
                                              "one of open_loop, pfoid_smc_bs, pid_smc, smc_bs, or a controller file "
                                              "(DIR/gains.yaml of qcd synthesize or qcd design, relative to the case)"));
}

Case read_case(const YamlReader& root, const std::string& origin, const std::filesystem::path& base, long max_steps) {
  Case c;
  c.path = origin;
  c.name = root.text("name", std::filesystem::path(origin).stem().string());
  c.description = root.text("description", "");
  if (!root.has("vehicle")) root.fail_missing("vehicle");
  if (const std::string file = vehicle_file_path(root, "vehicle"); !file.empty()) {
    VehicleFile v = read_vehicle_file(file);  // identify's vehicle.yaml, with its uncertainty box
    c.vehicle = v.vehicle;
    c.vehicle_file = std::move(v);
  } else {
    c.vehicle = read_vehicle(root, "vehicle");
  }
  // `controller: PATH` flies a controller file whole (SPEC §14), at its own control period.
  std::optional<ControllerFile> file = read_case_controller_file(root, base);
  c.sim.duration = root.positive_number("duration");
  c.sim.dt_ctrl = root.positive_number("dt_ctrl", file ? file->dt_ctrl : 1e-3);
  if (file && c.sim.dt_ctrl != file->dt_ctrl)
    root.fail("dt_ctrl", "the control period of the controller file the case flies, " + exact_text(file->dt_ctrl) +
                             " s (or no dt_ctrl)", exact_text(c.sim.dt_ctrl) + " s");
  c.sim.substeps = int(root.integer("substeps", 1, 1, 1000));
  std::string why;
  if (!c.sim.is_valid(&why)) throw InputError(root.where("duration") + ": " + why);
  c.duration_where = root.where("duration");
  check_run_length(c.sim, c.duration_where, max_steps);
  if (root.has("limits")) {  // SPEC §10: beyond these a run is `diverged`
    const YamlReader lim = root.map("limits");
    c.sim.max_position_error = lim.positive_number("position_error", c.sim.max_position_error);
    c.sim.max_speed = lim.positive_number("speed", c.sim.max_speed);
    lim.finish();
  }
  c.initial_state = read_initial_state(root);
  if (std::abs(c.initial_state(kPhi)) >= M_PI / 2 || std::abs(c.initial_state(kTheta)) >= M_PI / 2)
    root.fail("initial_state", "|phi| and |theta| below pi/2", "a tilt at or beyond pi/2");
  c.controller = file                       ? std::string(to_string(file->config.type))
                 : root.is_map("controller") ? root.map("controller").text("type")
                                             : root.text("controller", "open_loop");
  ControllerType closed_type{};
  if (c.controller == "open_loop") {
    c.inputs = read_inputs(root, base);
  } else if (parse_controller_type(c.controller, &closed_type)) {
    c.closed_loop = read_closed_loop(root, c.vehicle, c.sim.dt_ctrl, base.string(), file ? &*file : nullptr);
  } else {
    root.fail("controller", "one of open_loop, pfoid_smc_bs, pid_smc, smc_bs, or a controller file", "'" + c.controller + "'");
  }
  for (const auto& key : kSectionKeys)
    if (root.has(key)) root.node(key);  // read by the command that uses it
  root.finish();
  c.document = root.yaml();
  c.base_dir = base.string();
  return c;
}

}  // namespace

void require_closed_loop(const Case& c, const std::string& purpose) {
  if (!c.closed_loop)
    throw InputError(c.path + ": controller: expected a closed-loop controller (pfoid_smc_bs, pid_smc or smc_bs) " +
                     purpose + ", found '" + c.controller + "'");
}

void require_section(const Case& c, const std::string& key, const std::string& why) {
  if (!c.has_section(key))
    throw InputError(c.path + ": missing required section '" + key + "'" + (why.empty() ? "" : " (" + why + ")"));
}

YamlReader case_section(const Case& c, const std::string& key) {
  const YamlReader root(c.document, c.path, "");
  return root.map(key);
}

Case parse_case(const std::string& text, const std::string& origin, const std::string& base_dir) {
  return read_case(YamlReader::parse(text, origin), origin, base_dir, kMaxRunSteps);
}

Case load_case(const std::string& path, long max_steps) {
  const YamlReader root = YamlReader::open(path);
  return read_case(root, path, std::filesystem::path(path).parent_path(), max_steps);
}

void check_run_length(const SimOptions& sim, const std::string& where, long max_steps) {
  const long steps = sim.steps();
  if (steps <= max_steps) return;
  char msg[480];
  if (max_steps == kMaxRunSteps)
    std::snprintf(msg, sizeof msg,
                  ": expected at most %ld control steps (duration / dt_ctrl), found %ld (duration %g s at dt_ctrl %g s); "
                  "this command holds a run in memory, about 2 KB per step, so this one would need about %.0f GB — "
                  "split it or lengthen dt_ctrl (`qcd simulate` streams runs of up to %ld steps to disk)",
                  kMaxRunSteps, steps, sim.duration, sim.dt_ctrl, 2e3 * double(steps) / 1e9, kMaxStreamedSteps);
  else
    std::snprintf(msg, sizeof msg, ": expected at most %ld control steps (duration / dt_ctrl), found %ld (duration %g s "
                  "at dt_ctrl %g s) — split the run or lengthen dt_ctrl", max_steps, steps, sim.duration, sim.dt_ctrl);
  throw InputError(where + msg);
}

}  // namespace qcd::app
