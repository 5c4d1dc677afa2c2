#pragma once
/// Plots of closed-loop runs (SPEC §10 trajectories) through the gnuplot
/// driver: outputs against references, inputs, sliding variables, 3-D path.
#include <array>
#include <functional>
#include <string>
#include <vector>

namespace qcd::reports {

/// The signals of one run, channel-indexed in SPEC order φ, θ, ψ, z, x, y.
struct RunSignals {
  std::string label;  ///< legend text (e.g. the controller)
  std::vector<double> t;
  std::array<std::vector<double>, 6> output, reference, s;
  std::array<std::vector<double>, 4> inputs;  ///< uz, uφ, uθ, uψ
};

/// Writes DIR/<channel>.svg (output and reference), DIR/inputs.svg,
/// DIR/sliding.svg and DIR/path3d.svg for one run. Returns the files written
/// (relative to DIR); problems (no gnuplot) are appended to *notes.
std::vector<std::string> plot_run(const RunSignals& run, const std::string& dir, std::vector<std::string>* notes);

/// The z, x, y reference of a trajectory on [0, t_end] (`samples` points):
/// `position(t)` gives (z, x, y) at t. For plot_comparison's `reference`.
RunSignals sampled_reference(double t_end, std::size_t samples,
                             const std::function<std::array<double, 3>(double)>& position);

/// One plot per channel with every run's output (the seed's Figs. 4 and 5):
/// DIR/<prefix>_<channel>.svg; z, x, y with the first run's reference (the
/// trajectory all share), φ, θ, ψ with each run's own command, dashed.
/// `reference`, when given, supplies the z, x, y reference (its t and
/// reference[3..5]) evaluated from the trajectory on the whole horizon
/// (issue 35: the first run's reference stopped where that run diverged).
std::vector<std::string> plot_comparison(const std::vector<RunSignals>& runs, const std::string& dir,
                                         const std::string& prefix, const std::string& title,
                                         std::vector<std::string>* notes, const RunSignals* reference = nullptr);

/// What a figure of plot_run or plot_comparison shows, from its file name
/// ("…_phi.svg", "…_path3d.svg", "inputs.svg"): a caption for the report.
std::string figure_caption(const std::string& file);

}  // namespace qcd::reports
