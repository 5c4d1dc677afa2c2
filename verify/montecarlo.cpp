#include "verify/montecarlo.hpp"

#include "core/result_bytes.hpp"
#include "core/distributed.hpp"

#include <chrono>
#include <cmath>
#include <random>
#include <variant>

#include <boost/math/special_functions/beta.hpp>

#include "core/closed_loop.hpp"
#include "core/parallel.hpp"
#include "core/record_metrics.hpp"

namespace qcd::verify {

bool MonteCarloOptions::is_valid(std::string* error) const {
  if (runs < 1) {
    *error = "runs: expected at least 1, found " + std::to_string(runs);
    return false;
  }
  return base.is_valid(error);
}

ProportionInterval clopper_pearson(long failures, long n, double confidence) {
  ProportionInterval p;
  if (n <= 0) return p;
  const double alpha = 1.0 - confidence;
  const double k = double(failures), m = double(n);
  // The lower end is the α/2 quantile of Beta(k, n − k + 1), the upper the
  // 1 − α/2 quantile of Beta(k + 1, n − k).
  p.lower = failures <= 0 ? 0.0 : boost::math::ibeta_inv(k, m - k + 1.0, alpha / 2.0);
  p.upper = failures >= n ? 1.0 : boost::math::ibeta_inv(k + 1.0, m - k, 1.0 - alpha / 2.0);
  return p;
}

long MonteCarloSummary::failures(std::size_t r) const {
  long k = 0;
  for (const MonteCarloRun& run : runs) k += run.fails(r) ? 1 : 0;
  return k;
}

std::vector<std::vector<double>> monte_carlo_points(const MonteCarloOptions& o) {
  std::vector<double> lower, upper;
  for (const SearchDimension& d : o.base.space) {
    lower.push_back(d.lower);
    upper.push_back(d.upper);
  }
  if (o.sampling == Sampling::sobol) {
    // A space whose every dimension is fixed has one point: the campaign
    // flies it `runs` times (sobol_points draws over the free dimensions
    // only, and there are none).
    std::vector<std::vector<double>> points = sobol_points(lower, upper, int(o.runs), o.base.seed);
    if (points.empty()) points.assign(std::size_t(o.runs), lower);
    return points;
  }
  std::mt19937_64 rng(o.base.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<std::vector<double>> points(std::size_t(o.runs), std::vector<double>(lower.size()));
  for (auto& p : points)
    for (std::size_t k = 0; k < p.size(); ++k) p[k] = lower[k] + (upper[k] - lower[k]) * unit(rng);
  return points;
}


namespace {

// What a flown run sends back: its outcome. The point, its physicality and
// the zero robustness of a run not flown every rank sets up itself.
std::string flight_bytes(const MonteCarloRun& run) {
  ByteWriter w;
  w.put(std::int32_t(run.status)).put(run.diverged_at).put(run.robustness);
  put_metrics(w, run.metrics);
  return w.take();
}

void read_flight(const std::string& bytes, MonteCarloRun* run) {
  ByteReader r(bytes);
  run->status = SimStatus(r.get<std::int32_t>());
  r.get(run->diverged_at);
  r.get(run->robustness);
  get_metrics(r, run->metrics);
  run->flown = true;
}

}  // namespace

MonteCarloSummary monte_carlo(const MonteCarloOptions& options) {
  MonteCarloSummary out;
  std::string error;
  if (!options.is_valid(&error)) {
    out.termination = Termination::invalid_options;
    out.message = error;
    return out;
  }
  const auto t0 = std::chrono::steady_clock::now();
  FalsifyOptions o = options.base;
  o.scenario.sim.interrupt = o.interrupt;  // a long run answers Ctrl-C too
  const bool step = std::holds_alternative<StepTrajectory>(o.scenario.trajectory);
  const auto stopped = [&] { return o.interrupt && o.interrupt->load(); };
  const std::vector<std::vector<double>> points = monte_carlo_points(options);
  out.runs.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    MonteCarloRun& run = out.runs[i];
    run.x = flown_point(o, points[i]);
    run.robustness.assign(o.requirements.size(), 0.0);
    run.physical = physical_point(o, run.x);
  }
  // Each run is an item of the distributed loop (one process, or the ranks
  // of mpirun: the same bits); a flown run's outcome travels as bytes, one
  // not flown (unphysical, or the campaign stopped first) as none.
  distributed_for(
      int(points.size()), o.threads, o.interrupt,
      [&](int i) -> std::optional<std::string> {
        MonteCarloRun run = out.runs[std::size_t(i)];
        if (!run.physical || stopped()) return std::string();
        // One flight gives the robustness and the record the metrics are
        // measured on.
        ClosedLoopRecord rec;
        SimResult r;
        const FalsifyPoint p = evaluate_and_record_at(o, run.x, &rec, &r);
        if (r.interrupted || stopped()) return std::nullopt;
        run.status = p.status;
        run.diverged_at = p.diverged_at;
        run.robustness = p.robustness;
        if (r.status == SimStatus::ok) run.metrics = record_metrics(rec, step, options.metrics);
        return flight_bytes(run);
      },
      [&](int i, const std::string& bytes) {
        if (!bytes.empty()) read_flight(bytes, &out.runs[std::size_t(i)]);
      },
      [&](long done) {
        if (options.progress) options.progress(done, long(points.size()));
      });
  for (const MonteCarloRun& run : out.runs) {
    out.flown += run.flown ? 1 : 0;
    out.unphysical += run.physical ? 0 : 1;
  }
  if (stopped()) out.termination = Termination::interrupted;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace qcd::verify
