#include "app/closed_loop_case.hpp"

#include <cmath>
#include <filesystem>

#include "app/case_file.hpp"
#include "app/csv.hpp"
#include "app/errors.hpp"
#include "app/yaml_reader.hpp"
#include "core/metrics_stream.hpp"
#include "core/record_metrics.hpp"
#include "core/run_signals.hpp"

namespace qcd::app {

namespace {

ControllerConfig<double> read_controller(const YamlReader& root, const QuadParams& plant, const ControllerFile* file) {
  if (file) return file->config;  // `controller: PATH`: the whole law, as written (SPEC §14)
  if (root.is_scalar("controller")) {  // `controller: pfoid_smc_bs`: the seed's gains and settings
    ControllerType t{};
    if (!parse_controller_type(root.text("controller"), &t))
      root.fail("controller", "one of open_loop, pfoid_smc_bs, pid_smc, smc_bs", "'" + root.text("controller") + "'");
    ControllerConfig<double> cfg = seed_controller_config(t);
    cfg.nominal = plant;
    return cfg;
  }
  return read_controller_mapping(root.map("controller"), &plant, nullptr);
}

Vec3<double> read_vec3(const YamlReader& r, const std::string& key, const Vec3<double>& fallback) {
  if (!r.has(key)) return fallback;
  const std::vector<double> v = r.numbers(key, 3);
  return Vec3<double>(v[0], v[1], v[2]);
}

ReferenceTrajectory read_trajectory(const YamlReader& root, const std::string& base_dir) {
  if (!root.has("trajectory")) throw InputError(root.where() + ": a closed-loop case needs a 'trajectory' section");
  const YamlReader t = root.map("trajectory");
  const std::string type = t.text("type");
  if (type == "step") {
    const Vec3<double> from = read_vec3(t, "from", Vec3<double>::Zero());
    const Vec3<double> to = read_vec3(t, "to", Vec3<double>(1.0, 1.0, 1.0));
    const double smoothing = t.positive_number("smoothing_time", 0.0, true);
    const double psi = t.number("psi", 0.0);
    t.finish();
    return StepTrajectory(from, to, smoothing, psi);
  }
  if (type == "helix") {
    const double r = t.positive_number("radius", 1.0);
    const double w = t.number("omega", 0.5);
    const double vz = t.number("climb_rate", 0.1);
    const double psi = t.number("psi", 0.0);
    t.finish();
    return HelixTrajectory(r, w, vz, psi);
  }
  if (type == "spline") {
    const std::string file = read_existing_file(t, "csv", base_dir);
    SplineEnd end = SplineEnd::natural;
    const std::string e = t.text("end", "natural");
    if (e == "natural") end = SplineEnd::natural;
    else if (e == "not_a_knot") end = SplineEnd::not_a_knot;
    else if (e == "clamped") end = SplineEnd::clamped;
    else t.fail("end", "one of natural, not_a_knot, clamped", "'" + e + "'");
    t.finish();
    const CsvTable table = read_csv(file, {"t", "x", "y", "z"});
    std::vector<Vec3<double>> pos;
    std::vector<double> psi;
    const auto tx = table.column("x"), ty = table.column("y"), tz = table.column("z");
    for (std::size_t i = 0; i < tx.size(); ++i) pos.emplace_back(tx[i], ty[i], tz[i]);
    bool has_psi = false;
    for (const auto& col : table.columns) has_psi = has_psi || col == "psi";
    if (has_psi) psi = table.column("psi");
    try {
      return SplineTrajectory(table.column("t"), pos, psi, end);
    } catch (const std::invalid_argument& ex) {
      throw InputError(file + ": " + ex.what());
    }
  }
  t.fail("type", "one of step, helix, spline", "'" + type + "'");
}

DisturbanceOptions read_disturbances(const YamlReader& root) {
  DisturbanceOptions d;
  if (!root.has("disturbances")) {  // a case without the section is undisturbed
    d.aero_amplitude = d.sensor_amplitude = d.external_scale = 0.0;
    return d;
  }
  const YamlReader r = root.map("disturbances");
  d.aero_amplitude = r.positive_number("aero_amplitude", d.aero_amplitude, true);
  d.sensor_amplitude = r.positive_number("sensor_amplitude", d.sensor_amplitude, true);
  d.external_scale = r.positive_number("external_scale", d.external_scale, true);
  d.external_phase = r.number("external_phase", d.external_phase);
  d.aero_phase = r.number("aero_phase", d.aero_phase);
  d.seed = std::uint64_t(r.integer("seed", long(d.seed), 0, 2147483647L));
  if (r.has("gust")) {
    const YamlReader g = r.map("gust");
    d.gust.enabled = g.boolean("enabled", true);
    d.gust.peak = g.positive_number("peak", d.gust.peak, true);
    d.gust.start = g.positive_number("start", d.gust.start, true);
    d.gust.ramp = g.positive_number("ramp", d.gust.ramp);
    d.gust.direction = read_vec3(g, "direction", d.gust.direction);
    if (d.gust.direction.norm() == 0.0) g.fail("direction", "a nonzero vector", "[0, 0, 0]");
    d.gust.drag = g.positive_number("drag", d.gust.drag, true);
    d.gust.moment = g.positive_number("moment", d.gust.moment, true);
    g.finish();
  }
  if (r.has("dryden")) {
    const YamlReader g = r.map("dryden");
    d.dryden.enabled = g.boolean("enabled", true);
    d.dryden.altitude = g.positive_number("altitude", d.dryden.altitude);
    d.dryden.wind_at_6m = g.positive_number("wind_at_6m", d.dryden.wind_at_6m, true);
    d.dryden.airspeed = g.positive_number("airspeed", d.dryden.airspeed, true);
    d.dryden.direction = read_vec3(g, "direction", d.dryden.direction);
    g.finish();
  }
  if (r.has("measurement_sigma")) {
    if (r.is_sequence("measurement_sigma")) {
      const std::vector<double> v = r.numbers("measurement_sigma", 12);
      for (int i = 0; i < 12; ++i) {
        if (v[std::size_t(i)] < 0) r.fail("measurement_sigma", "nonnegative standard deviations", std::to_string(v[std::size_t(i)]));
        d.measurement_sigma[std::size_t(i)] = v[std::size_t(i)];
      }
    } else {
      const YamlReader s = r.map("measurement_sigma");
      for (int i = 0; i < kStateSize; ++i)
        d.measurement_sigma[std::size_t(i)] = s.positive_number(std::string(kStateNames[i]), 0.0, true);
      s.finish();
    }
  }
  r.finish();
  std::string why;
  if (!d.is_valid(&why)) throw InputError(r.where() + ": " + why);
  return d;
}

std::optional<ReproductionTag> read_reproduction(const YamlReader& root) {
  if (!root.has("reproduction")) return std::nullopt;
  const YamlReader r = root.map("reproduction");
  ReproductionTag tag;
  tag.table = int(r.integer("table", 3, 3, 4));
  tag.scenario = r.text("scenario", tag.table == 3 ? "trajectory1" : "trajectory2");
  tag.condition = r.text("condition", "nominal");
  if (tag.condition != "nominal" && tag.condition != "wind")
    r.fail("condition", "nominal or wind", "'" + tag.condition + "'");
  tag.uncertainty = int(r.integer("uncertainty", 0, -100, 100));
  r.finish();
  return tag;
}

}  // namespace

ClosedLoopSpec read_closed_loop(const YamlReader& root, const QuadParams& plant, double dt_ctrl,
                                const std::string& base_dir, const ControllerFile* file) {
  ClosedLoopSpec spec;
  spec.controller = read_controller(root, plant, file);
  if (file) spec.file = *file;
  spec.trajectory = read_trajectory(root, base_dir);
  spec.disturbances = read_disturbances(root);
  spec.reproduction = read_reproduction(root);
  const std::string warning = boundary_layer_warning(spec.controller, dt_ctrl);
  if (!warning.empty()) spec.warnings.push_back(root.where("controller") + ": warning: " + warning);
  // Metrics (SPEC §7): for the step trajectory the attitude channels are
  // scored as regulation about level flight (their reference at rest is 0),
  // with the band 2 % of the largest translational step; otherwise each
  // channel against its own reference.
  if (const auto* step = std::get_if<StepTrajectory>(&spec.trajectory)) {
    spec.metrics.regulation_scale = (step->to() - step->from()).cwiseAbs().maxCoeff();
  }
  return spec;
}

namespace {

/// One run of the case in double, every control instant to `observe`.
template <class Observer>
SimResult run_case(const Case& c, Observer&& observe) {
  const ClosedLoopSpec& spec = *c.closed_loop;
  DisturbanceModel<double> disturbance(spec.disturbances, c.vehicle);
  const auto reference = [&](double t) { return to_flight_reference(evaluate(spec.trajectory, t)); };
  return run_closed_loop(c.vehicle, spec.controller, reference, disturbance, c.sim, c.initial_state,
                         std::forward<Observer>(observe));
}

/// How channel `ch` is measured (SPEC §7): on a step trajectory φ and θ are
/// held level (regulated against 0); every other channel against its reference.
struct ChannelMeasure {
  MetricOptions options;
  bool level = false;
};
ChannelMeasure channel_measure(const ClosedLoopSpec& spec, int ch) {
  ChannelMeasure m{spec.metrics, std::holds_alternative<StepTrajectory>(spec.trajectory) && (ch == kChPhi || ch == kChTheta)};
  if (m.level) m.options.kind = ReferenceKind::regulation;
  return m;
}

}  // namespace

ClosedLoopOutcome run_closed_loop_case(const Case& c) {
  const ClosedLoopSpec& spec = *c.closed_loop;
  ClosedLoopOutcome out;
  out.record.reserve(std::size_t(c.sim.steps()) + 1);
  out.result = run_case(c, [&](const ClosedLoopView<double>& v) { out.record.add(v); });
  out.metrics = record_metrics(out.record, std::holds_alternative<StepTrajectory>(spec.trajectory), spec.metrics);
  return out;
}

StreamedOutcome stream_closed_loop_case(const Case& c, const std::function<void(const ClosedLoopView<double>&)>& observe) {
  const ClosedLoopSpec& spec = *c.closed_loop;
  std::array<ChannelMeasure, kChannelCount> measure;
  std::vector<ChannelMetricsStream> streams;
  for (int ch = 0; ch < kChannelCount; ++ch) {
    measure[ch] = channel_measure(spec, ch);
    streams.emplace_back(measure[ch].options, true);
  }
  const auto reference_of = [&](const ClosedLoopView<double>& v, int ch) { return measure[ch].level ? 0.0 : v.channels[ch].ref; };
  StreamedOutcome out;
  out.result = run_case(c, [&](const ClosedLoopView<double>& v) {
    observe(v);
    for (int ch = 0; ch < kChannelCount; ++ch) streams[ch].first(v.step.t, reference_of(v, ch), v.step.state(kChannelState[ch]));
  });
  if (out.result.status != SimStatus::ok || out.result.interrupted || streams[0].samples() < 2) return out;
  // The second pass: the same run again (deterministic: same case, same seeds, same bits).
  const SimResult again = run_case(c, [&](const ClosedLoopView<double>& v) {
    for (int ch = 0; ch < kChannelCount; ++ch)
      streams[ch].second(v.step.t, reference_of(v, ch), v.step.state(kChannelState[ch]), v.channels[ch].u);
  });
  if (again.interrupted) {
    out.result.interrupted = true;
    return out;
  }
  if (again.status != out.result.status || again.steps != out.result.steps)
    throw std::logic_error("stream_closed_loop_case: the second run of " + c.name + " differs from the first");
  for (int ch = 0; ch < kChannelCount; ++ch) out.metrics[ch] = streams[ch].result();
  out.metrics_valid = true;
  return out;
}

std::string plant_description(const QuadParams& p) {
  char buf[200];
  if (!p.actuator.thrust_lagged())
    std::snprintf(buf, sizeof buf, "ideal rotors, thrust as commanded, speed lag T_s = %.4g s (Omega-bar only)",
                  p.actuator.speed_lag);
  else
    std::snprintf(buf, sizeof buf, "%s rotors, motor lag T_m = %.4g s (thrust lagged)",
                  std::string(to_string(p.actuator.kind)).c_str(), p.actuator.motor_lag);
  return buf;
}

std::vector<std::string> closed_loop_columns() { return closed_loop_signal_names(); }

void closed_loop_row(const ClosedLoopView<double>& v, std::vector<double>* row) {
  row->clear();
  row->push_back(v.step.t);
  for (int i = 0; i < 12; ++i) row->push_back(v.step.state(i));
  for (int i = 0; i < 4; ++i) row->push_back(v.step.rotors.inputs(i));
  for (int i = 0; i < 4; ++i) row->push_back(v.step.rotors.speeds(i));
  for (int c = 0; c < kChannelCount; ++c) {
    const ChannelTelemetry<double>& ch = v.channels[c];
    row->push_back(ch.ref);
    row->push_back(ch.err);
    row->push_back(ch.s);
    row->push_back(ch.s_dot);
  }
  for (int i = 0; i < 4; ++i) row->push_back(v.step.command(i));
}

std::vector<std::vector<double>> closed_loop_rows(const ClosedLoopRecord& r) {
  std::vector<std::vector<double>> rows;
  rows.reserve(r.size());
  for (std::size_t k = 0; k < r.size(); ++k) {
    std::vector<double> row;
    row.reserve(kClosedLoopSignalCount);
    row.push_back(r.t[k]);
    for (int i = 0; i < 12; ++i) row.push_back(r.state[k](i));
    for (int i = 0; i < 4; ++i) row.push_back(r.inputs[k](i));
    for (int i = 0; i < 4; ++i) row.push_back(r.speeds[k](i));
    for (int c = 0; c < kChannelCount; ++c) {
      row.push_back(r.ref[c][k]);
      row.push_back(r.err[c][k]);
      row.push_back(r.s[c][k]);
      row.push_back(r.s_dot[c][k]);
    }
    for (int i = 0; i < 4; ++i) row.push_back(r.command[k](i));
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace qcd::app
