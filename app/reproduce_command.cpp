// `qcd reproduce`: every seed scenario of cases/paper, the seed's Tables 3
// and 4 cell by cell against our runs, Figs. 4 and 5, the headline claim and
// the deviations of SPEC §9.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <optional>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>

#include <nlohmann/json.hpp>

#include "app/case_file.hpp"
#include "app/closed_loop_case.hpp"
#include "app/reproduce_scenario.hpp"
#include "app/commands.hpp"
#include "app/interrupt.hpp"
#include "app/motor_lag_sweep.hpp"
#include "core/distributed.hpp"
#include "core/result_bytes.hpp"
#include "app/csv.hpp"
#include "app/errors.hpp"
#include "reports/closed_loop_plots.hpp"
#include "reports/document.hpp"
#include "reports/index_page.hpp"
#include "core/timing.hpp"

namespace qcd::app {


namespace {

namespace fs = std::filesystem;

// Channels in the order of the seed's tables.
constexpr int kTableChannels[6] = {kChX, kChY, kChZ, kChPhi, kChTheta, kChPsi};
const double kScales[2] = {1.0, 0.1};

std::atomic<bool>& g_interrupted = interrupt_flag();

struct SeedRow {
  int table = 3;
  std::string metric, controller, condition;
  int uncertainty = 0;
  std::array<double, 6> values{};  // x, y, z, phi, theta, psi
};

double parse_number(const std::string& text, const std::string& where) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used != text.size() || !std::isfinite(v)) throw std::invalid_argument(text);
    return v;
  } catch (const std::exception&) {
    throw InputError(where + ": expected a finite number, found '" + text + "'");
  }
}

// The seed's tables as copied into cases/paper (comment lines start with '#').
std::vector<SeedRow> read_seed_table(const std::string& path, int table) {
  if (!fs::exists(path)) throw InputError(path + ": cannot open file (the seed's table; copy it from the paper's CSVs)");
  const TextCsv csv = read_text_csv(path);
  const std::size_t fields = table == 3 ? 10 : 7;
  if (csv.columns.size() != fields)
    throw InputError(path + ": expected " + std::to_string(fields) + " columns, found " + std::to_string(csv.columns.size()));
  std::vector<SeedRow> rows;
  for (const TextCsv::Row& line : csv.rows) {
    const auto& f = line.fields;
    const std::string where = csv.where(line);
    SeedRow r;
    r.table = table;
    std::size_t first = 1;
    if (table == 3) {
      r.metric = f[0];
      r.controller = f[1];
      r.condition = f[2];
      r.uncertainty = int(parse_number(f[3], where + ": column 'uncertainty'"));
      first = 4;
    } else {
      r.metric = "rmse";
      r.controller = f[0];
      r.condition = "wind";
    }
    for (int c = 0; c < 6; ++c) r.values[c] = parse_number(f[first + c], where);
    rows.push_back(r);
  }
  if (rows.empty()) throw InputError(path + ": no data rows");
  return rows;
}

struct Scenario {
  std::string path;
  Case c;
  ReproductionTag tag;
  std::string controller;  // seed name
  double s_en = 1.0;
  // results
  bool done = false;
  SimResult result;
  std::array<ChannelMetrics, kChannelCount> metrics;
  reports::RunSignals signals;
  double seconds = 0.0;
};

// A seed scenario's case file, checked for its `reproduction` tag.
Scenario load_scenario(const std::string& path) {
  Scenario s;
  s.path = path;
  s.c = load_case(path);
  if (!s.c.closed_loop || !s.c.closed_loop->reproduction)
    throw InputError(path + ": a seed scenario needs a closed-loop controller and a 'reproduction' section");
  s.tag = *s.c.closed_loop->reproduction;
  s.controller = std::string(seed_name(s.c.closed_loop->controller.type));
  s.s_en = s.c.closed_loop->disturbances.external_scale;
  return s;
}

std::optional<double> metric_of(const ChannelMetrics& m, const std::string& name) {
  if (name == "rise_time") return m.rise_time;
  if (name == "overshoot") return m.overshoot;
  if (name == "settling_time") return m.settling_time;
  if (name == "steady_state_error") return m.steady_state_error;
  return m.rmse;
}

bool same_scale(double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(1.0, std::abs(b)); }

const Scenario* find(const std::vector<Scenario>& all, int table, const std::string& controller,
                     const std::string& condition, int uncertainty, double s_en) {
  for (const auto& s : all)
    if (s.tag.table == table && s.controller == controller && s.tag.condition == condition &&
        s.tag.uncertainty == uncertainty && same_scale(s.s_en, s_en))
      return &s;
  return nullptr;
}

std::string fmt(double v) { return reports::format_number(v, 4); }
std::string fmt(const std::optional<double>& v) { return v ? fmt(*v) : std::string("—"); }

std::string scale_tag(double s) { return s == 1.0 ? "1" : "0p1"; }

std::string status_text(const Scenario& s) {
  if (!s.done) return "not run (interrupted)";
  if (s.result.status == SimStatus::diverged) {
    char buf[128];
    std::snprintf(buf, sizeof buf, "DIVERGED at t = %.3f s (%s)", s.result.diverged_at, s.result.reason.c_str());
    return buf;
  }
  return s.result.saturated ? "ok (rotors saturated)" : "ok";
}

// The value reported as ours: null for a run that did not complete (diverged
// or interrupted) and where the metric does not exist for the run.
std::optional<double> ours(const Scenario* s, int channel, const std::string& metric) {
  if (!s || !s->done || s->result.status != SimStatus::ok) return std::nullopt;
  return metric_of(s->metrics[channel], metric);
}

// Sum of the x, y, z RMSEs of a Table 4 row (the aggregate the headline uses).
std::optional<double> position_rmse(const Scenario* s) {
  double sum = 0.0;
  for (int c : {kChX, kChY, kChZ}) {
    const auto v = ours(s, c, "rmse");
    if (!v) return std::nullopt;
    sum += *v;
  }
  return sum;
}

std::string scenario_bytes(const Scenario& s) {
  ByteWriter w;
  w.put(s.seconds);
  put_result(w, s.result);
  put_metrics(w, s.metrics);
  w.put(s.signals.label).put(s.signals.t);
  for (const auto& v : s.signals.output) w.put(v);
  for (const auto& v : s.signals.reference) w.put(v);
  return w.take();
}

void read_scenario(const std::string& bytes, Scenario& s) {
  ByteReader r(bytes);
  r.get(s.seconds);
  get_result(r, s.result);
  get_metrics(r, s.metrics);
  r.get(s.signals.label);
  r.get(s.signals.t);
  for (auto& v : s.signals.output) r.get(v);
  for (auto& v : s.signals.reference) r.get(v);
  s.done = true;
}

// The scenarios are the items of a distributed loop (one process, or the
// ranks of mpirun: the same results).
void run_all(std::vector<Scenario>* scenarios, int threads) {
  std::mutex io;
  std::size_t finished = 0;
  const auto start = std::chrono::steady_clock::now();
  const bool alone = distributed_size() == 1;
  distributed_for(
      int(scenarios->size()), threads, &g_interrupted,
      [&](int i) -> std::optional<std::string> {
        if (g_interrupted.load()) return std::nullopt;
        Scenario s = (*scenarios)[std::size_t(i)];
        const auto t0 = std::chrono::steady_clock::now();
        s.c.sim.interrupt = &g_interrupted;  // Ctrl-C inside a run, not only between runs (issue 19)
        ClosedLoopOutcome out = run_closed_loop_case(s.c);
        if (out.result.interrupted) return std::nullopt;  // not run (interrupted)
        s.seconds = seconds_since(t0);
        s.result = out.result;
        s.metrics = out.metrics;
        const reports::RunSignals full = run_signals(out.record, s.controller);
        // keep the figures light: every 10th sample
        s.signals = {};
        s.signals.label = full.label;
        for (std::size_t k = 0; k < full.t.size(); k += 10) {
          s.signals.t.push_back(full.t[k]);
          for (int c = 0; c < 6; ++c) {
            s.signals.output[c].push_back(full.output[c][k]);
            s.signals.reference[c].push_back(full.reference[c][k]);
          }
        }
        s.done = true;
        if (alone) {
          std::lock_guard<std::mutex> lock(io);
          std::fprintf(stderr, "qcd reproduce: [%zu/%zu] %s: %s (%.2f s; %.1f s elapsed)\n", ++finished,
                       scenarios->size(), s.c.name.c_str(), status_text(s).c_str(), s.seconds, seconds_since(start));
        }
        return scenario_bytes(s);
      },
      [&](int i, const std::string& bytes) { read_scenario(bytes, (*scenarios)[std::size_t(i)]); },
      [&](long done) {
        if (!alone)
          std::fprintf(stderr, "qcd reproduce: [%ld/%zu] runs finished on %d ranks (%.1f s elapsed)\n", done,
                       scenarios->size(), distributed_size(), seconds_since(start));
      });
}

std::vector<std::string> deviations() {
  return {
      "z is up instead of the seed's z down; the physics is the same.",
      "The seed's y equation (eq. 3, 'ÿ = g − …') is a typo; ÿ follows the standard model.",
      "b3 = 1/Jzz (uψ is a torque); the seed writes l/Jzz.",
      "km = 7.5e-7 N·m·s²: the seed's 7.5e-5 would make the yaw torque 100× the usual ratio to thrust.",
      "The seed's fractional terms k^a_i z and k^b_d z̈ are realised as in SPEC §5 (I^a e Riemann–Liouville, D^b e "
      "Caputo from ė, their time derivatives in the control law); its k_d^b is kd.",
      "The seed's Table 5 values (λ = 20, k = 2.26 … against Table 2's λ = 2, k = 20) cannot both be the gains used; "
      "these runs use Table 2, and both are checked by the verifier.",
      "Gust shape (1−cos, 3 m/s along +x+y, 1 s ramp), drag coefficient c_w = 0.3 N·s/m (no wind moment: c_wm = 0), "
      "and the helix's radius (1 m), rate (0.5 rad/s) and climb (0.1 m/s) are not given in the seed; they are this "
      "project's choices.",
      "The seed's plant has no actuator dynamics; the reproduction applies thrust as commanded (speed lag only in "
      "Omega-bar). With a physical motor lag the seed's gains limit-cycle in x and y: see 'With a motor lag'.",
  };
}

}  // namespace

nlohmann::json reproduce_scenario(const std::string& case_path, ClosedLoopOutcome* run,
                                  const std::atomic<bool>* interrupt) {
  const fs::path dir = fs::path(case_path).parent_path();
  Scenario s = load_scenario(case_path);
  const auto table = read_seed_table(
      (dir / (s.tag.table == 3 ? "table3_trajectory1.csv" : "table4_rmse_helix.csv")).string(), s.tag.table);
  s.c.sim.interrupt = interrupt;
  *run = run_closed_loop_case(s.c);
  s.done = !run->result.interrupted;
  s.result = run->result;
  s.metrics = run->metrics;
  nlohmann::json cells = nlohmann::json::array();
  for (const SeedRow& r : table) {
    if (r.controller != s.controller || r.condition != s.tag.condition || r.uncertainty != s.tag.uncertainty) continue;
    for (int k = 0; k < 6; ++k) {
      const auto v = ours(&s, kTableChannels[k], r.metric);
      cells.push_back({{"channel", std::string(kChannelNames[kTableChannels[k]])},
                       {"metric", r.metric},
                       {"seed", r.values[k]},
                       {"ours", v ? nlohmann::json(*v) : nlohmann::json(nullptr)},
                       {"difference", v ? nlohmann::json(*v - r.values[k]) : nlohmann::json(nullptr)}});
    }
  }
  return {{"case", case_path},
          {"table", s.tag.table},
          {"scenario", s.tag.table == 3 ? "trajectory1" : "trajectory2"},
          {"controller", s.controller},
          {"condition", s.tag.condition},
          {"uncertainty", s.tag.uncertainty},
          {"s_en", s.s_en},
          {"status", status_text(s)},
          {"cells", cells}};
}

int run_reproduce(const std::string& out_dir_arg, const std::string& cases_arg, int threads, bool plots) {
  // Locate the seed's case files: --cases, else cases/paper under the working
  // directory, else the source tree the binary was built from.
  std::string cases_dir = cases_arg;
  if (cases_dir.empty()) {
    cases_dir = "cases/paper";
#ifdef QCD_SOURCE_DIR
    if (!fs::is_directory(cases_dir)) cases_dir = std::string(QCD_SOURCE_DIR) + "/cases/paper";
#endif
  }
  if (!fs::is_directory(cases_dir))
    throw InputError("--cases: expected a folder of seed case files (cases/paper), found '" + cases_dir + "'");
  if (threads < 1) throw InputError("--threads: expected an integer from 1 to 64, found " + std::to_string(threads));

  // Load and validate everything before any run or output.
  const auto table3 = read_seed_table((fs::path(cases_dir) / "table3_trajectory1.csv").string(), 3);
  const auto table4 = read_seed_table((fs::path(cases_dir) / "table4_rmse_helix.csv").string(), 4);
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(cases_dir))
    if (e.path().extension() == ".yaml") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  std::vector<Scenario> scenarios;
  for (const auto& f : files) {
    Scenario s = load_scenario(f);
    if (find(scenarios, s.tag.table, s.controller, s.tag.condition, s.tag.uncertainty, s.s_en))
      throw InputError(f + ": key 'reproduction': a second case for the same table cell set and s_en");
    scenarios.push_back(std::move(s));
  }
  if (scenarios.empty()) throw InputError(cases_dir + ": no case files (*.yaml)");
  ensure_output_dir(out_dir_arg);  // before the runs, not after them

  const auto t0 = std::chrono::steady_clock::now();
  SigintScope sigint;  // the whole command, its figures included
  std::fprintf(stderr, "qcd reproduce: %zu scenarios from %s on %d threads\n", scenarios.size(), cases_dir.c_str(),
               threads);
  run_all(&scenarios, threads);
  // The motor-lag sweep (SPEC §9 item 8): trajectory 1 with every disturbance
  // off isolates the lag; the helix keeps its wind at s_en = 0.1.
  std::vector<LagSweepGroup> groups(2);
  groups[0].name = "trajectory 1, disturbances off";
  groups[0].note = "Trajectory 1 (step to (1, 1, 1) m, 15 s), nominal vehicle, with the aerodynamic, sensor, external "
                   "and wind terms all off, so that only the plant's lag differs between the rows.";
  groups[1].name = "helix, wind, s_en = 0.1";
  groups[1].note = "Trajectory 2 (the helix, 50 s) with its seed disturbances at s_en = 0.1 and the gust from 25 s, "
                   "as in Table 4.";
  for (const char* ctrl : {"PFOIDSMCBS", "SMCBS", "PIDSMC"}) {
    if (const Scenario* s = find(scenarios, 3, ctrl, "nominal", 0, 0.1))
      groups[0].cases.emplace_back(ctrl, without_disturbances(s->c));
    if (const Scenario* s = find(scenarios, 4, ctrl, "wind", 0, 0.1)) groups[1].cases.emplace_back(ctrl, s->c);
  }
  const LagSweep sweep = g_interrupted.load() ? LagSweep{} : run_motor_lag_sweep(groups, kMotorLagGrid, threads);
  const double wall = seconds_since(t0);
  const bool interrupted = g_interrupted.load();

  // reproduction.json: one row per seed cell and per s_en (SPEC §10).
  nlohmann::json rows = nlohmann::json::array();
  for (double s_en : kScales) {
    for (const auto* table : {&table3, &table4}) {
      for (const SeedRow& r : *table) {
        const Scenario* s = find(scenarios, r.table, r.controller, r.condition, r.uncertainty, s_en);
        for (int k = 0; k < 6; ++k) {
          const auto v = ours(s, kTableChannels[k], r.metric);
          rows.push_back({{"table", r.table},
                          {"scenario", r.table == 3 ? "trajectory1" : "trajectory2"},
                          {"controller", r.controller},
                          {"condition", r.condition},
                          {"uncertainty", r.uncertainty},
                          {"s_en", s_en},
                          {"channel", std::string(kChannelNames[kTableChannels[k]])},
                          {"metric", r.metric},
                          {"seed", r.values[k]},
                          {"ours", v ? nlohmann::json(*v) : nlohmann::json(nullptr)}});
        }
      }
    }
  }

  // The report.
  const fs::path out_dir(out_dir_arg);
  reports::Document doc("Reproduction of Kumar & Dewan, \"Control the Quadcopter using Hybrid Controller under the "
                        "Disturbed Environment\"");
  {
    // The verdict first (issue 19): how many of the seed's published cells we
    // reproduce, by a plain count — within 10 % of the seed's value.
    std::size_t with_ours = 0, within = 0;
    for (const auto& row : rows) {
      if (row["ours"].is_null()) continue;
      ++with_ours;
      const double seed = row["seed"].get<double>(), our = row["ours"].get<double>();
      within += std::abs(our - seed) <= 0.1 * std::abs(seed);
    }
    std::size_t diverged = 0;
    for (const auto& sc : scenarios) diverged += sc.done && sc.result.status == SimStatus::diverged;
    doc.paragraph("Verdict: the seed's tables are reproduced in part — of its " + std::to_string(rows.size()) +
                  " published cells (at both disturbance scales s_en), " + std::to_string(with_ours) +
                  " have a value of ours beside them and " + std::to_string(within) +
                  " of those are within 10 % of the seed's; " + std::to_string(diverged) + " of " +
                  std::to_string(scenarios.size()) +
                  " runs diverged. What this reproduction does differently from the seed, where the seed's "
                  "equations or magnitudes are garbled or missing, is listed under the SPEC section 9 deviations below.");
  }
  {
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "%zu scenarios (cases/paper) run with the controllers, disturbances and metrics of SPEC sections 3-7, "
                  "on %s in %.1f s. Every number below is what these runs measured; the seed's values are "
                  "from its Tables 3 and 4. Differences are ours minus the seed's.%s",
                  scenarios.size(),
                  (distributed_size() > 1 ? std::to_string(distributed_size()) + " MPI ranks × " + std::to_string(threads) + " threads"
                                          : std::to_string(threads) + " threads").c_str(),
                  wall, interrupted ? " INTERRUPTED: runs marked 'not run' are missing." : "");
    doc.paragraph(buf);
  }
  doc.paragraph(
      "How the metrics are defined (SPEC section 7): settling time is the last time the error leaves the 2 % band, "
      "counted from t = 0; overshoot is percent of the step for x, y, z and, for the attitude channels of trajectory 1, "
      "the peak absolute deviation from level flight in rad (the seed prints signed values; ours are magnitudes); "
      "rise time does not exist for a channel regulated about 0 (shown as —). On trajectory 1 the attitude channels "
      "are scored about level flight (reference 0) with the band 2 % of the 1 m step; on the helix each channel against "
      "its own reference (for roll and pitch the position loop's filtered attitude command). A run that diverged has "
      "no metrics (— in the tables, null in reproduction.json).");

  doc.paragraph(
      "The plant of these tables is the seed's (SPEC section 2, section 9 item 8): ideal rotors whose thrust and "
      "torques act as commanded, with only the rotor speeds that enter Omega-bar lagged (speed lag T_s = 20 ms). "
      "The section 'With a motor lag' flies the same gains with the thrust itself lagged.");
  doc.heading(1, "Runs");
  {
    std::vector<std::vector<std::string>> t;
    for (const auto& s : scenarios) {
      std::vector<std::string> row{s.c.name, s.controller, s.tag.condition, std::to_string(s.tag.uncertainty), fmt(s.s_en),
                                   status_text(s)};
      for (int ch : {kChX, kChY, kChZ})
        row.push_back(s.done && s.result.status == SimStatus::ok ? fmt(s.metrics[ch].residual_oscillation) : "—");
      row.push_back(s.done ? std::to_string(s.result.negative_thrust_steps) : "—");
      row.push_back(s.done ? fmt(s.seconds) : "—");
      t.push_back(row);
    }
    doc.table({"case", "controller", "condition", "mass change %", "s_en", "status", "resid. x (m)", "resid. y (m)",
               "resid. z (m)", "negative-thrust steps", "wall s"},
              t);
    doc.paragraph("Residual oscillation (resid.): the peak-to-peak tracking error over the last 3 s of the run; a limit "
                  "cycle shows here even where the mean error is small. Negative-thrust steps: control steps at which "
                  "the controller asked some rotor for a negative thrust, which the seed's ideal rotors apply as "
                  "commanded (a physical rotor cannot).");
  }

  // Headline claim.
  doc.heading(1, "The seed's headline claim");
  doc.paragraph(
      "The seed states that PFOID-SMC-BS's RMSE on trajectory 2 is 27.9 % below SMC-BS's and 31.7 % below PID-SMC's, "
      "without saying how the channels are combined. We compare the sum of the x, y, z RMSEs (m) and list every "
      "channel. Applied to the seed's own Table 4 this aggregate gives the reductions in the first row.");
  {
    auto seed_sum = [&](const std::string& ctrl) {
      for (const auto& r : table4)
        if (r.controller == ctrl) return r.values[0] + r.values[1] + r.values[2];
      return std::nan("");
    };
    auto reduction = [](std::optional<double> mine, std::optional<double> other) -> std::string {
      if (!mine || !other || *other == 0.0) return "— (a run is missing or diverged)";
      return fmt(100.0 * (1.0 - *mine / *other)) + " %";
    };
    std::vector<std::vector<std::string>> t;
    t.push_back({"seed Table 4", "27.9 % (claimed); " + fmt(100 * (1 - seed_sum("PFOIDSMCBS") / seed_sum("SMCBS"))) +
                                     " % from its table",
                 "31.7 % (claimed); " + fmt(100 * (1 - seed_sum("PFOIDSMCBS") / seed_sum("PIDSMC"))) + " % from its table"});
    for (double s_en : kScales) {
      const auto p = position_rmse(find(scenarios, 4, "PFOIDSMCBS", "wind", 0, s_en));
      const auto sm = position_rmse(find(scenarios, 4, "SMCBS", "wind", 0, s_en));
      const auto pid = position_rmse(find(scenarios, 4, "PIDSMC", "wind", 0, s_en));
      t.push_back({"ours, s_en = " + fmt(s_en), reduction(p, sm), reduction(p, pid)});
    }
    doc.table({"", "PFOID-SMC-BS below SMC-BS", "PFOID-SMC-BS below PID-SMC"}, t);
    std::vector<std::vector<std::string>> per;
    for (double s_en : kScales)
      for (int k = 0; k < 6; ++k) {
        const int ch = kTableChannels[k];
        const auto p = ours(find(scenarios, 4, "PFOIDSMCBS", "wind", 0, s_en), ch, "rmse");
        const auto sm = ours(find(scenarios, 4, "SMCBS", "wind", 0, s_en), ch, "rmse");
        const auto pid = ours(find(scenarios, 4, "PIDSMC", "wind", 0, s_en), ch, "rmse");
        per.push_back({fmt(s_en), std::string(kChannelNames[ch]), fmt(p), fmt(sm), fmt(pid), reduction(p, sm),
                       reduction(p, pid)});
      }
    doc.table({"s_en", "channel", "RMSE PFOID-SMC-BS", "RMSE SMC-BS", "RMSE PID-SMC", "below SMC-BS", "below PID-SMC"}, per);
  }

  auto cell = [](double seed, const std::optional<double>& mine) {
    if (!mine) return fmt(seed) + " / —";
    return fmt(seed) + " / " + fmt(*mine) + " (" + (*mine - seed >= 0 ? "+" : "") + fmt(*mine - seed) + ")";
  };
  for (double s_en : kScales) {
    doc.heading(1, "Table 3 (trajectory 1), s_en = " + fmt(s_en) + ": seed / ours (difference)");
    std::vector<std::vector<std::string>> t;
    for (const SeedRow& r : table3) {
      const Scenario* s = find(scenarios, 3, r.controller, r.condition, r.uncertainty, s_en);
      std::vector<std::string> row{r.metric, r.controller, r.condition, std::to_string(r.uncertainty)};
      for (int k = 0; k < 6; ++k) row.push_back(cell(r.values[k], ours(s, kTableChannels[k], r.metric)));
      if (s && s->done && s->result.status == SimStatus::diverged) row.back() += " [run diverged]";
      t.push_back(row);
    }
    doc.table({"metric", "controller", "condition", "mass %", "x", "y", "z", "phi", "theta", "psi"}, t);
    doc.heading(1, "Table 4 (trajectory 2, RMSE), s_en = " + fmt(s_en) + ": seed / ours (difference)");
    std::vector<std::vector<std::string>> t4;
    for (const SeedRow& r : table4) {
      const Scenario* s = find(scenarios, 4, r.controller, r.condition, r.uncertainty, s_en);
      std::vector<std::string> row{r.controller};
      for (int k = 0; k < 6; ++k) row.push_back(cell(r.values[k], ours(s, kTableChannels[k], "rmse")));
      if (s && s->done && s->result.status == SimStatus::diverged) row.back() += " [run diverged]";
      t4.push_back(row);
    }
    doc.table({"controller", "x", "y", "z", "phi", "theta", "psi"}, t4);
  }

  // Figures like the seed's Figs. 4 and 5: the three controllers per channel.
  std::vector<std::string> notes;
  if (!plots) remove_stale_figures((out_dir / "figures").string());
  if (plots) {
    doc.heading(1, "Figures");
    struct Figure {
      int table;
      std::string condition, title, prefix;
    };
    const Figure figures[] = {{3, "nominal", "Trajectory 1, no wind", "fig4_nominal"},
                              {3, "wind", "Trajectory 1, gust from 8 s (cf. seed Fig. 4)", "fig4_wind"},
                              {4, "wind", "Trajectory 2, helix, gust from 25 s (cf. seed Fig. 5)", "fig5_helix"}};
    for (double s_en : kScales)
      for (const Figure& f : figures) {
        std::vector<reports::RunSignals> runs;
        reports::RunSignals reference;  // from the trajectory on the whole horizon, not from a run
        for (const char* ctrl : {"PFOIDSMCBS", "SMCBS", "PIDSMC"}) {
          const Scenario* s = find(scenarios, f.table, ctrl, f.condition, 0, s_en);
          if (s && reference.t.empty() && s->c.closed_loop) {
            const ReferenceTrajectory& trajectory = s->c.closed_loop->trajectory;
            reference = reports::sampled_reference(s->c.sim.duration, 2001, [&](double t) {
              const Reference r = qcd::evaluate(trajectory, t);
              return std::array<double, 3>{r.pos(2), r.pos(0), r.pos(1)};
            });
          }
          if (s && s->done) {
            runs.push_back(s->signals);
            if (s->result.status == SimStatus::diverged) runs.back().label += " (diverged)";
          }
        }
        const std::string prefix = f.prefix + "_sen" + scale_tag(s_en);
        const auto written = reports::plot_comparison(runs, (out_dir / "figures").string(), prefix,
                                                      f.title + ", s_en = " + fmt(s_en), &notes, &reference);
        for (const auto& w : written) doc.image("figures/" + w, f.title + ", s_en = " + fmt(s_en) + ". " + reports::figure_caption(w) + ".");
      }
    if (!notes.empty()) doc.bullets(notes);
  }

  if (!sweep.runs.empty()) {
    std::vector<std::string> lag_notes;
    report_motor_lag_sweep(sweep, out_dir, plots, &doc, &lag_notes);
    if (!lag_notes.empty()) doc.bullets(lag_notes);
  }

  doc.heading(1, "Deviations from the seed (SPEC section 9)");
  doc.bullets(deviations());

  write_file_atomic((out_dir / "reproduction.json").string(), rows.dump(2) + "\n");
  if (!sweep.runs.empty()) write_file_atomic((out_dir / "motor_lag.json").string(), motor_lag_json(sweep).dump(2) + "\n");
  doc.navigation(reports::report_navigation(out_dir.string()));
  write_file_atomic((out_dir / "report.md").string(), doc.markdown());
  write_file_atomic((out_dir / "index.html").string(), doc.html());
  std::printf("qcd reproduce: %zu scenarios, %zu table cells; wrote %s/reproduction.json, report.md, index.html%s\n",
              scenarios.size(), rows.size(), out_dir.string().c_str(), interrupted ? " (interrupted: partial)" : "");
  return kExitOk;
}

}  // namespace qcd::app
