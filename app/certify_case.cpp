#include "app/certify_case.hpp"
#include "app/requirements_case.hpp"
#include "app/falsify_case.hpp"

#include <filesystem>
#include <tuple>

#include "app/bound_case.hpp"
#include "app/closed_loop_case.hpp"
#include "app/errors.hpp"
#include "app/yaml_reader.hpp"

namespace qcd::app {

namespace {

using verify::kParamCount;

std::string param_list() { return param_names(verify::kBoxParams); }

/// "Jxx in [lower, upper]" for parameter j of the box, "Jxx = value" when fixed.
std::string range_text(const verify::ParamBox& b, int j) {
  const std::string name(verify::kParamNames[j]);
  if (b.lower[j] == b.upper[j]) return name + " = " + exact_text(b.lower[j]);
  return name + " in [" + exact_text(b.lower[j]) + ", " + exact_text(b.upper[j]) + "]";
}

/// "expected a box holding a physical vehicle (…), found Jxx = …, …, where
/// every point breaks one" when no point of `b` satisfies the inertia
/// triangle inequalities; "" when one does.
std::string unphysical_box(const verify::ParamBox& b) {
  if (verify::inertia_feasibility(b) != Feasibility::none) return "";
  return "expected a box holding a physical vehicle (one point with Jxx + Jyy >= Jzz, Jyy + Jzz >= Jxx and Jzz + Jxx "
         ">= Jyy), found " + range_text(b, verify::kPJxx) + ", " + range_text(b, verify::kPJyy) + ", " +
         range_text(b, verify::kPJzz) + ", where every point breaks one";
}

}  // namespace

CertifyCase load_certify_case(const std::string& path) {
  CertifyCase cc;
  cc.path = path;
  cc.simulation = load_case(path);
  const Case& c = cc.simulation;
  cc.name = c.name;
  require_closed_loop(c, "whose gains are certified");
  require_section(c, "bound", "the (t, x, u) envelope of d+, SPEC §8");
  require_section(c, "certify");
  const BoundCase b = bound_case_of(c);
  verify::CertifyOptions& o = cc.options;
  o.envelope = b.problem;
  o.bound = b.options;

  const YamlReader s = case_section(c, "certify");
  o.channels = s.has("channels") ? read_channel_list(s, "channels") : b.problem.channels;
  // Gains: the controller section; with an explicit gains mapping every certified channel must be there.
  const YAML::Node ctl = c.document["controller"];
  if (ctl.IsMap() && ctl["gains"] && ctl["gains"].IsMap()) {
    for (Channel ch : o.channels)
      if (!ctl["gains"][std::string(kChannelNames[ch])])
        throw InputError(path + ":" + std::to_string(ctl["gains"].Mark().line + 1) +
                         ": controller.gains: expected gains for every certified channel, found none for '" +
                         std::string(kChannelNames[ch]) + "'");
  }
  for (int ch = 0; ch < kChannelCount; ++ch) {
    const auto& g = c.closed_loop->controller.gains[ch];
    o.gains[ch] = {g.lambda, g.k, g.kd};
  }
  // The box: nominal everywhere, then the listed ranges.
  const verify::ParamPoint nominal = o.nominal();
  o.box.lower = o.box.upper = nominal;
  const bool nominal_by_name = s.is_scalar("parameters");  // has_parameter_ranges refuses any other scalar
  if (has_parameter_ranges(s, "to certify the nominal point alone")) {
    const YamlReader q = s.map("parameters");
    for (const auto& kv : q.yaml()) {
      const std::string key = kv.first.as<std::string>();
      const int j = verify::param_index(key);
      if (j < 0) q.fail(key, "a parameter among " + param_list(), "'" + key + "'");
      std::tie(o.box.lower[j], o.box.upper[j]) = read_interval(q, key, &nominal[j]);
    }
    q.finish();
    if (const std::string why = unphysical_box(o.box); !why.empty()) s.fail("parameters", why);
  } else if (!nominal_by_name && c.vehicle_file && !c.vehicle_file->uncertainty.empty()) {
    // SPEC §14: the vehicle file's uncertainty box (identify's 95 % intervals) is P.
    for (const UncertaintyRange& u : c.vehicle_file->uncertainty) {
      const int j = verify::param_index(u.name);
      if (j < 0)
        throw InputError(c.vehicle_file->uncertainty_where + ": expected parameters among " + param_list() +
                         ", found '" + u.name + "'");
      o.box.lower[std::size_t(j)] = u.lower;
      o.box.upper[std::size_t(j)] = u.upper;
    }
    if (const std::string why = unphysical_box(o.box); !why.empty())
      throw InputError(c.vehicle_file->uncertainty_where + ": " + why);
  }
  if (s.has("inequalities")) {
    const YAML::Node n = s.node("inequalities");
    if (!n.IsSequence() || n.size() == 0) s.fail("inequalities", "a non-empty list of 'seed', 'energy'", "something else");
    o.seed_form = o.energy_form = false;
    for (const auto& e : n) {
      const std::string v = e.IsScalar() ? e.as<std::string>() : "a non-scalar";
      if (v == "seed") o.seed_form = true;
      else if (v == "energy") o.energy_form = true;
      else s.fail("inequalities", "'seed' or 'energy'", "'" + v + "'");
    }
  }
  o.width_limit = s.positive_number("width_limit", o.width_limit);
  if (o.width_limit > 1.0) s.fail("width_limit", "a relative width in (0, 1]", exact_text(o.width_limit));
  o.max_boxes = s.integer("max_boxes", o.max_boxes, 1, 100'000'000L);
  o.time_limit = s.positive_number("time_limit", o.time_limit);
  o.threads = int(s.integer("threads", 2, 1, 64));
  std::vector<int> uncertain;
  for (int j = 0; j < kParamCount; ++j)
    if (o.box.upper[j] > o.box.lower[j]) uncertain.push_back(j);
  cc.margin.parameters = uncertain;
  if (s.has("margin")) {
    const YamlReader m = s.map("margin");
    cc.margin.enabled = m.boolean("enabled", true);
    cc.margin.tolerance = m.positive_number("tolerance", cc.margin.tolerance);
    cc.margin.max = m.positive_number("max", cc.margin.max);
    if (cc.margin.max >= 1.0) m.fail("max", "a relative half-width below 1", exact_text(cc.margin.max));
    if (m.has("parameters")) {
      cc.margin.parameters.clear();
      const YAML::Node n = m.node("parameters");
      if (!n.IsSequence()) m.fail("parameters", "a list of parameter names", "something else");
      for (const auto& e : n) {
        const std::string v = e.IsScalar() ? e.as<std::string>() : "a non-scalar";
        const int j = verify::param_index(v);
        if (j < 0) m.fail("parameters", "parameter names among " + param_list(), "'" + v + "'");
        if (!(nominal[j] > 0.0)) m.fail("parameters", "parameters with a nonzero nominal value", "'" + v + "' = 0");
        cc.margin.parameters.push_back(j);
      }
    }
    m.finish();
  }
  if (s.has("falsification")) {
    const YamlReader f = s.map("falsification");
    cc.falsification.points = int(f.integer("points", cc.falsification.points, 0, 100000));
    cc.falsification.seed = static_cast<unsigned long>(f.integer("seed", 1, 0, 1L << 62));
    cc.falsification.threads = int(f.integer("threads", cc.falsification.threads, 1, 64));
    cc.falsification.starts = int(f.integer("starts", cc.falsification.starts, 0, 1000));
    cc.falsification.iterations = int(f.integer("iterations", cc.falsification.iterations, 1, 10000));
    cc.falsification.simulations = f.integer("simulations", cc.falsification.simulations, 1, 100'000'000L);
    if (f.has("space")) {
      if (!cc.simulation.closed_loop) f.fail("space", "a closed-loop case to fly (controller:)", "none");
      const YamlReader sp = f.map("space");
      cc.falsification.space = read_search_space(cc.simulation, sp);
      for (const verify::SearchDimension& d : cc.falsification.space) {
        const int j = d.kind == verify::SearchDimension::Kind::parameter ? verify::param_index(d.name()) : -1;
        if (j >= 0 && o.box.lower[j] < o.box.upper[j])
          sp.fail(d.name(), "a dimension beyond P (it is already a parameter range of certify.parameters)", d.name());
      }
    }
    f.finish();
  }
  s.finish();
  std::string why;
  if (!o.is_valid(&why)) throw InputError(path + ": certify: " + why);
  return cc;
}

verify::CertificationOptions certification_options(const CertifyCase& cc) {
  verify::CertificationOptions co;
  co.paving = cc.options;
  co.margin = cc.margin;
  co.falsification = cc.falsification;
  if (cc.falsification.points > 0 || (cc.margin.enabled && !cc.margin.parameters.empty()))
    co.scenario = falsify_scenario(cc.simulation);
  for (const auto& q : read_requirements(cc.simulation).list) co.requirements.push_back({q.name, q.formula});
  if (cc.simulation.closed_loop) co.max_tilt = cc.simulation.closed_loop->controller.max_tilt;
  return co;
}

}  // namespace qcd::app
