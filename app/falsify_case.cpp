#include "app/falsify_case.hpp"

#include <tuple>

#include "app/closed_loop_case.hpp"
#include "app/errors.hpp"
#include "app/requirements_case.hpp"
#include "app/yaml_reader.hpp"

namespace qcd::app {

namespace {

using verify::SearchDimension;

std::string space_keys() {
  std::string s;
  for (const ParamInfo& i : kParamRegistry)
    if (i.home != ParamHome::model_term) s += std::string(s.empty() ? "" : ", ") + std::string(i.name);
  return s + ", gust_heading, initial";
}

}  // namespace

std::vector<SearchDimension> read_search_space(const Case& c, const YamlReader& sp) {
  std::vector<SearchDimension> out;
  for (const auto& kv : sp.yaml()) {
    const std::string key = kv.first.as<std::string>();
    if (key == "initial") {
      const YamlReader in = sp.map("initial");
      for (int i = 0; i < kStateSize; ++i) {
        const std::string st(kStateNames[std::size_t(i)]);
        if (!in.has(st)) continue;
        SearchDimension d;
        d.kind = SearchDimension::Kind::initial_offset;
        d.state = i;
        std::tie(d.lower, d.upper) = read_interval(in, st);
        out.push_back(d);
      }
      in.finish();
      continue;
    }
    if (key == "gust_heading") {
      SearchDimension d;
      d.kind = SearchDimension::Kind::gust_heading;
      std::tie(d.lower, d.upper) = read_interval(sp, key);
      if (!c.closed_loop->disturbances.gust.enabled)
        sp.fail(key, "a case with a gust (disturbances.gust)", "no gust");
      out.push_back(d);
      continue;
    }
    const std::optional<Param> p = find_param(key);
    if (!p || param_info(*p).home == ParamHome::model_term)
      sp.fail(key, "a dimension among " + space_keys(), "'" + key + "'");
    SearchDimension d;
    d.param = *p;
    const double nominal = param_info(*p).home == ParamHome::vehicle ? vehicle_value(c.vehicle, *p)
                                                                     : disturbance_value(c.closed_loop->disturbances, *p);
    if (sp.is_map(key) && nominal == 0.0)
      sp.fail(key, "an absolute [lower, upper] (the case's value is 0, so {relative: r} is no range)", "{relative: ...}");
    std::tie(d.lower, d.upper) = read_interval(sp, key, &nominal);
    if ((*p == Param::wind || *p == Param::gust_start) && !c.closed_loop->disturbances.gust.enabled)
      sp.fail(key, "a case with a gust (disturbances.gust)", "no gust");
    const ParamInfo& info = param_info(*p);
    if (info.sign == ParamSign::positive && !(d.lower > 0.0))
      sp.fail(key, "a range with lower > 0", "[" + exact_text(d.lower) + ", " + exact_text(d.upper) + "]");
    if (info.sign == ParamSign::nonnegative && d.lower < 0.0)
      sp.fail(key, "a range with lower >= 0", "[" + exact_text(d.lower) + ", " + exact_text(d.upper) + "]");
    out.push_back(d);
  }
  sp.finish();
  return out;
}

verify::FalsifyScenario falsify_scenario(const Case& c) {
  verify::FalsifyScenario s;
  s.plant = c.vehicle;
  s.controller = c.closed_loop->controller;
  s.trajectory = c.closed_loop->trajectory;
  s.disturbances = c.closed_loop->disturbances;
  s.sim = c.sim;
  s.x0 = c.initial_state;
  return s;
}

FalsifyCase load_falsify_case(const std::string& path) {
  FalsifyCase fc;
  fc.path = path;
  fc.simulation = load_case(path);
  const Case& c = fc.simulation;
  fc.name = c.name;
  require_closed_loop(c, "to falsify");
  require_section(c, "requirements", "what to falsify, SPEC §11");
  require_section(c, "falsification");
  verify::FalsifyOptions& o = fc.options;
  o.scenario = falsify_scenario(c);
  const CaseRequirements req = read_requirements(c);
  for (const auto& q : req.list) o.requirements.push_back({q.name, q.formula});
  o.envelope = req.envelope;

  const YamlReader s = case_section(c, "falsification");
  if (!s.has("space")) s.fail("space", "a mapping of the dimensions to search (" + space_keys() + ")", "nothing");
  o.space = read_search_space(c, s.map("space"));
  if (o.space.empty()) s.fail("space", "at least one dimension (" + space_keys() + ")", "none");
  const bool envelope = s.boolean("envelope", o.envelope.has_value());
  if (envelope && !o.envelope)
    s.fail("envelope", "a case with a state envelope (bound.states) to check", "true without one");
  if (envelope) verify::ensure_envelope_requirement(&o.requirements);
  o.screen = int(s.integer("screen", o.screen, 0, 1'000'000));
  o.starts = int(s.integer("starts", o.starts, 0, 1000));
  o.iterations = int(s.integer("iterations", o.iterations, 1, 10000));
  if (s.has("budget")) {
    const YamlReader b = s.map("budget");
    o.max_simulations = b.integer("simulations", o.max_simulations, 1, 100'000'000L);
    o.time_limit = b.positive_number("seconds", o.time_limit);
    b.finish();
  }
  o.temperature = s.positive_number("temperature", o.temperature);
  o.surrogate_layer = s.positive_number("surrogate_layer", o.surrogate_layer, true);
  o.seed = static_cast<unsigned long>(s.integer("seed", 1, 0, 1L << 62));
  o.threads = int(s.integer("threads", o.threads, 1, 64));
  s.finish();
  std::string why;
  if (!o.is_valid(&why)) throw InputError(path + ": falsification: " + why);
  return fc;
}

}  // namespace qcd::app
