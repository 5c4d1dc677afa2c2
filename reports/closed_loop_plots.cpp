#include "reports/closed_loop_plots.hpp"

#include <filesystem>

#include "reports/gnuplot.hpp"

namespace qcd::reports {

namespace {

constexpr const char* kNames[6] = {"phi", "theta", "psi", "z", "x", "y"};
constexpr const char* kUnits[6] = {"rad", "rad", "rad", "m", "m", "m"};
constexpr const char* kColors[4] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd"};
/// A reference at the edge of the autoscaled range (a step's target) would
/// lie on the frame, hidden: 5 % of the range above and below.
constexpr const char* kRoomAboveAndBelow = "set offsets 0, 0, graph 0.05, graph 0.05\n";

Series series(const std::string& title, const std::vector<double>& x, const std::vector<double>& y,
              const std::string& color = "") {
  Series s;
  s.title = title;
  s.x = x;
  s.y = y;
  s.color = color;
  return decimate(s, 3000);
}

bool render(const Plot& p, const std::string& dir, const std::string& file, std::vector<std::string>* written,
            std::vector<std::string>* notes) {
  std::string err;
  if (render_svg(p, (std::filesystem::path(dir) / file).string(), &err)) {
    written->push_back(file);
    return true;
  }
  if (notes) notes->push_back(file + ": " + err);
  return false;
}

}  // namespace

std::vector<std::string> plot_run(const RunSignals& run, const std::string& dir, std::vector<std::string>* notes) {
  std::vector<std::string> written;
  if (!gnuplot_available()) {
    if (notes) notes->push_back("gnuplot is not installed; plots skipped");
    return written;
  }
  for (int c = 0; c < 6; ++c) {
    Plot p;
    p.title = std::string(kNames[c]) + (c < 3 ? " and its command" : " and its reference");
    p.xlabel = "t (s)";
    p.ylabel = std::string(kNames[c]) + " (" + kUnits[c] + ")";
    p.extra = kRoomAboveAndBelow;
    p.series.push_back(series(kNames[c], run.t, run.output[c], kColors[0]));
    // Drawn as figure_caption says (issue 35): a position's reference black,
    // an attitude's command dashed.
    if (c < 3) {
      Series cmd = series(std::string(kNames[c]) + " command", run.t, run.reference[c], kColors[0]);
      cmd.style = "lines dashtype 2";
      p.series.push_back(cmd);
    } else {
      p.series.push_back(series("reference", run.t, run.reference[c], "#000000"));
    }
    render(p, dir, std::string(kNames[c]) + ".svg", &written, notes);
  }
  {
    Plot p;
    p.title = "inputs";
    p.xlabel = "t (s)";
    p.ylabel = "u_z (N); u_phi, u_theta (N); u_psi (N m)";
    const char* names[4] = {"u_z", "u_phi", "u_theta", "u_psi"};
    for (int i = 0; i < 4; ++i) p.series.push_back(series(names[i], run.t, run.inputs[i], kColors[i]));
    render(p, dir, "inputs.svg", &written, notes);
  }
  {
    Plot p;
    p.title = "sliding variables s";
    p.xlabel = "t (s)";
    p.ylabel = "s";
    for (int c = 0; c < 6; ++c) p.series.push_back(series(std::string("s_") + kNames[c], run.t, run.s[c]));
    render(p, dir, "sliding.svg", &written, notes);
  }
  {
    Plot p;
    p.title = "path";
    p.three_d = true;
    p.xlabel = "x (m)";
    p.ylabel = "y (m)";
    p.zlabel = "z (m)";
    p.series.push_back(decimate(Series{"flown", run.output[4], run.output[5], "lines", kColors[0], run.output[3]}, 3000));
    p.series.push_back(
        decimate(Series{"reference", run.reference[4], run.reference[5], "lines", kColors[1], run.reference[3]}, 3000));
    render(p, dir, "path3d.svg", &written, notes);
  }
  return written;
}

RunSignals sampled_reference(double t_end, std::size_t samples,
                             const std::function<std::array<double, 3>(double)>& position) {
  RunSignals r;
  r.label = "reference";
  if (samples < 2 || !(t_end > 0.0)) return r;
  for (std::size_t k = 0; k < samples; ++k) {
    const double t = t_end * double(k) / double(samples - 1);
    const std::array<double, 3> p = position(t);
    r.t.push_back(t);
    for (int c = 0; c < 3; ++c) r.reference[std::size_t(3 + c)].push_back(p[std::size_t(c)]);
  }
  return r;
}

std::vector<std::string> plot_comparison(const std::vector<RunSignals>& runs, const std::string& dir,
                                         const std::string& prefix, const std::string& title,
                                         std::vector<std::string>* notes, const RunSignals* reference) {
  std::vector<std::string> written;
  if (runs.empty()) return written;
  // The reference: the trajectory's when given, else the longest run's.
  const RunSignals* ref = reference;
  if (!ref || ref->t.empty()) {
    ref = &runs.front();
    for (const RunSignals& r : runs)
      if (!r.t.empty() && (ref->t.empty() || r.t.back() > ref->t.back())) ref = &r;
  }
  if (!gnuplot_available()) {
    if (notes) notes->push_back("gnuplot is not installed; plots skipped");
    return written;
  }
  for (int c = 0; c < 6; ++c) {
    Plot p;
    p.title = title + ": " + kNames[c];
    p.xlabel = "t (s)";
    p.ylabel = std::string(kNames[c]) + " (" + kUnits[c] + ")";
    p.extra = kRoomAboveAndBelow;
    // Position channels share the trajectory (one black reference); each
    // controller's attitude reference is its own command (issue 19: the
    // first controller's command was drawn for all), dashed in its colour.
    const bool own_command = c < 3;
    if (!own_command) p.series.push_back(series("reference", ref->t, ref->reference[c], "#000000"));
    for (std::size_t r = 0; r < runs.size(); ++r) {
      p.series.push_back(series(runs[r].label, runs[r].t, runs[r].output[c], kColors[r % 4]));
      if (own_command) {
        Series cmd = series(runs[r].label + " command", runs[r].t, runs[r].reference[c], kColors[r % 4]);
        cmd.style = "lines dashtype 2";
        p.series.push_back(cmd);
      }
    }
    render(p, dir, prefix + "_" + kNames[c] + ".svg", &written, notes);
  }
  if (ref->t.size() > 1) {
    Plot p;
    p.title = title + ": path";
    p.three_d = true;
    p.xlabel = "x (m)";
    p.ylabel = "y (m)";
    p.zlabel = "z (m)";
    p.series.push_back(decimate(Series{"reference", ref->reference[4], ref->reference[5], "lines",
                                       "#000000", ref->reference[3]},
                                3000));
    for (std::size_t r = 0; r < runs.size(); ++r)
      p.series.push_back(decimate(
          Series{runs[r].label, runs[r].output[4], runs[r].output[5], "lines", kColors[r % 4], runs[r].output[3]}, 3000));
    render(p, dir, prefix + "_path3d.svg", &written, notes);
  }
  return written;
}

std::string figure_caption(const std::string& file) {
  const auto ends = [&](const std::string& tail) {
    return file.size() >= tail.size() && file.compare(file.size() - tail.size(), tail.size(), tail) == 0;
  };
  const auto is = [&](const std::string& name) { return file == name || ends("_" + name); };  // "x.svg", "t1_x.svg"
  const std::string attitude = " against time, each run with its own attitude command (dashed): look for the "
                               "command followed without a limit cycle";
  const std::string position = " against time and the reference (black): look at the rise, the overshoot and "
                               "whether it stays in the 2 % band";
  if (is("phi.svg")) return "Roll φ (rad)" + attitude;
  if (is("theta.svg")) return "Pitch θ (rad)" + attitude;
  if (is("psi.svg")) return "Yaw ψ (rad)" + attitude;
  if (is("z.svg")) return "Altitude z (m)" + position;
  if (is("x.svg")) return "Position x (m)" + position;
  if (is("y.svg")) return "Position y (m)" + position;
  if (ends("path3d.svg")) return "The path in 3-D (m) against the reference: where it leaves the reference and how far";
  if (ends("inputs.svg")) return "The inputs u_z, u_φ, u_θ (N) and u_ψ (N·m) against time: saturation and chattering show here";
  if (ends("sliding.svg")) return "The sliding variables s of the six channels against time: they should stay near 0";
  return file;
}

}  // namespace qcd::reports
