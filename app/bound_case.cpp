#include "app/bound_case.hpp"

#include <cmath>
#include <filesystem>
#include <numbers>

#include "app/case_file.hpp"
#include "app/errors.hpp"
#include "app/yaml_reader.hpp"

namespace qcd::app {

namespace {

using verify::BoundProblem;
using verify::BoundVar;

/// A number (fixed) or [lower, upper]; `nominal` enables {relative: r}.
void read_range(const YamlReader& r, const std::string& key, BoundProblem* p, int var, const double* nominal = nullptr) {
  const auto [lo, hi] = read_interval(r, key, nominal);
  p->set(BoundVar(var), lo, hi);
}

void read_disturbances(const YamlReader& d, BoundProblem* p) {
  if (d.has("s_en")) read_range(d, "s_en", p, verify::kVarSEn);
  if (d.has("A_ae")) read_range(d, "A_ae", p, verify::kVarAAe);
  if (d.has("ext_phase")) read_range(d, "ext_phase", p, verify::kVarExtPhase);
  if (d.has("aero_phase")) read_range(d, "aero_phase", p, verify::kVarAeroPhase);
  if (d.has("A_sn")) {
    const double a = d.positive_number("A_sn", true);
    p->set(verify::kVarNoise, 0.0, a);
  }
  if (d.has("wind")) {
    const YamlReader w = d.map("wind");
    p->set(verify::kVarWind, 0.0, w.positive_number("peak", true));
    p->model.wind_direction = w.number("direction_deg", 45.0) * std::numbers::pi / 180.0;
    const double cw = w.positive_number("c_w", 0.3, true);
    p->set(verify::kVarCw, cw, cw);
    const double cwm = w.positive_number("c_wm", 0.0, true);
    p->set(verify::kVarCwm, cwm, cwm);
    w.finish();
  }
  d.finish();
}

void read_options(const YamlReader& o, verify::BoundOptions* opt) {
  opt->relative_gap = o.positive_number("relative_gap", opt->relative_gap);
  opt->max_boxes = o.integer("max_boxes", opt->max_boxes, 1, 1'000'000'000L);
  opt->time_limit = o.positive_number("time_limit", opt->time_limit);
  opt->seed = static_cast<unsigned long>(o.integer("seed", long(opt->seed), 0, 1L << 62));
  opt->physical_only = o.boolean("physical_only", opt->physical_only);
  if (o.has("ipopt")) {
    const YamlReader ip = o.map("ipopt");
    opt->ipopt_starts = int(ip.integer("starts", opt->ipopt_starts, 0, 10000));
    opt->ipopt_tol = ip.positive_number("tol", opt->ipopt_tol);
    opt->ipopt_max_iter = int(ip.integer("max_iter", opt->ipopt_max_iter, 1, 100000));
    opt->ipopt_print_level = int(ip.integer("print_level", opt->ipopt_print_level, 0, 12));
    ip.finish();
  }
  o.finish();
}

/// `vehicle`: the case's vehicle when its file was already read as a case
/// (the key is then only accounted for, not parsed again).
BoundCase read_bound_case(const YamlReader& root, const std::string& origin, const QuadParams* vehicle = nullptr) {
  BoundCase c;
  c.path = origin;
  c.name = root.text("name", std::filesystem::path(origin).stem().string());
  root.text("description", "");
  if (!root.has("vehicle")) root.fail_missing("vehicle");
  if (vehicle) root.node("vehicle");
  const QuadParams nominal = vehicle ? *vehicle : read_vehicle(root, "vehicle");
  const double duration = root.has("duration") ? root.number("duration") : std::nan("");
  if (!root.has("bound")) root.fail_missing("bound", "section");
  const YamlReader b = root.map("bound");
  double horizon = duration;
  if (b.has("horizon")) horizon = b.number("horizon");
  if (std::isnan(horizon)) b.fail("horizon", "a horizon T > 0 (s), or a top-level 'duration'", "neither");
  if (!(horizon > 0.0)) {
    if (b.has("horizon")) b.fail("horizon", "a horizon T > 0 (s)", exact_text(horizon));
    root.fail("duration", "a horizon T > 0 (s)", exact_text(horizon));
  }
  c.problem = BoundProblem::with_nominal(nominal, horizon);
  BoundProblem& p = c.problem;
  if (b.has("channels")) p.channels = read_channel_list(b, "channels");
  if (b.has("disturbances")) read_disturbances(b.map("disturbances"), &p);
  if (b.has("states")) {
    const YamlReader s = b.map("states");
    for (int i = 0; i < kStateSize; ++i) {
      const std::string key(kStateNames[i]);
      if (s.has(key)) read_range(s, key, &p, verify::state_var(i));
    }
    s.finish();
    for (const char* key : {"phi", "theta"}) {
      const int v = verify::state_var(std::string(key) == "phi" ? kPhi : kTheta);
      if (std::max(std::abs(p.lower[v]), std::abs(p.upper[v])) >= std::numbers::pi / 2)
        s.fail(key, "|angle| below pi/2 (rad)", "[" + exact_text(p.lower[v]) + ", " + exact_text(p.upper[v]) + "]");
    }
  }
  if (b.has("inputs")) {
    const YamlReader u = b.map("inputs");
    for (int i = 0; i < kInputSize; ++i) {
      const std::string key(kInputNames[i]);
      if (u.has(key)) read_range(u, key, &p, verify::input_var(i));
    }
    u.finish();
  }
  if (b.has("omega_bar")) read_range(b, "omega_bar", &p, verify::kVarOmegaBar);
  if (has_parameter_ranges(b, "to bound the nominal vehicle alone")) {
    const YamlReader q = b.map("parameters");
    for (Param par : verify::kBoundVehicleParams) {
      const std::string key(param_name(par));
      if (!q.has(key)) continue;
      const int v = verify::bound_var(par);
      const double nominal_value = vehicle_value(nominal, par);
      read_range(q, key, &p, v, &nominal_value);
      const bool positive = param_info(par).sign == ParamSign::positive;
      if (positive ? !(p.lower[v] > 0.0) : p.lower[v] < 0.0)
        q.fail(key, positive ? "a range with lower > 0" : "a range with lower >= 0",
               "[" + exact_text(p.lower[v]) + ", " + exact_text(p.upper[v]) + "]");
    }
    for (const char* k : {"kf", "km"})
      if (q.has(k))
        q.fail(k, std::string(k) +
                      " does not enter the Euler model's channel dynamics (inputs are thrust and torques and the "
                      "mixer inverts the plant's own rotor model); remove it");
    q.finish();
    const auto range = [&](int v) {
      const std::string name(verify::kVarNames[v]);
      return p.lower[v] == p.upper[v] ? name + " = " + exact_text(p.lower[v])
                                      : name + " in [" + exact_text(p.lower[v]) + ", " + exact_text(p.upper[v]) + "]";
    };
    using verify::kVarJxx, verify::kVarJyy, verify::kVarJzz;
    if (inertia_box_feasibility({p.lower[kVarJxx], p.lower[kVarJyy], p.lower[kVarJzz]},
                                {p.upper[kVarJxx], p.upper[kVarJyy], p.upper[kVarJzz]}) == Feasibility::none)
      b.fail("parameters",
             "a box holding a physical vehicle (one point with Jxx + Jyy >= Jzz, Jyy + Jzz >= Jxx and Jzz + Jxx >= Jyy)",
             range(kVarJxx) + ", " + range(kVarJyy) + ", " + range(kVarJzz) + ", where every point breaks one");
  }
  if (b.has("options")) read_options(b.map("options"), &c.options);
  b.finish();
  // Other commands' sections and the simulation keys may share the file.
  for (const auto& key : kSectionKeys)
    if (root.has(key)) root.node(key);
  for (const char* key : {"dt_ctrl", "substeps", "initial_state", "controller", "inputs", "limits"})
    if (root.has(key)) root.node(key);
  root.finish();
  std::string why;
  if (!p.is_valid(&why)) throw InputError(origin + ": bound: " + why);
  if (!c.options.is_valid(&why)) throw InputError(origin + ": bound.options: " + why);
  return c;
}

}  // namespace

BoundCase load_bound_case(const std::string& path) { return read_bound_case(YamlReader::open(path), path); }

namespace {
/// 'text', quoted as messages quote what was found (out of line: GCC 12 inlines `"'" + t + "'"` in
/// has_parameter_ranges into a false -Wrestrict).
[[gnu::noinline]] std::string quote(const std::string& text) { return "'" + text + "'"; }
}  // namespace

bool has_parameter_ranges(const YamlReader& section, const std::string& nominal_alone) {
  if (!section.has("parameters")) return false;
  if (section.is_scalar("parameters") && section.text("parameters") == "nominal") return false;
  if (section.is_map("parameters") && section.node("parameters").size() == 0)
    section.fail("parameters",
                 "at least one parameter range (e.g. {m: {relative: 0.2}}); " + nominal_alone +
                     " write 'parameters: nominal'",
                 "an empty mapping {}");
  if (section.is_map("parameters")) return true;
  section.fail("parameters", "a mapping of parameter ranges (e.g. {m: {relative: 0.2}}) or 'nominal'",
               section.is_scalar("parameters") ? quote(section.text("parameters"))
                                               : (section.is_sequence("parameters") ? "a list" : "nothing (null)"));
}

BoundCase bound_case_of(const Case& c) { return read_bound_case(YamlReader(c.document, c.path, ""), c.path, &c.vehicle); }

BoundCase parse_bound_case(const std::string& text, const std::string& origin) {
  return read_bound_case(YamlReader::parse(text, origin), origin);
}

}  // namespace qcd::app
