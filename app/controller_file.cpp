#include "app/controller_file.hpp"

#include <cmath>
#include <sstream>
#include <tuple>

#include "app/case_file.hpp"
#include "app/errors.hpp"
#include "app/yaml_reader.hpp"

namespace qcd::app {

namespace {

constexpr const char* kChannelList = "phi, theta, psi, z, x, y";

std::string num(double v) { return exact_text(v); }

/// In a controller file (strict) every key is required: a missing one is named.
void need(const YamlReader& r, bool strict, const std::string& key) {
  if (strict && !r.has(key))
    throw InputError(r.where() + ": missing required key '" + key +
                     "' (a controller file carries the whole law that flies, SPEC §14)");
}

void read_channel_gains(const YamlReader& r, bool strict, ChannelGains<double>* g) {
  for (const char* key : {"kp", "ki", "kd", "kf", "lambda", "k", "gamma", "eta", "a", "b"}) need(r, strict, key);
  g->kp = r.positive_number("kp", g->kp, true);
  g->ki = r.positive_number("ki", g->ki, true);
  g->kd = r.positive_number("kd", g->kd);
  const bool has_kf = r.has("kf");
  if (has_kf) g->kf = r.positive_number("kf", true);
  g->lambda = r.positive_number("lambda", g->lambda, true);
  g->k = r.positive_number("k", g->k, true);
  g->gamma = r.positive_number("gamma", g->gamma, true);
  g->eta = r.positive_number("eta", g->eta, true);
  g->a = r.number("a", g->a);
  g->b = r.number("b", g->b);
  if (!(g->a > 0.0 && g->a <= 1.0)) r.fail("a", "an integral order in (0, 1]", num(g->a));
  if (!(g->b > 0.0 && g->b < 1.0)) r.fail("b", "a derivative order in (0, 1)", num(g->b));
  if (!has_kf && r.has("kd")) g->kf = g->kd;  // SPEC §5 default kf = kd
  r.finish();
}

void read_gains(const YamlReader& c, bool strict, ControllerConfig<double>* cfg) {
  need(c, strict, "gains");
  if (!c.has("gains")) return;  // seed Table 2
  if (c.is_scalar("gains")) {
    const std::string name = c.text("gains");
    if (name == "seed" && !strict) return;
    c.fail("gains",
           strict ? "a mapping of channels " + std::string(kChannelList)
                  : "'seed' (Table 2) or a mapping of channels " + std::string(kChannelList) +
                        " (a controller file, DIR/gains.yaml of qcd synthesize or qcd design, carries the whole law "
                        "and is flown with `controller: PATH`, SPEC §14)",
           "'" + name + "'");
  }
  const YamlReader g = c.map("gains");
  // `all:` sets values for every channel first; channel entries override (case files only).
  if (!strict && g.has("all")) {
    const YamlReader all = g.map("all");
    for (int ch = 0; ch < kChannelCount; ++ch) {
      const YamlReader again(all.yaml(), all.file(), all.path());
      read_channel_gains(again, false, &cfg->gains[ch]);  // each copy checks for unknown keys
    }
  }
  for (int ch = 0; ch < kChannelCount; ++ch) {
    const std::string name(kChannelNames[ch]);
    need(g, strict, name);
    if (g.has(name)) read_channel_gains(g.map(name), strict, &cfg->gains[ch]);
  }
  g.finish();
}

void read_fractional(const YamlReader& c, bool strict, FractionalOptions* fr) {
  need(c, strict, "fractional");
  if (!c.has("fractional")) return;
  const YamlReader f = c.map("fractional");
  for (const char* key : {"method", "tolerance", "window", "omega_b", "omega_h", "oustaloup_order", "tustin",
                          "first_order_hold"})
    need(f, strict, key);
  const std::string method = f.text("method", std::string(to_string(fr->method)));
  if (!parse_fractional_method(method, &fr->method))
    f.fail("method", "one of " + std::string(fractional_method_names()), "'" + method + "'");
  fr->tolerance = f.positive_number("tolerance", fr->tolerance);
  fr->window = int(f.integer("window", fr->window, 1, 100000000));
  fr->omega_b = f.positive_number("omega_b", fr->omega_b);
  fr->omega_h = f.positive_number("omega_h", fr->omega_h);
  fr->oustaloup_order = int(f.integer("oustaloup_order", fr->oustaloup_order, 1, 30));
  fr->tustin = f.boolean("tustin", fr->tustin);
  fr->first_order_hold = f.boolean("first_order_hold", fr->first_order_hold);
  std::string why;
  if (!fr->is_valid(&why)) throw InputError(f.where() + ": " + why);
  f.finish();
}

}  // namespace

ControllerConfig<double> read_controller_mapping(const YamlReader& c, const QuadParams* defaults, double* dt_ctrl) {
  const bool strict = defaults == nullptr;
  const std::string type = c.text("type");
  ControllerType t{};
  if (!parse_controller_type(type, &t))
    c.fail("type", "one of open_loop, pfoid_smc_bs, pid_smc, smc_bs", "'" + type + "'");
  ControllerConfig<double> cfg = seed_controller_config(t);
  for (const char* key : {"reaching", "switching", "boundary_layer", "max_tilt", "thrust_floor", "anti_windup",
                          "filter_omega", "dt_ctrl", "nominal_vehicle"})
    need(c, strict, key);
  if (strict && c.is_map("nominal_vehicle")) {
    const YamlReader v = c.map("nominal_vehicle");
    for (const char* key : {"m", "g", "l", "Jxx", "Jyy", "Jzz", "Jr", "kf", "km", "actuator", "rotors", "yaw_per_thrust"})
      need(v, true, key);
  }
  cfg.nominal = c.has("nominal_vehicle") ? read_vehicle(c, "nominal_vehicle") : *defaults;
  read_gains(c, strict, &cfg);
  if (c.has("switching")) {
    const std::string s = c.text("switching");
    if (!parse_switching(s, &cfg.switching)) c.fail("switching", "one of sign, sat, tanh", "'" + s + "'");
  }
  cfg.boundary_layer = c.positive_number("boundary_layer", cfg.boundary_layer);
  if (c.has("reaching")) {
    const std::string s = c.text("reaching");
    if (!parse_reaching(s, &cfg.reaching)) c.fail("reaching", "one of second_order, first_order", "'" + s + "'");
    if (cfg.reaching == Reaching::first_order && t != ControllerType::pfoid_smc_bs)
      c.fail("reaching", "first_order only with type pfoid_smc_bs", "type " + type);
  }
  read_fractional(c, strict, &cfg.fractional);
  cfg.max_tilt = c.positive_number("max_tilt", cfg.max_tilt);
  if (cfg.max_tilt >= M_PI / 2) c.fail("max_tilt", "a tilt limit in rad below pi/2", num(cfg.max_tilt));
  cfg.thrust_floor = c.positive_number("thrust_floor", cfg.thrust_floor);
  if (!(cfg.thrust_floor < 1.0)) c.fail("thrust_floor", "a fraction of g in (0, 1)", num(cfg.thrust_floor));
  cfg.anti_windup = c.boolean("anti_windup", cfg.anti_windup);
  cfg.filter_omega = c.positive_number("filter_omega", cfg.filter_omega);
  if (strict) {
    *dt_ctrl = c.positive_number("dt_ctrl");
    if (*dt_ctrl > 0.1) c.fail("dt_ctrl", "a control period in (0, 0.1] s", num(*dt_ctrl));
  }
  if (!strict && c.has("dt_ctrl"))
    c.fail("dt_ctrl", "the control period at the case's top level (dt_ctrl:), not under controller:");
  c.finish();
  if (t == ControllerType::pfoid_smc_bs) {
    // The operators PFOID-SMC-BS builds: I^a (order −a) and its rate (1 − a) on e,
    // I^(1−b) (order b − 1) and its rate (b) on ė.
    for (int ch = 0; ch < kChannelCount; ++ch) {
      const ChannelGains<double>& g = cfg.gains[ch];
      for (double order : {-g.a, 1.0 - g.a, g.b - 1.0, g.b}) {
        std::string why;
        if (!fractional_order_supported(cfg.fractional.method, order, &why))
          c.fail("gains", "orders a, b the fractional method can realise for channel " + std::string(kChannelNames[ch]),
                 why + " (use fractional.method: gl for a = 1)");
      }
    }
  }
  return cfg;
}

std::string gains_mapping_yaml(const std::array<ChannelGains<double>, kChannelCount>& gains, const std::string& indent) {
  std::ostringstream o;
  for (int c = 0; c < kChannelCount; ++c) {
    const ChannelGains<double>& g = gains[std::size_t(c)];
    o << indent << kChannelNames[std::size_t(c)] << ": {kp: " << num(g.kp) << ", ki: " << num(g.ki) << ", kd: " << num(g.kd)
      << ", kf: " << num(g.kf) << ", lambda: " << num(g.lambda) << ", k: " << num(g.k) << ", gamma: " << num(g.gamma)
      << ", eta: " << num(g.eta) << ", a: " << num(g.a) << ", b: " << num(g.b) << "}\n";
  }
  return o.str();
}

std::string controller_file_yaml(const ControllerFile& file, const std::string& comment) {
  const ControllerConfig<double>& c = file.config;
  if (c.smooth_limits)
    throw std::logic_error("controller_file_yaml: a design run's smooth limits are not a controller that flies");
  std::ostringstream o;
  std::istringstream lines(comment);
  for (std::string line; std::getline(lines, line);) o << "# " << line << "\n";
  o << "# A controller file (SPEC §14): the whole law that flies. Fly it with `controller: <this file>` in a case;\n"
       "# qcd simulate, falsify, montecarlo, export and the Python module fly it exactly as written.\n";
  const FractionalOptions& f = c.fractional;
  o << "controller:\n"
    << "  type: " << to_string(c.type) << "\n"
    << "  reaching: " << to_string(c.reaching) << "\n"
    << "  switching: " << to_string(c.switching) << "\n"
    << "  boundary_layer: " << num(c.boundary_layer) << "\n"
    << "  max_tilt: " << num(c.max_tilt) << "        # rad, the position loop's limit on phi_d and theta_d\n"
    << "  thrust_floor: " << num(c.thrust_floor) << "      # a_g >= thrust_floor * g\n"
    << "  anti_windup: " << (c.anti_windup ? "true" : "false") << "\n"
    << "  filter_omega: " << num(c.filter_omega) << "      # rad/s, the attitude command filter (zeta = 1)\n"
    << "  dt_ctrl: " << num(file.dt_ctrl) << "         # s, the control period\n"
    << "  fractional: {method: " << to_string(f.method) << ", tolerance: " << num(f.tolerance) << ", window: " << f.window
    << ", omega_b: " << num(f.omega_b) << ", omega_h: " << num(f.omega_h) << ", oustaloup_order: " << f.oustaloup_order
    << ", tustin: " << (f.tustin ? "true" : "false") << ", first_order_hold: " << (f.first_order_hold ? "true" : "false")
    << "}\n"
    << "  nominal_vehicle:   # the vehicle the law cancels with, by value\n"
    << vehicle_mapping_yaml(c.nominal, "    ") << "  gains:\n"
    << gains_mapping_yaml(c.gains, "    ");
  if (file.certificate) {
    const CertificateRecord& r = *file.certificate;
    o << "certificate:   # what the certificate written beside this file says, and over which box\n"
      << "  verdict: " << r.verdict << "\n"
      << "  covers: \"" << r.covers << "\"\n"
      << "  T_max: " << (r.t_max ? num(*r.t_max) : std::string("null")) << "\n"
      << "  box:\n";
    for (const UncertaintyRange& u : r.box) o << "    " << u.name << ": [" << num(u.lower) << ", " << num(u.upper) << "]\n";
  }
  return o.str();
}

namespace {

ControllerFile read_from(const YamlReader& root) {
  ControllerFile f;
  f.config = read_controller_mapping(root.map("controller"), nullptr, &f.dt_ctrl);
  if (root.has("certificate")) {
    const YamlReader c = root.map("certificate");
    CertificateRecord r;
    r.verdict = c.text("verdict");
    r.covers = c.text("covers");
    if (!c.node("T_max").IsNull()) r.t_max = c.positive_number("T_max", true);  // node(): a missing key is named
    r.box = read_ranges(c.map("box"));
    c.finish();
    f.certificate = r;
  }
  root.finish();
  return f;
}

}  // namespace

bool same_controller(const ControllerFile& a, const ControllerFile& b, std::string* difference) {
  std::string d;
  const auto eq = [&](const std::string& what, const auto& x, const auto& y) {
    if (d.empty() && !(x == y)) d = what;
  };
  const ControllerConfig<double>&ca = a.config, &cb = b.config;
  eq("type", ca.type, cb.type);
  eq("reaching", ca.reaching, cb.reaching);
  eq("switching", ca.switching, cb.switching);
  eq("boundary_layer", ca.boundary_layer, cb.boundary_layer);
  eq("max_tilt", ca.max_tilt, cb.max_tilt);
  eq("thrust_floor", ca.thrust_floor, cb.thrust_floor);
  eq("anti_windup", ca.anti_windup, cb.anti_windup);
  eq("smooth_limits", ca.smooth_limits, cb.smooth_limits);
  eq("filter_omega", ca.filter_omega, cb.filter_omega);
  eq("dt_ctrl", a.dt_ctrl, b.dt_ctrl);
  const FractionalOptions &fa = ca.fractional, &fb = cb.fractional;
  eq("fractional.method", fa.method, fb.method);
  eq("fractional.tolerance", fa.tolerance, fb.tolerance);
  eq("fractional.window", fa.window, fb.window);
  eq("fractional.omega_b", fa.omega_b, fb.omega_b);
  eq("fractional.omega_h", fa.omega_h, fb.omega_h);
  eq("fractional.oustaloup_order", fa.oustaloup_order, fb.oustaloup_order);
  eq("fractional.tustin", fa.tustin, fb.tustin);
  eq("fractional.first_order_hold", fa.first_order_hold, fb.first_order_hold);
  for (int c = 0; c < kChannelCount; ++c) {
    const ChannelGains<double>&ga = ca.gains[std::size_t(c)], &gb = cb.gains[std::size_t(c)];
    const std::string ch = "gains." + std::string(kChannelNames[std::size_t(c)]) + ".";
    eq(ch + "kp", ga.kp, gb.kp);
    eq(ch + "ki", ga.ki, gb.ki);
    eq(ch + "kd", ga.kd, gb.kd);
    eq(ch + "kf", ga.kf, gb.kf);
    eq(ch + "lambda", ga.lambda, gb.lambda);
    eq(ch + "k", ga.k, gb.k);
    eq(ch + "gamma", ga.gamma, gb.gamma);
    eq(ch + "eta", ga.eta, gb.eta);
    eq(ch + "a", ga.a, gb.a);
    eq(ch + "b", ga.b, gb.b);
  }
  const QuadParams &pa = ca.nominal, &pb = cb.nominal;
  eq("nominal_vehicle.name", pa.name, pb.name);
  eq("nominal_vehicle.source", pa.source, pb.source);
  for (auto [name, x, y] : {std::tuple{"m", pa.m, pb.m}, {"g", pa.g, pb.g}, {"l", pa.l, pb.l}, {"Jxx", pa.Jxx, pb.Jxx},
                            {"Jyy", pa.Jyy, pb.Jyy}, {"Jzz", pa.Jzz, pb.Jzz}, {"Jr", pa.Jr, pb.Jr}, {"kf", pa.kf, pb.kf},
                            {"km", pa.km, pb.km}, {"yaw_per_thrust", pa.layout.yaw_per_thrust, pb.layout.yaw_per_thrust},
                            {"actuator.motor_lag", pa.actuator.motor_lag, pb.actuator.motor_lag},
                            {"actuator.kf", pa.actuator.kf, pb.actuator.kf},
                            {"actuator.omega_max", pa.actuator.omega_max, pb.actuator.omega_max},
                            {"actuator.c0", pa.actuator.c0, pb.actuator.c0}, {"actuator.c1", pa.actuator.c1, pb.actuator.c1},
                            {"actuator.c2", pa.actuator.c2, pb.actuator.c2}})
    eq(std::string("nominal_vehicle.") + name, x, y);
  eq("nominal_vehicle.actuator.kind", pa.actuator.kind, pb.actuator.kind);
  if (pa.actuator.lag() != pb.actuator.lag()) eq("nominal_vehicle.actuator lag", 0, 1);
  for (int i = 0; i < 4; ++i) {
    eq("nominal_vehicle.rotors[" + std::to_string(i) + "].position", pa.layout.rotors[std::size_t(i)].position,
       pb.layout.rotors[std::size_t(i)].position);
    eq("nominal_vehicle.rotors[" + std::to_string(i) + "].spin", pa.layout.rotors[std::size_t(i)].spin,
       pb.layout.rotors[std::size_t(i)].spin);
  }
  eq("certificate", a.certificate.has_value(), b.certificate.has_value());
  if (a.certificate && b.certificate) {
    eq("certificate.verdict", a.certificate->verdict, b.certificate->verdict);
    eq("certificate.covers", a.certificate->covers, b.certificate->covers);
    eq("certificate.T_max", a.certificate->t_max, b.certificate->t_max);
    eq("certificate.box size", a.certificate->box.size(), b.certificate->box.size());
    for (std::size_t i = 0; d.empty() && i < a.certificate->box.size(); ++i) {
      const UncertaintyRange &ra = a.certificate->box[i], &rb = b.certificate->box[i];
      eq("certificate.box." + ra.name, std::tuple{ra.name, ra.lower, ra.upper}, std::tuple{rb.name, rb.lower, rb.upper});
    }
  }
  if (difference) *difference = d;
  return d.empty();
}

ControllerFile read_controller_file(const std::string& path) { return read_from(YamlReader::open(path)); }

ControllerFile parse_controller_file(const std::string& text, const std::string& origin) {
  return read_from(YamlReader::parse(text, origin));
}

}  // namespace qcd::app
