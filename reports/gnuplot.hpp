#pragma once
/// A small gnuplot driver: a plot description → data file + script → SVG.
/// Reports call it; when gnuplot is missing the plot is skipped and the
/// report says so (render_svg returns false with the reason).
#include <atomic>
#include <string>
#include <vector>

namespace qcd::reports {

/// The gnuplot SVG terminal's size and font (CSS px at 1:1). Reports show two
/// figures side by side, each about 520 px wide at the page's width (see
/// Document::html's CSS): a figure of this size is drawn at about 1:1, so
/// its text is about kFontSize px on the page (issue 35: 11 px at least).
inline constexpr int kFigureWidth = 560, kFigureHeight = 400, kFontSize = 13;

struct Series {
  std::string title;
  std::vector<double> x, y;
  std::string style = "lines";  ///< gnuplot style: lines, points, linespoints, steps, boxes
  std::string color;            ///< optional, e.g. "#1f77b4"
  std::vector<double> z;        ///< for 3-D plots (Plot::three_d)
  /// More data columns after x, y (each as long as x), read by `using`, e.g.
  /// "1:2:3:4:5:6:7" with style "boxxyerror fs solid fc palette" (empty: 1:2).
  std::vector<std::vector<double>> more{};
  std::string using_columns{};
};

struct Plot {
  std::string title, xlabel, ylabel, zlabel;
  std::vector<Series> series;
  bool logx = false, logy = false;
  bool three_d = false;  ///< splot with x, y, z of each series
  int width = kFigureWidth, height = kFigureHeight;
  std::string extra;  ///< raw gnuplot commands placed before the plot line
  /// Raw SVG put right after the <svg> element's opening tag (e.g. a
  /// <metadata> element with the figure's numbers for a test to read).
  std::string svg_metadata;
};


/// Writes `svg_path` (and `svg_path`.dat/.gp beside it, removed afterwards).
/// Returns false with *error set when gnuplot is missing or fails.
bool render_svg(const Plot& plot, const std::string& svg_path, std::string* error);

/// True when a gnuplot executable is on PATH.
bool gnuplot_available();

/// While `flag` is set and true, render_svg() skips its plot (false, "plot
/// skipped: interrupted…"): a Ctrl-C while a report draws its figures ends
/// them at once (issue 19). nullptr: never. app::SigintScope sets it.
void set_render_interrupt(const std::atomic<bool>* flag);

/// On: render_svg() draws nothing (MPI ranks other than 0, whose files are
/// thrown away).
void set_figures_off(bool off);

/// Decimates a long series to at most `max_points` points (plots of 50 000-row
/// trajectories stay small); keeps the first and last point.
Series decimate(const Series& s, std::size_t max_points = 4000);

}  // namespace qcd::reports
