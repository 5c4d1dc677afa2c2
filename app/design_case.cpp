#include "app/design_case.hpp"

#include "app/closed_loop_case.hpp"
#include "app/errors.hpp"
#include "app/falsify_case.hpp"
#include "app/synthesize_case.hpp"
#include "app/yaml_reader.hpp"

namespace qcd::app {

DesignCase load_design_case(const std::string& path) {
  DesignCase dc;
  dc.path = path;
  dc.certify = load_certify_case(path);
  const Case& c = dc.certify.simulation;
  dc.name = c.name;
  require_section(c, "scenarios", "the synthesis's closed-loop runs");
  loop::DesignLoopOptions& o = dc.options;
  o.certification = certification_options(dc.certify);
  if (!o.certification.scenario) o.certification.scenario = falsify_scenario(c);
  o.synthesis = read_synthesis(c);
  if (c.has_section("design")) {
    const YamlReader d = case_section(c, "design");
    const std::string form = d.text("form", "energy");
    if (form == "energy") o.form = loop::LoopForm::energy;
    else if (form == "seed") o.form = loop::LoopForm::seed;
    else d.fail("form", "energy or seed", "'" + form + "'");
    o.margin = d.positive_number("margin", o.margin, true);
    o.max_rounds = int(d.integer("max_rounds", o.max_rounds, 1, 50));
    o.envelope_growth = d.positive_number("envelope_growth", o.envelope_growth);
    if (!(o.envelope_growth > 1.0)) d.fail("envelope_growth", "a factor > 1", exact_text(o.envelope_growth));
    o.requirement_weight = d.positive_number("requirement_weight", o.requirement_weight, true);
    o.settle_target = d.positive_number("settle_target", o.settle_target);
    if (!(o.settle_target <= 1.0)) d.fail("settle_target", "a fraction of the band in (0, 1]", exact_text(o.settle_target));
    d.finish();
  }
  std::string why;
  if (!o.is_valid(&why)) throw InputError(path + ": design: " + why);
  return dc;
}

}  // namespace qcd::app
