#pragma once
/// The bytes of a run's result (SimResult, SPEC §7 metrics) for
/// distributed_for(): what every command that shares its runs between MPI
/// ranks sends back.
#include <array>

#include "core/bytes.hpp"
#include "core/metrics.hpp"
#include "core/simulate.hpp"

namespace qcd {

inline void put_metrics(ByteWriter& w, const ChannelMetrics& m) {
  for (const std::optional<double>* v : {&m.rise_time, &m.overshoot, &m.settling_time, &m.steady_state_error, &m.rmse,
                                         &m.control_effort, &m.chattering, &m.residual_oscillation, &m.peak_time,
                                         &m.signed_peak_deviation})
    w.put(*v);
  w.put(std::int32_t(m.kind));
}

inline void get_metrics(ByteReader& r, ChannelMetrics& m) {
  for (std::optional<double>* v : {&m.rise_time, &m.overshoot, &m.settling_time, &m.steady_state_error, &m.rmse,
                                   &m.control_effort, &m.chattering, &m.residual_oscillation, &m.peak_time,
                                   &m.signed_peak_deviation})
    r.get(*v);
  m.kind = ReferenceKind(r.get<std::int32_t>());
}

template <std::size_t N>
void put_metrics(ByteWriter& w, const std::array<ChannelMetrics, N>& m) {
  for (const ChannelMetrics& c : m) put_metrics(w, c);
}

template <std::size_t N>
void get_metrics(ByteReader& r, std::array<ChannelMetrics, N>& m) {
  for (ChannelMetrics& c : m) get_metrics(r, c);
}

inline void put_result(ByteWriter& w, const SimResult& s) {
  w.put(std::int32_t(s.status)).put(s.diverged_at).put(s.reason).put(char(s.saturated)).put(std::int64_t(s.steps));
  w.put(char(s.interrupted)).put(std::int64_t(s.negative_thrust_steps));
}

inline void get_result(ByteReader& r, SimResult& s) {
  s.status = SimStatus(r.get<std::int32_t>());
  r.get(s.diverged_at);
  r.get(s.reason);
  s.saturated = r.get<char>() != 0;
  s.steps = long(r.get<std::int64_t>());
  s.interrupted = r.get<char>() != 0;
  s.negative_thrust_steps = long(r.get<std::int64_t>());
}

}  // namespace qcd
