#pragma once
/// The signals a requirement (SPEC §11) is evaluated on, read off a
/// closed-loop run as it flies: the trajectory.csv columns of SPEC §10 and
/// the derived `tilt` = acos(cφ·cθ), `pos_err` = |p − p_ref| and `envelope`
/// (the signed distance to the boundary of X × U, in units of each range's
/// half-width: 1 at the centre, 0 on the boundary, negative outside; only
/// ranges with lower < upper count; the inputs both as applied and as
/// commanded).
///
/// Templated on the scalar: a Jet run gives the smooth robustness's
/// gradient. Where a derived signal is not differentiable (tilt and pos_err
/// at exactly 0, their minimum) its derivative is taken as 0 there.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "core/closed_loop.hpp"
#include "core/requirements.hpp"
#include "core/simulate.hpp"
#include "core/state_envelope.hpp"

namespace qcd {

/// SPEC §10's closed-loop trajectory.csv columns, in order.
inline std::vector<std::string> closed_loop_signal_names() {
  std::vector<std::string> cols{"t"};
  for (auto n : kStateNames) cols.emplace_back(n);
  for (auto n : kInputNames) cols.emplace_back(n);
  for (int i = 1; i <= 4; ++i) cols.push_back("omega_" + std::to_string(i));
  for (auto n : kChannelNames) {
    const std::string c(n);
    for (const char* suffix : {"_ref", "_err", "_s", "_s_dot"}) cols.push_back(c + suffix);
  }
  for (auto n : kInputNames) cols.push_back(std::string(n) + "_cmd");  // the controller's u before mixing
  return cols;
}
inline constexpr std::size_t kClosedLoopSignalCount = 1 + 12 + 4 + 4 + 4 * 6 + 4;

/// The trajectory.csv columns, then tilt, pos_err and (with an envelope) envelope.
inline std::vector<std::string> run_signal_names(bool with_envelope) {
  std::vector<std::string> names = closed_loop_signal_names();
  names.push_back("tilt");
  names.push_back("pos_err");
  if (with_envelope) names.push_back("envelope");
  return names;
}

/// Which columns a requirement reads (size `count`).
inline std::vector<char> signals_used(const Requirement& r, std::size_t count) {
  std::vector<char> used(count, 0);
  for (const Requirement::Node& n : r.nodes())
    if (n.signal >= 0 && std::size_t(n.signal) < count) used[std::size_t(n.signal)] = 1;
  return used;
}

/// The tilt acos(cφ·cθ) (0, with derivative 0, when level).
template <class T>
T tilt_of(const T& phi, const T& theta) {
  using std::acos;
  using std::cos;
  const T c = cos(phi) * cos(theta);
  if (value_of(c) >= 1.0) return T(0.0);
  if (value_of(c) <= -1.0) return T(std::numbers::pi);
  return acos(c);
}

/// |e| of a position error (0, with derivative 0, at 0).
template <class T>
T norm_of(const T& ex, const T& ey, const T& ez) {
  using std::sqrt;
  const T e2 = ex * ex + ey * ey + ez * ez;
  if (!(value_of(e2) > 0.0)) return T(0.0);
  return sqrt(e2);
}

/// The signed, half-width-scaled distance of (x, u, u_cmd) to the boundary of
/// X × U: u the applied inputs [u_z, u_φ, u_θ, u_ψ] (after motor lag and
/// clamping), u_cmd the controller's commands (trajectory.csv's u_*_cmd),
/// both measured against U — a command outside U with the applied input
/// inside (saturation, lag) leaves the envelope too.
template <class T>
T envelope_distance(const Vec12<T>& x, const Vec4<T>& u, const Vec4<T>& u_cmd, const StateEnvelope& env) {
  using std::abs;
  T d = T(std::numeric_limits<double>::infinity());
  const auto side = [&](const T& v, double lo, double hi) {
    if (!(lo < hi)) return;
    const double mid = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
    const T di = (T(half) - abs(v - T(mid))) / T(half);
    if (value_of(di) < value_of(d)) d = di;
  };
  for (std::size_t i = 0; i < 12; ++i) side(x(long(i)), env.lower[i], env.upper[i]);
  for (std::size_t i = 0; i < 4; ++i) side(u(long(i)), env.input_lower[i], env.input_upper[i]);
  for (std::size_t i = 0; i < 4; ++i) side(u_cmd(long(i)), env.input_lower[i], env.input_upper[i]);
  return d;
}

/// Column `c` of run_signal_names() at one control instant.
template <class T>
T run_signal(const ClosedLoopView<T>& v, std::size_t c, const StateEnvelope* env) {
  const std::size_t base = kClosedLoopSignalCount;
  if (c == 0) return T(v.step.t);
  if (c < 13) return v.step.state(long(c - 1));
  if (c < 17) return v.step.rotors.inputs(long(c - 13));
  if (c < 21) return v.step.rotors.speeds(long(c - 17));
  if (c < 45) {
    const ChannelTelemetry<T>& ch = v.channels[(c - 21) / 4];
    switch ((c - 21) % 4) {
      case 0: return ch.ref;
      case 1: return ch.err;
      case 2: return ch.s;
      default: return ch.s_dot;
    }
  }
  if (c < base) return v.step.command(long(c - 45));
  if (c == base) return tilt_of(v.step.state(kPhi), v.step.state(kTheta));
  if (c == base + 1) return norm_of(v.channels[kChX].err, v.channels[kChY].err, v.channels[kChZ].err);
  const Vec12<T> x = v.step.state.template head<12>();
  return envelope_distance(x, Vec4<T>(v.step.rotors.inputs), Vec4<T>(v.step.command), *env);
}

/// Records the columns `used` of a run (the others stay empty) as a SignalTable.
template <class T>
struct SignalRecorder {
  std::vector<char> used;
  const StateEnvelope* envelope = nullptr;
  SignalTable<T> table;

  SignalRecorder(std::vector<char> used_columns, const StateEnvelope* env) : used(std::move(used_columns)), envelope(env) {
    table.columns.resize(used.size());
  }
  void reserve(std::size_t n) {
    table.t.reserve(n);
    for (std::size_t c = 0; c < used.size(); ++c)
      if (used[c]) table.columns[c].reserve(n);
  }
  void add(const ClosedLoopView<T>& v) {
    table.t.push_back(v.step.t);
    for (std::size_t c = 0; c < used.size(); ++c)
      if (used[c]) table.columns[c].push_back(run_signal(v, c, envelope));
  }
};

/// SPEC §11's robustness of a run: the exact robustness of the recorded
/// signals, except that a diverged run keeps a value only for a requirement
/// whose whole horizon it flew and satisfied; otherwise −inf.
inline double run_robustness(const Requirement& r, const SignalTable<double>& table, const SimResult& result) {
  double rho = table.t.size() > 0 ? r.robustness(table) : -std::numeric_limits<double>::infinity();
  if (result.status == SimStatus::diverged && !(r.horizon() <= result.diverged_at - 1e-12 && rho > 0.0))
    rho = -std::numeric_limits<double>::infinity();
  return rho;
}

}  // namespace qcd
