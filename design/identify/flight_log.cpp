// The flight log: segments, the sensor-noise estimate, and the logged
// commands delayed and lagged.
#include <algorithm>
#include <cmath>

#include "design/identify/internal.hpp"
#include "design/robust_stats.hpp"

namespace qcd::design {

bool FlightLog::is_valid(std::string* error) const {
  auto fail = [&](const std::string& m) { if (error) *error = m; return false; };
  const std::size_t n = t.size();
  if (n < 2) return fail("the log holds " + std::to_string(n) + " samples, need at least 2");
  if (gyro.size() != n || specific_force_z.size() != n || command.size() != n)
    return fail("the log's signals have different lengths");
  for (std::size_t k = 0; k < n; ++k) {
    if (!std::isfinite(t[k]) || !gyro[k].allFinite() || !std::isfinite(specific_force_z[k]) || !command[k].allFinite())
      return fail("sample " + std::to_string(k) + " holds a non-finite value");
    if (k > 0 && !(t[k] > t[k - 1]))
      return fail("time must increase strictly: sample " + std::to_string(k) + " has t = " + std::to_string(t[k]) +
                  " after " + std::to_string(t[k - 1]));
  }
  return true;
}

double median_step(const FlightLog& log) {
  std::vector<double> dt;
  dt.reserve(log.size());
  for (std::size_t k = 1; k < log.size(); ++k) dt.push_back(log.t[k] - log.t[k - 1]);
  if (dt.empty()) return 0.0;
  std::nth_element(dt.begin(), dt.begin() + dt.size() / 2, dt.end());
  return dt[dt.size() / 2];
}

JoinedLogs join_logs(const std::vector<LogInput>& logs) {
  JoinedLogs j;
  for (std::size_t k = 0; k < logs.size(); ++k) {
    const FlightLog& l = logs[k].log;
    // Log 0 keeps its times (one log is joined to itself bit for bit).
    const double offset = k == 0 || l.t.empty() || j.log.t.empty() ? 0.0 : j.log.t.back() + kJoinGap - l.t.front();
    j.offset.push_back(offset);
    j.first_sample.push_back(j.log.t.size());
    for (std::size_t i = 0; i < l.size(); ++i) j.log.t.push_back(l.t[i] + offset);
    j.log.gyro.insert(j.log.gyro.end(), l.gyro.begin(), l.gyro.end());
    j.log.specific_force_z.insert(j.log.specific_force_z.end(), l.specific_force_z.begin(), l.specific_force_z.end());
    j.log.command.insert(j.log.command.end(), l.command.begin(), l.command.end());
    std::vector<std::pair<double, double>> w = logs[k].windows;
    if (w.empty() && !l.t.empty()) w.emplace_back(l.t.front(), l.t.back());
    for (const auto& [a, b] : w) {
      j.windows.emplace_back(a + offset, b + offset);
      j.log_of_window.push_back(int(k));
    }
  }
  return j;
}

std::vector<Segment> cut_segments(const FlightLog& log, const IdentificationOptions& opt) {
  std::vector<Segment> out;
  const std::size_t n = log.size();
  if (n < 2) return out;
  const double gap = opt.gap_factor * median_step(log);
  std::vector<std::pair<double, double>> windows = opt.windows;
  if (windows.empty()) windows.emplace_back(log.t.front(), log.t.back());
  auto motors_on = [&](std::size_t k) { return log.command[k].maxCoeff() > 0.0; };
  for (int w = 0; w < int(windows.size()); ++w) {
    const auto [t0, t1] = windows[w];
    std::size_t k = std::lower_bound(log.t.begin(), log.t.end(), t0) - log.t.begin();
    while (k < n && log.t[k] <= t1) {
      if (!motors_on(k)) { ++k; continue; }
      // A run: consecutive samples with motors on and no gap.
      std::size_t e = k + 1;
      while (e < n && log.t[e] <= t1 && motors_on(e) && log.t[e] - log.t[e - 1] <= gap) ++e;
      const double length = log.t[e - 1] - log.t[k];
      const int pieces = std::max(1, int(std::lround(length / opt.segment_length)));
      std::size_t b = k;
      for (int i = 1; i <= pieces; ++i) {
        const double t_end = log.t[k] + length * i / pieces;
        std::size_t s = b;
        if (i == pieces) {
          s = e;
        } else {
          while (s < e && log.t[s] < t_end) ++s;
        }
        if (s - b >= std::size_t(opt.min_segment_samples)) out.push_back({b, s, w});
        b = s;
      }
      k = e;
    }
  }
  return out;
}

double estimate_noise_sigma(const std::vector<std::vector<double>>& pieces) {
  std::vector<double> d2;
  for (const auto& x : pieces)
    for (std::size_t k = 1; k + 1 < x.size(); ++k) d2.push_back(x[k + 1] - 2.0 * x[k] + x[k - 1]);
  if (d2.empty()) return 0.0;
  return detail::normal_mad(&d2) / std::sqrt(6.0);
}

namespace identify_detail {

std::vector<Vec4<double>> delayed_commands(const FlightLog& log, double delay, std::size_t lo, std::size_t hi) {
  std::vector<Vec4<double>> u = log.command;
  for (std::size_t k = lo; k < std::min(hi, log.size()); ++k) u[k] = delayed_command(log, k, delay);
  return u;
}
std::vector<Vec4<double>> lagged_commands(const FlightLog& log, const std::vector<Vec4<double>>& u, double time_constant,
                                          double gap, std::size_t lo, std::size_t hi) {
  std::vector<Vec4<double>> a(log.size(), Vec4<double>::Zero());
  for (std::size_t k = lo; k < std::min(hi, log.size()); ++k) {
    if (k == lo || lag_restarts_at(log, k, gap)) {
      a[k] = u[k];
      continue;
    }
    const double alpha = std::exp(-(log.t[k] - log.t[k - 1]) / time_constant);
    a[k] = u[k - 1] + alpha * (a[k - 1] - u[k - 1]);
  }
  return a;
}
std::vector<RateSample> local_rate_derivatives(const FlightLog& log, const std::vector<Segment>& segments, int half) {
  std::vector<RateSample> out;
  const std::size_t h = std::size_t(half);
  for (const auto& s : segments) {
    for (std::size_t k = s.begin; k < s.end; ++k) {
      const std::size_t lo = k >= s.begin + h ? k - h : s.begin;
      const std::size_t hi = std::min(k + h + 1, s.end);
      if (hi - lo < 5) continue;
      double tm_mean = 0.0;
      Vec3<double> w_mean = Vec3<double>::Zero();
      for (std::size_t j = lo; j < hi; ++j) { tm_mean += log.t[j]; w_mean += log.gyro[j]; }
      tm_mean /= double(hi - lo);
      w_mean /= double(hi - lo);
      double stt = 0.0;
      Vec3<double> stw = Vec3<double>::Zero();
      for (std::size_t j = lo; j < hi; ++j) {
        stt += (log.t[j] - tm_mean) * (log.t[j] - tm_mean);
        stw += (log.t[j] - tm_mean) * (log.gyro[j] - w_mean);
      }
      const Vec3<double> wd = stw / stt;
      out.push_back({k, w_mean + wd * (log.t[k] - tm_mean), wd});
    }
  }
  return out;
}

std::vector<Vec4<double>> lagged_commands(const FlightLog& log, double time_constant, double gap, double delay) {
  return lagged_commands(log, delayed_commands(log, delay), time_constant, gap);
}

}  // namespace identify_detail

}  // namespace qcd::design
