// Falsification (verify/falsify.hpp): a Sobol screen in double, then
// Ipopt descents on the smooth robustness with Jet gradients, re-scored in
// double.
#include "verify/falsify.hpp"

#include "core/bytes.hpp"
#include "core/distributed.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>
#include <numbers>
#include <random>
#include <sstream>

#include <boost/random/sobol.hpp>
#include <ceres/jet.h>
#include <coin/IpIpoptApplication.hpp>
#include <coin/IpTNLP.hpp>

#include "core/closed_loop.hpp"
#include "core/parallel.hpp"
#include "core/timing.hpp"

namespace qcd::verify {

namespace {

using Clock = std::chrono::steady_clock;
constexpr double kInf = std::numeric_limits<double>::infinity();
/// Jet width of one gradient pass; more differentiable dimensions take several passes.
constexpr int kJetWidth = 8;
using Jet = ceres::Jet<double, kJetWidth>;

bool moves_layout(Param p) { return p == Param::l || p == Param::kf || p == Param::km; }

}  // namespace

std::string SearchDimension::name() const {
  switch (kind) {
    case Kind::parameter: return std::string(param_name(param));
    case Kind::initial_offset: return "x0." + std::string(kStateNames[std::size_t(state)]);
    case Kind::gust_heading: return "gust_heading";
  }
  return "?";
}

std::string SearchDimension::unit() const {
  switch (kind) {
    case Kind::parameter: return std::string(param_unit(param));
    case Kind::initial_offset: {
      const bool angle = state == kPhi || state == kTheta || state == kPsi;
      const bool rate = state == kPhiDot || state == kThetaDot || state == kPsiDot;
      const bool speed = state == kXDot || state == kYDot || state == kZDot;
      return angle ? "rad" : rate ? "rad/s" : speed ? "m/s" : "m";
    }
    case Kind::gust_heading: return "deg";
  }
  return "";
}

bool SearchDimension::differentiable() const {
  if (kind == Kind::initial_offset) return true;
  if (kind == Kind::gust_heading) return false;
  switch (param) {
    case Param::m: case Param::Jxx: case Param::Jyy: case Param::Jzz: case Param::Jr: case Param::T_m:
    case Param::s_en: case Param::A_ae: case Param::wind: case Param::ext_phase: case Param::aero_phase:
      return true;
    default:
      return false;
  }
}

bool FalsifyOptions::is_valid(std::string* error) const {
  std::ostringstream why;
  if (requirements.empty()) why << "requirements: none to falsify; ";
  if (space.empty()) why << "space: no dimension to search; ";
  std::vector<std::string> names;
  double jl[3] = {0, 0, 0}, ju[3] = {0, 0, 0};
  bool inertia_box = false;
  const Param inertia[3] = {Param::Jxx, Param::Jyy, Param::Jzz};
  for (int i = 0; i < 3; ++i) jl[i] = ju[i] = vehicle_value(scenario.plant, inertia[i]);
  for (const SearchDimension& d : space) {
    const std::string n = d.name();
    if (std::find(names.begin(), names.end(), n) != names.end()) why << n << ": listed twice; ";
    names.push_back(n);
    if (!std::isfinite(d.lower) || !std::isfinite(d.upper)) {
      why << n << ": bounds must be finite; ";
      continue;
    }
    if (!(d.lower <= d.upper)) why << n << ": empty range, lower " << d.lower << " > upper " << d.upper << "; ";
    if (d.kind == SearchDimension::Kind::initial_offset && (d.state < 0 || d.state >= kStateSize))
      why << "initial offset of an unknown state; ";
    if (d.kind != SearchDimension::Kind::parameter) {
      if (d.kind == SearchDimension::Kind::gust_heading && !scenario.disturbances.gust.enabled)
        why << n << ": the scenario has no gust; ";
      continue;
    }
    const ParamInfo& info = param_info(d.param);
    if (info.home == ParamHome::model_term) why << n << ": not a property of a flight (an identification term); ";
    if (info.sign == ParamSign::positive && !(d.lower > 0.0)) why << n << ": must be > 0, found lower " << d.lower << "; ";
    if (info.sign == ParamSign::nonnegative && d.lower < 0.0) why << n << ": must be >= 0, found lower " << d.lower << "; ";
    if ((d.param == Param::wind || d.param == Param::gust_start) && !scenario.disturbances.gust.enabled &&
        d.upper > d.lower)
      why << n << ": the scenario has no gust; ";
    if (d.param == Param::T_s && scenario.plant.actuator.kind != ActuatorKind::ideal)
      why << n << ": only ideal rotors have a speed lag; ";
    for (int i = 0; i < 3; ++i)
      if (d.param == inertia[i]) {
        jl[i] = d.lower;
        ju[i] = d.upper;
        inertia_box = true;
      }
  }
  if (inertia_box && inertia_box_feasibility({jl[0], jl[1], jl[2]}, {ju[0], ju[1], ju[2]}) == Feasibility::none)
    why << "space: holds no physical vehicle (an inertia triangle inequality Jxx + Jyy >= Jzz, Jyy + Jzz >= Jxx or "
           "Jzz + Jxx >= Jyy fails on all of it); ";
  if (screen < 0) why << "screen must be >= 0; ";
  if (starts < 0) why << "starts must be >= 0; ";
  if (iterations < 1) why << "iterations must be >= 1; ";
  if (max_simulations < 1) why << "max_simulations must be >= 1; ";
  if (!(time_limit > 0.0)) why << "time_limit must be > 0; ";
  if (!(temperature > 0.0)) why << "temperature must be > 0; ";
  if (!(surrogate_layer >= 0.0)) why << "surrogate_layer must be >= 0; ";
  if (threads < 1) why << "threads must be >= 1; ";
  for (const auto& [source, x] : extra_points)
    if (x.size() != space.size()) why << "extra point '" << source << "': " << x.size() << " coordinates for " << space.size() << " dimensions; ";
  std::string e;
  if (!scenario.sim.is_valid(&e)) why << "simulation: " << e << "; ";
  if (!scenario.disturbances.is_valid(&e)) why << "disturbances: " << e << "; ";
  const std::string s = why.str();
  if (error) *error = s.empty() ? "" : s.substr(0, s.size() - 2);
  return s.empty();
}

std::size_t ensure_envelope_requirement(std::vector<NamedRequirement>* list) {
  for (std::size_t r = 0; r < list->size(); ++r)
    if ((*list)[r].name == "envelope") return r;
  NamedRequirement q;
  q.name = "envelope";
  FormulaError error;
  Requirement::parse("always (envelope >= 0)", run_signal_names(true), &q.formula, &error);
  list->push_back(std::move(q));
  return list->size() - 1;
}

std::vector<std::vector<double>> sobol_points(const std::vector<double>& lower, const std::vector<double>& upper,
                                              int count, unsigned long seed) {
  std::vector<std::size_t> free;
  for (std::size_t k = 0; k < lower.size(); ++k)
    if (upper[k] > lower[k]) free.push_back(k);
  std::vector<std::vector<double>> pts;
  if (free.empty() || count <= 0) return pts;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<double> shift(free.size());
  for (double& s : shift) s = unit(rng);
  boost::random::sobol sobol(free.size());
  sobol.discard(free.size());  // skip the origin, the first point of the sequence
  const double span = double(sobol.max() - sobol.min()) + 1.0;
  for (int i = 1; i <= count; ++i) {
    std::vector<double> p = lower;
    for (std::size_t k = 0; k < free.size(); ++k) {
      const double u = std::fmod(double(sobol() - sobol.min()) / span + shift[k], 1.0);
      p[free[k]] = lower[free[k]] + u * (upper[free[k]] - lower[free[k]]);
    }
    pts.push_back(std::move(p));
  }
  return pts;
}

std::vector<double> flown_point(const FalsifyOptions& o, std::vector<double> x) {
  const double h = o.scenario.sim.dt_ctrl / double(std::max(1, o.scenario.sim.substeps));
  for (std::size_t k = 0; k < o.space.size(); ++k)
    if (o.space[k].kind == SearchDimension::Kind::parameter && o.space[k].param == Param::T_m && x[k] > 0.0 && x[k] < h)
      x[k] = 0.0;
  return x;
}

FalsifyScenario scenario_at(const FalsifyOptions& o, const std::vector<double>& x) {
  FalsifyScenario s = o.scenario;
  bool layout = false;
  for (std::size_t k = 0; k < o.space.size(); ++k) {
    const SearchDimension& d = o.space[k];
    switch (d.kind) {
      case SearchDimension::Kind::parameter:
        if (param_info(d.param).home == ParamHome::vehicle) {
          set_vehicle_value(&s.plant, d.param, x[k]);
          layout = layout || moves_layout(d.param);
        } else {
          set_disturbance_value(&s.disturbances, d.param, x[k]);
        }
        break;
      case SearchDimension::Kind::initial_offset:
        s.x0(d.state) += x[k];
        break;
      case SearchDimension::Kind::gust_heading: {
        const double a = x[k] * std::numbers::pi / 180.0;
        s.disturbances.gust.direction = Vec3<double>(std::cos(a), std::sin(a), 0.0);
        break;
      }
    }
  }
  if (layout) refresh_plus_layout(&s.plant);
  return s;
}

bool physical_point(const FalsifyOptions& o, const std::vector<double>& x) {
  const QuadParams p = scenario_at(o, x).plant;
  return physical_inertias(p.Jxx, p.Jyy, p.Jzz);
}

namespace {

/// The columns any requirement reads.
std::vector<char> columns_used(const FalsifyOptions& o) {
  const std::size_t n = run_signal_names(o.envelope.has_value()).size();
  std::vector<char> used(n, 0);
  for (const auto& r : o.requirements) {
    const std::vector<char> u = signals_used(r.formula, n);
    for (std::size_t c = 0; c < n; ++c) used[c] = used[c] || u[c];
  }
  return used;
}

template <class T, class Disturbance, class Observer>
SimResult fly(const FalsifyScenario& s, const QuadParamsTpl<T>& plant, const ControllerConfig<T>& config,
              Disturbance& dist, const Vec12<T>& x0, Observer&& observe) {
  const auto reference = [&](double t) { return to_flight_reference<T>(qcd::evaluate(s.trajectory, t)); };
  return run_closed_loop(plant, config, reference, dist, s.sim, x0, std::forward<Observer>(observe));
}

/// Exact robustness per requirement of a double run at x.
namespace {

std::string point_bytes(const FalsifyPoint& p) {
  ByteWriter w;
  w.put(p.x).put(p.robustness).put(std::int32_t(p.status)).put(p.diverged_at).put(p.source).put(std::int64_t(p.simulation));
  w.put(p.seconds);
  return w.take();
}

FalsifyPoint point_from_bytes(const std::string& bytes) {
  ByteReader r(bytes);
  FalsifyPoint p;
  r.get(p.x);
  r.get(p.robustness);
  p.status = SimStatus(r.get<std::int32_t>());
  r.get(p.diverged_at);
  r.get(p.source);
  p.simulation = long(r.get<std::int64_t>());
  r.get(p.seconds);
  return p;
}

}  // namespace

// `record` (may be null) also receives the run, from the same flight.
FalsifyPoint evaluate_point(const FalsifyOptions& o, const std::vector<double>& requested, const std::vector<char>& used,
                            ClosedLoopRecord* record = nullptr, SimResult* result = nullptr) {
  const std::vector<double> x = flown_point(o, requested);
  const FalsifyScenario s = scenario_at(o, x);
  DisturbanceModel<double> dist(s.disturbances, s.plant);
  SignalRecorder<double> rec(used, o.envelope ? &*o.envelope : nullptr);
  rec.reserve(std::size_t(s.sim.steps()) + 1);
  if (record) record->reserve(std::size_t(s.sim.steps()) + 1);
  const SimResult res = fly<double>(s, s.plant, s.controller, dist, s.x0, [&](const ClosedLoopView<double>& v) {
    rec.add(v);
    if (record) record->add(v);
  });
  if (result) *result = res;
  FalsifyPoint p;
  p.x = x;
  p.status = res.status;
  p.diverged_at = res.diverged_at;
  for (const auto& r : o.requirements) p.robustness.push_back(run_robustness(r.formula, rec.table, res));
  return p;
}

/// The disturbances of a Jet run: DisturbanceModel with the differentiable
/// amplitudes (s_en, A_ae, the gust's peak) taken out and added back here in
/// Jet arithmetic. The drag is linear in the wind, so the gust's part adds to
/// whatever the model keeps (Dryden turbulence, or nothing).
template <class T>
class SearchDisturbance {
 public:
  /// The free amplitudes and phases; a free phase takes its term out of the
  /// model as a free amplitude does.
  struct Free {
    T s_en, a_ae, wind, ext_phase, aero_phase;
    bool s_en_free = false, a_ae_free = false, wind_free = false, ext_phase_free = false, aero_phase_free = false;
  };
  SearchDisturbance(const DisturbanceOptions& options, const QuadParamsTpl<T>& plant, const Free& f)
      : base_(stripped(options, f), plant),
        gust_(options.gust),
        m_(plant.m), jxx_(plant.Jxx), jyy_(plant.Jyy),
        f_(f), free_ext_(f.s_en_free || f.ext_phase_free), free_aero_(f.a_ae_free || f.aero_phase_free),
        free_wind_(f.wind_free && options.gust.enabled),
        base_has_drag_(options.dryden.enabled) {
    direction_ = options.gust.direction.normalized();
  }
  Vec6<T> operator()(double t, const PlantVec<T>& x) const {
    using std::cos;
    using std::sin;
    Vec6<T> d = base_(t, x);
    if (free_ext_) {
      if (f_.ext_phase_free) {
        const Vec6<T> e = external_disturbance<T>(T(t), 1.0, f_.ext_phase);
        for (int c = 0; c < kChannelCount; ++c) d(c) += f_.s_en * e(c);
      } else {
        const Vec6<double> e = external_disturbance<double>(t, 1.0, value_of(f_.ext_phase));
        for (int c = 0; c < kChannelCount; ++c) d(c) += f_.s_en * T(e(c));
      }
    }
    if (free_aero_) {
      const T a = f_.aero_phase_free ? T(sin(T(2.0 * t) + f_.aero_phase))
                                     : T(std::sin(2.0 * t + value_of(f_.aero_phase)));
      for (int c = 0; c < kChannelCount; ++c) d(c) += f_.a_ae * a;
    }
    if (free_wind_) {
      const double shape = gust_speed(t, 1.0, gust_.start, gust_.ramp);
      // r = wind − v; the model already has −v when it keeps a wind source.
      const T wx = f_.wind * T(shape * direction_.x()), wy = f_.wind * T(shape * direction_.y()),
              wz = f_.wind * T(shape * direction_.z());
      const T rx = base_has_drag_ ? wx : wx - x(kXDot);
      const T ry = base_has_drag_ ? wy : wy - x(kYDot);
      const T rz = base_has_drag_ ? wz : wz - x(kZDot);
      const T cw = T(gust_.drag);
      d(kChX) += cw * rx / m_;
      d(kChY) += cw * ry / m_;
      d(kChZ) += cw * rz / m_;
      if (gust_.moment != 0.0) {
        const T cwm = T(gust_.moment);
        const T c = cos(x(kPsi)), s = sin(x(kPsi));
        d(kChTheta) += cwm * (c * rx + s * ry) / jyy_;
        d(kChPhi) -= cwm * (-s * rx + c * ry) / jxx_;
      }
    }
    return d;
  }
  void begin_period(double t) { base_.begin_period(t); }
  Vec12<T> measure(const Vec12<T>& x) { return base_.measure(x); }

 private:
  static DisturbanceOptions stripped(DisturbanceOptions o, const Free& f) {
    if (f.s_en_free || f.ext_phase_free) o.external_scale = 0.0;
    if (f.a_ae_free || f.aero_phase_free) o.aero_amplitude = 0.0;
    if (f.wind_free) o.gust.enabled = false;
    return o;
  }
  DisturbanceModel<T> base_;
  GustOptions gust_;
  T m_, jxx_, jyy_;
  Free f_;
  bool free_ext_, free_aero_, free_wind_, base_has_drag_;
  Vec3<double> direction_;
};

/// One Jet pass: the dimensions `seeded` (indices into the space, at most
/// kJetWidth) carry derivative lanes. Returns the smooth robustness of
/// requirement r as a Jet and the exact robustness of its value parts; false
/// when the run diverged.
bool jet_pass(const FalsifyOptions& o, std::size_t r, const std::vector<double>& requested,
              const std::vector<std::size_t>& seeded, Jet* smooth, double* exact_values) {
  const std::vector<double> x = flown_point(o, requested);
  const FalsifyScenario s = scenario_at(o, x);
  QuadParamsTpl<Jet> plant = s.plant.cast<Jet>();
  Vec12<Jet> x0 = s.x0.cast<Jet>();
  SearchDisturbance<Jet>::Free free{Jet(s.disturbances.external_scale), Jet(s.disturbances.aero_amplitude),
                                    Jet(s.disturbances.gust.peak), Jet(s.disturbances.external_phase),
                                    Jet(s.disturbances.aero_phase)};
  for (std::size_t lane = 0; lane < seeded.size(); ++lane) {
    const std::size_t k = seeded[lane];
    const SearchDimension& d = o.space[k];
    Jet v(x[k], int(lane));
    if (d.kind == SearchDimension::Kind::initial_offset) {
      x0(d.state) = Jet(s.x0(d.state), int(lane));
      continue;
    }
    switch (d.param) {
      case Param::s_en: free.s_en = v; free.s_en_free = true; break;
      case Param::A_ae: free.a_ae = v; free.a_ae_free = true; break;
      case Param::wind: free.wind = v; free.wind_free = true; break;
      case Param::ext_phase: free.ext_phase = v; free.ext_phase_free = true; break;
      case Param::aero_phase: free.aero_phase = v; free.aero_phase_free = true; break;
      default: set_vehicle_value(&plant, d.param, v); break;
    }
  }
  ControllerConfig<Jet> config = s.controller.cast<Jet>();
  if (o.surrogate_layer > 0.0 && config.switching == Switching::sign) {
    config.switching = Switching::tanh;
    config.boundary_layer = Jet(o.surrogate_layer);
  }
  SearchDisturbance<Jet> dist(s.disturbances, plant, free);
  const std::size_t n = run_signal_names(o.envelope.has_value()).size();
  SignalRecorder<Jet> rec(signals_used(o.requirements[r].formula, n), o.envelope ? &*o.envelope : nullptr);
  rec.reserve(std::size_t(s.sim.steps()) + 1);
  const SimResult res = fly<Jet>(s, plant, config, dist, x0, [&](const ClosedLoopView<Jet>& v) { rec.add(v); });
  SignalTable<double> values;
  values.t = rec.table.t;
  values.columns.resize(rec.table.columns.size());
  for (std::size_t c = 0; c < values.columns.size(); ++c)
    for (const Jet& j : rec.table.columns[c]) values.columns[c].push_back(j.a);
  *exact_values = run_robustness(o.requirements[r].formula, values, res);
  if (res.status != SimStatus::ok || rec.table.t.empty()) return false;
  *smooth = o.requirements[r].formula.smooth_robustness(rec.table, o.temperature);
  return std::isfinite(smooth->a);
}

}  // namespace

FalsifyPoint evaluate_at(const FalsifyOptions& o, const std::vector<double>& x) {
  return evaluate_point(o, x, columns_used(o));
}

FalsifyPoint evaluate_and_record_at(const FalsifyOptions& o, const std::vector<double>& x, ClosedLoopRecord* record,
                                    SimResult* result) {
  return evaluate_point(o, x, columns_used(o), record, result);
}

SimResult record_at(const FalsifyOptions& o, const std::vector<double>& x, ClosedLoopRecord* record) {
  const FalsifyScenario s = scenario_at(o, flown_point(o, x));
  DisturbanceModel<double> dist(s.disturbances, s.plant);
  record->reserve(std::size_t(s.sim.steps()) + 1);
  return fly<double>(s, s.plant, s.controller, dist, s.x0, [&](const ClosedLoopView<double>& v) { record->add(v); });
}

bool smooth_robustness_at(const FalsifyOptions& o, std::size_t r, const std::vector<double>& x, double* value,
                          std::vector<double>* gradient, double* exact_value) {
  std::vector<std::size_t> diff;
  for (std::size_t k = 0; k < o.space.size(); ++k)
    if (o.space[k].differentiable() && o.space[k].upper > o.space[k].lower) diff.push_back(k);
  gradient->assign(o.space.size(), 0.0);
  double exact = 0.0;
  if (exact_value) *exact_value = -kInf;
  if (diff.empty()) {
    Jet j;
    const bool ok = jet_pass(o, r, x, {}, &j, &exact);
    if (exact_value) *exact_value = exact;
    if (!ok) return false;
    *value = j.a;
    return true;
  }
  for (std::size_t from = 0; from < diff.size(); from += kJetWidth) {
    const std::vector<std::size_t> chunk(diff.begin() + long(from),
                                         diff.begin() + long(std::min(diff.size(), from + kJetWidth)));
    Jet j;
    const bool ok = jet_pass(o, r, x, chunk, &j, &exact);
    if (exact_value) *exact_value = exact;
    if (!ok) return false;
    *value = j.a;
    for (std::size_t lane = 0; lane < chunk.size(); ++lane) (*gradient)[chunk[lane]] = j.v[long(lane)];
  }
  return true;
}

namespace {

/// Ipopt's view of one descent: minimise f over the unit box (the space's
/// free dimensions scaled to [0, 1]); `eval` gives f and its gradient.
class DescentNlp : public Ipopt::TNLP {
 public:
  using Eval = std::function<bool(const std::vector<double>& u, double* f, std::vector<double>* g)>;
  DescentNlp(std::vector<double> start, Eval eval, std::function<bool()> keep_going)
      : start_(std::move(start)), eval_(std::move(eval)), keep_going_(std::move(keep_going)) {}

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g, Ipopt::Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = Ipopt::Index(start_.size());
    m = 0;
    nnz_jac_g = 0;
    nnz_h_lag = 0;
    index_style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index, Ipopt::Number*,
                       Ipopt::Number*) override {
    for (Ipopt::Index i = 0; i < n; ++i) {
      x_l[i] = 0.0;
      x_u[i] = 1.0;
    }
    return true;
  }
  bool get_starting_point(Ipopt::Index n, bool, Ipopt::Number* x, bool, Ipopt::Number*, Ipopt::Number*, Ipopt::Index,
                          bool, Ipopt::Number*) override {
    for (Ipopt::Index i = 0; i < n; ++i) x[i] = start_[std::size_t(i)];
    return true;
  }
  bool eval_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number& f) override {
    if (!at(n, x)) return false;
    f = f_;
    return true;
  }
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number* g) override {
    if (!at(n, x)) return false;
    for (Ipopt::Index i = 0; i < n; ++i) g[i] = g_[std::size_t(i)];
    return true;
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Number*) override { return true; }
  bool eval_jac_g(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Index, Ipopt::Index*, Ipopt::Index*,
                  Ipopt::Number*) override {
    return true;
  }
  bool intermediate_callback(Ipopt::AlgorithmMode, Ipopt::Index, Ipopt::Number, Ipopt::Number, Ipopt::Number,
                             Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Index,
                             const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    return keep_going_();
  }
  void finalize_solution(Ipopt::SolverReturn, Ipopt::Index n, const Ipopt::Number* x, const Ipopt::Number*,
                         const Ipopt::Number*, Ipopt::Index, const Ipopt::Number*, const Ipopt::Number*, Ipopt::Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    solution_.assign(x, x + n);
    for (double& v : solution_) v = std::clamp(v, 0.0, 1.0);
  }
  const std::vector<double>& solution() const { return solution_; }

 private:
  bool at(Ipopt::Index n, const Ipopt::Number* x) {
    std::vector<double> u(x, x + n);
    for (double& v : u) v = std::clamp(v, 0.0, 1.0);
    if (have_ && u == last_) return ok_;
    last_ = u;
    have_ = true;
    ok_ = eval_(u, &f_, &g_);
    return ok_;
  }
  std::vector<double> start_;
  Eval eval_;
  std::function<bool()> keep_going_;
  std::vector<double> last_, g_, solution_;
  double f_ = 0.0;
  bool have_ = false, ok_ = false;
};

}  // namespace

FalsifySummary falsify(const FalsifyOptions& o) {
  const auto t0 = Clock::now();
  FalsifySummary sum;
  std::string why;
  if (!o.is_valid(&why)) {
    sum.termination = Termination::invalid_options;
    sum.message = "invalid options: " + why;
    return sum;
  }
  const std::size_t nreq = o.requirements.size(), ndim = o.space.size();
  std::vector<double> lower(ndim), upper(ndim), centre(ndim);
  for (std::size_t k = 0; k < ndim; ++k) {
    lower[k] = o.space[k].lower;
    upper[k] = o.space[k].upper;
    centre[k] = 0.5 * (lower[k] + upper[k]);
  }
  const std::vector<char> used = columns_used(o);
  sum.requirements.resize(nreq);
  for (std::size_t r = 0; r < nreq; ++r) {
    sum.requirements[r].name = o.requirements[r].name;
    sum.requirements[r].formula = o.requirements[r].formula.text();
    sum.requirements[r].worst = kInf;
  }
  auto stop = [&] { return o.interrupt && o.interrupt->load(); };
  auto out_of_time = [&] { return seconds_since(t0) > o.time_limit; };
  auto out_of_runs = [&] { return sum.simulations >= o.max_simulations; };
  auto best_so_far = [&] {
    double b = kInf;
    for (const auto& q : sum.requirements) b = std::min(b, q.worst);
    return b;
  };
  auto progress = [&](const std::string& stage) {
    if (o.progress) o.progress({stage, sum.simulations, seconds_since(t0), best_so_far()});
  };
  // Adds a double-scored point; updates the worst per requirement.
  auto record = [&](FalsifyPoint p) {
    p.simulation = ++sum.simulations;
    const std::size_t index = sum.points.size();
    for (std::size_t r = 0; r < nreq; ++r) {
      RequirementOutcome& q = sum.requirements[r];
      const double rho = p.robustness[r];
      if (rho < q.worst) {
        q.worst = rho;
        q.point = index;
      }
      if (rho <= 0.0 && q.first_counterexample_simulation == 0) {
        q.first_counterexample_simulation = p.simulation;
        q.first_counterexample_seconds = p.seconds;
      }
    }
    sum.points.push_back(std::move(p));
  };

  // 1. The screen: the centre, then Sobol points, flown in parallel, kept by index.
  std::vector<std::vector<double>> screen{centre};
  std::vector<std::string> sources{"centre"};
  for (const auto& [source, x] : o.extra_points) {
    screen.push_back(x);
    sources.push_back(source);
  }
  for (auto& p : sobol_points(lower, upper, o.screen, o.seed)) {
    screen.push_back(std::move(p));
    sources.push_back("sobol");
  }
  const long room = std::max<long>(0, o.max_simulations);
  if (long(screen.size()) > room) screen.resize(std::size_t(room));
  // Points at vehicles that cannot exist (the inertia triangle, SPEC §8) are
  // not flown: a counterexample there would prove nothing.
  {
    std::vector<std::vector<double>> kept;
    std::vector<std::string> kept_sources;
    for (std::size_t i = 0; i < screen.size(); ++i)
      if (physical_point(o, screen[i])) {
        kept.push_back(std::move(screen[i]));
        kept_sources.push_back(std::move(sources[i]));
      } else {
        ++sum.skipped_unphysical;
      }
    screen = std::move(kept);
    sources = std::move(kept_sources);
  }
  // The screen's points are the items of a distributed loop (one process,
  // or the ranks of mpirun: the same points, the same bits).
  std::vector<std::optional<FalsifyPoint>> slots(screen.size());
  distributed_for(
      int(screen.size()), o.threads, o.interrupt,
      [&](int i) -> std::optional<std::string> {
        if (stop() || out_of_time()) return std::nullopt;
        FalsifyPoint p = evaluate_point(o, screen[std::size_t(i)], used);
        p.source = sources[std::size_t(i)];
        p.seconds = seconds_since(t0);
        return point_bytes(p);
      },
      [&](int i, const std::string& bytes) { slots[std::size_t(i)] = point_from_bytes(bytes); },
      [&](long done) {
        if (o.progress && (done % 8 == 0 || done == long(screen.size())))
          o.progress({"screen", done, seconds_since(t0), kInf});
      });
  for (auto& s : slots) {
    if (!s) break;  // an interrupted screen keeps its leading, complete part
    record(std::move(*s));
  }
  for (auto& q : sum.requirements) q.screen_best = q.worst;
  progress("screen");

  // 2. Descents per requirement from its best screen points.
  std::vector<std::size_t> diff;
  for (std::size_t k = 0; k < ndim; ++k)
    if (o.space[k].differentiable() && upper[k] > lower[k]) diff.push_back(k);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> ipopt;
  if (!diff.empty() && o.starts > 0) {
    ipopt = IpoptApplicationFactory();
    ipopt->Options()->SetIntegerValue("print_level", 0);
    ipopt->Options()->SetStringValue("sb", "yes");
    ipopt->Options()->SetStringValue("hessian_approximation", "limited-memory");
    ipopt->Options()->SetIntegerValue("max_iter", o.iterations);
    ipopt->Options()->SetNumericValue("tol", 1e-8);
    ipopt->Options()->SetNumericValue("bound_relax_factor", 0.0);
    ipopt->Options()->SetStringValue("honor_original_bounds", "yes");
    if (ipopt->Initialize() != Ipopt::Solve_Succeeded) ipopt = nullptr;
  }
  const std::size_t screened = sum.points.size();
  // The descents to run: per requirement, from its best screen points in
  // order (only the screen decides them).
  struct Descent {
    std::size_t r, from;
  };
  std::vector<Descent> descents;
  for (std::size_t r = 0; r < nreq && Ipopt::IsValid(ipopt); ++r) {
    std::vector<std::size_t> order(screened);
    for (std::size_t i = 0; i < screened; ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return sum.points[a].robustness[r] < sum.points[b].robustness[r];
    });
    if (!order.empty() && !std::isfinite(sum.points[order[0]].robustness[r])) continue;  // already −∞
    int started = 0;
    for (std::size_t oi = 0; oi < order.size() && started < o.starts; ++oi) {
      if (!std::isfinite(sum.points[order[oi]].robustness[r])) continue;
      ++started;
      descents.push_back({r, order[oi]});
    }
  }
  // One descent, its simulations counted from `simulations` (the budget's
  // count when it starts): the Jet passes it used and the points it
  // re-scored in double, not yet recorded.
  struct DescentOutcome {
    long jet_passes = 0;
    std::vector<FalsifyPoint> points;
  };
  const auto descend = [&](const Descent& d, long simulations) {
    DescentOutcome out;
    const std::size_t r = d.r;
    const FalsifyPoint& from = sum.points[d.from];
    const auto over_budget = [&] { return simulations + out.jet_passes >= o.max_simulations; };
    const std::string stage = "descent " + o.requirements[r].name;
    std::vector<double> base = from.x, u0(diff.size());
    for (std::size_t j = 0; j < diff.size(); ++j) u0[j] = (base[diff[j]] - lower[diff[j]]) / (upper[diff[j]] - lower[diff[j]]);
    auto to_x = [&](const std::vector<double>& u) {
      std::vector<double> x = base;
      for (std::size_t j = 0; j < diff.size(); ++j) x[diff[j]] = lower[diff[j]] + u[j] * (upper[diff[j]] - lower[diff[j]]);
      return x;
    };
    // The best point this descent visited by the exact robustness of its Jet runs' values.
    std::vector<double> best_u = u0;
    double best_exact = from.robustness[r];
    bool hit_minus_inf = false;
    // Line searches on a rough robustness can ask for many trial points:
    // a descent gets at most 3 evaluations per iteration.
    int evaluations = 0;
    const int max_evaluations = 3 * o.iterations;
    auto descent_over = [&] {
      return stop() || out_of_time() || over_budget() || hit_minus_inf || evaluations >= max_evaluations;
    };
    DescentNlp::Eval eval = [&](const std::vector<double>& u, double* f, std::vector<double>* g) {
      if (descent_over()) return false;
      const std::vector<double> x = to_x(u);
      if (!physical_point(o, x)) return false;  // Ipopt steps back into the physical part
      ++evaluations;
      std::vector<double> grad;
      double value = 0.0, exact = 0.0;
      out.jet_passes += long((diff.size() + kJetWidth - 1) / kJetWidth);
      // The exact robustness of the Jet run's values picks the best visited point.
      const bool ok = smooth_robustness_at(o, r, x, &value, &grad, &exact);
      if (!ok) {
        // Diverged (or non-finite): the worst possible; keep it, stop this descent.
        best_u = u;
        best_exact = -kInf;
        hit_minus_inf = true;
        return false;
      }
      g->resize(diff.size());
      for (std::size_t j = 0; j < diff.size(); ++j) (*g)[j] = grad[diff[j]] * (upper[diff[j]] - lower[diff[j]]);
      *f = value;
      if (exact < best_exact) {  // re-scored in double below
        best_exact = exact;
        best_u = u;
      }
      if (o.progress) o.progress({stage, simulations + out.jet_passes, seconds_since(t0), best_so_far()});
      return true;
    };
    Ipopt::SmartPtr<DescentNlp> nlp = new DescentNlp(u0, eval, [&] { return !descent_over(); });
    ipopt->OptimizeTNLP(Ipopt::GetRawPtr(nlp));
    // Re-score exactly in double: the best visited point and Ipopt's final one.
    std::vector<std::vector<double>> rescore{to_x(best_u)};
    if (!nlp->solution().empty() && nlp->solution() != best_u) rescore.push_back(to_x(nlp->solution()));
    for (const auto& x : rescore) {
      if (stop() || !physical_point(o, x)) break;
      FalsifyPoint p = evaluate_point(o, x, used);
      p.source = stage;
      p.seconds = seconds_since(t0);
      out.points.push_back(std::move(p));
    }
    return out;
  };
  const auto apply = [&](const Descent& d, DescentOutcome&& out) {
    sum.simulations += out.jet_passes;
    sum.jet_simulations += out.jet_passes;
    ++sum.requirements[d.r].descents;
    for (FalsifyPoint& p : out.points) record(std::move(p));
  };
  // Under mpirun the descents run at once on the ranks (one Ipopt per
  // process), each counted as if it started right after the screen. Taken
  // in order, a descent whose budget checks could not have fired at its
  // true start (that start plus its Jet passes below the budget) is exactly
  // the one the sequential loop runs; one that could is run again from its
  // true start. In one process the loop runs them in order.
  std::vector<std::optional<DescentOutcome>> ahead(descents.size());
  const long after_screen = sum.simulations;
  if (distributed_size() > 1 && !descents.empty()) {
    distributed_for(
        int(descents.size()), 1, o.interrupt,
        [&](int i) -> std::optional<std::string> {
          if (stop() || out_of_time()) return std::nullopt;
          const DescentOutcome d = descend(descents[std::size_t(i)], after_screen);
          ByteWriter w;
          w.put(std::int64_t(d.jet_passes)).put(std::uint64_t(d.points.size()));
          for (const FalsifyPoint& p : d.points) w.put(point_bytes(p));
          return w.take();
        },
        [&](int i, const std::string& bytes) {
          ByteReader r(bytes);
          DescentOutcome d;
          d.jet_passes = long(r.get<std::int64_t>());
          d.points.resize(r.get<std::uint64_t>());
          for (FalsifyPoint& p : d.points) p = point_from_bytes(r.get<std::string>());
          ahead[std::size_t(i)] = std::move(d);
        });
  }
  for (std::size_t i = 0; i < descents.size(); ++i) {
    // A requirement's next start waits for a budget left (as it always did).
    if (stop() || out_of_time() || out_of_runs()) {
      const std::size_t r = descents[i].r;
      while (i + 1 < descents.size() && descents[i + 1].r == r) ++i;
      continue;
    }
    if (ahead[i] && sum.simulations + ahead[i]->jet_passes < o.max_simulations) {
      apply(descents[i], std::move(*ahead[i]));
    } else {
      apply(descents[i], descend(descents[i], sum.simulations));
    }
  }
  if (stop()) {
    sum.termination = Termination::interrupted;
    sum.message = "interrupted: the best found so far";
  } else if (out_of_time() || out_of_runs()) {
    sum.termination = Termination::out_of_budget;
    sum.message = out_of_time() ? "time limit reached" : "simulation budget reached";
  } else {
    sum.termination = Termination::completed;
    sum.message = "screen and descents finished";
  }
  for (auto& q : sum.requirements) q.counterexample = q.worst <= 0.0;
  sum.seconds = seconds_since(t0);
  return sum;
}

std::string FalsifySummary::brief_report() const {
  std::ostringstream s;
  if (!is_valid()) return "falsify: " + message + "\n";
  for (const auto& q : requirements) {
    char line[512];
    char number[64];
    std::snprintf(number, sizeof number, "%.6g", q.worst);
    const std::string worst = std::isfinite(q.worst) ? std::string(number) : (q.worst < 0 ? "-inf" : "+inf");
    std::snprintf(line, sizeof line, "%-16s worst robustness %-12s %s\n", q.name.c_str(), worst.c_str(),
                  q.counterexample ? ("COUNTEREXAMPLE (found at simulation " +
                                      std::to_string(q.first_counterexample_simulation) + ")").c_str()
                                   : "holds on every point tried");
    s << line;
  }
  char tail[256];
  std::snprintf(tail, sizeof tail, "%ld simulations (%ld of them Jet passes), %.1f s, %s%s\n", simulations,
                jet_simulations, seconds, std::string(termination_name(termination)).c_str(),
                partial() ? " (PARTIAL)" : "");
  s << tail;
  return s.str();
}

}  // namespace qcd::verify
