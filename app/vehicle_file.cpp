#include "app/vehicle_file.hpp"

#include <sstream>

#include "app/case_file.hpp"
#include "app/errors.hpp"
#include "app/yaml_reader.hpp"

namespace qcd::app {

namespace {

/// YAML double-quoted text of `s` (names and sources are free text).
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char ch : s) {
    if (ch == '"' || ch == '\\') out += '\\';
    out += ch;
  }
  return out + "\"";
}

}  // namespace

std::string vehicle_mapping_yaml(const QuadParams& p, const std::string& indent) {
  const auto x = [](double v) { return exact_text(v); };
  std::ostringstream y;
  y << indent << "name: " << quoted(p.name) << "\n";
  y << indent << "source: " << quoted(p.source) << "\n";
  y << indent << "m: " << x(p.m) << "\n" << indent << "g: " << x(p.g) << "\n" << indent << "l: " << x(p.l) << "\n";
  y << indent << "Jxx: " << x(p.Jxx) << "\n" << indent << "Jyy: " << x(p.Jyy) << "\n" << indent << "Jzz: " << x(p.Jzz)
    << "\n" << indent << "Jr: " << x(p.Jr) << "\n";
  y << indent << "kf: " << x(p.kf) << "\n" << indent << "km: " << x(p.km) << "\n";
  const ActuatorTpl<double>& a = p.actuator;
  y << indent << "actuator: {kind: " << to_string(a.kind) << ", motor_lag: " << x(a.motor_lag);
  // read_vehicle takes a speed lag only for ideal rotors without a motor lag (SPEC §2).
  if (a.kind == ActuatorKind::ideal && !(a.motor_lag > 0.0)) y << ", speed_lag: " << x(a.speed_lag);
  y << ", omega_max: " << x(a.omega_max) << ", c0: " << x(a.c0) << ", c1: " << x(a.c1) << ", c2: " << x(a.c2) << "}\n";
  y << indent << "rotors:\n";
  for (const auto& r : p.layout.rotors)
    y << indent << "  - {position: [" << x(r.position(0)) << ", " << x(r.position(1)) << ", " << x(r.position(2))
      << "], spin: " << r.spin << "}\n";
  y << indent << "yaw_per_thrust: " << x(p.layout.yaw_per_thrust) << "\n";
  return y.str();
}

bool names_a_file(const std::string& text) {
  const auto ends = [&](const std::string& s) {
    return text.size() >= s.size() && text.compare(text.size() - s.size(), s.size(), s) == 0;
  };
  return ends(".yaml") || ends(".yml") || text.find('/') != std::string::npos;
}

std::vector<UncertaintyRange> read_ranges(const YamlReader& mapping) {
  std::vector<UncertaintyRange> out;
  for (const auto& kv : mapping.yaml()) {
    const std::string key = kv.first.as<std::string>();
    const std::vector<double> v = mapping.numbers(key, 2);
    if (!(v[0] <= v[1]))
      mapping.fail(key, "an interval [lo, hi] with lo <= hi", exact_text(v[0]) + " > " + exact_text(v[1]));
    out.push_back({key, v[0], v[1]});
  }
  mapping.finish();
  return out;
}

VehicleFile read_vehicle_file(const std::string& path) {
  const YamlReader root = YamlReader::open(path);
  VehicleFile f;
  f.path = path;
  f.vehicle = read_vehicle(root, "vehicle");
  if (root.has("uncertainty")) {
    f.uncertainty_where = root.where("uncertainty");
    f.uncertainty = read_ranges(root.map("uncertainty"));
  }
  root.finish();
  return f;
}

}  // namespace qcd::app
