#include "reports/gnuplot.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

extern char** environ;

namespace qcd::reports {

namespace {

/// The gnuplot executable on PATH ("" when there is none), looked up once.
const std::string& gnuplot_path() {
  static const std::string path = [] {
    namespace fs = std::filesystem;
    const char* env = std::getenv("PATH");
    std::string dirs = env ? env : "/usr/bin:/bin";
    for (std::size_t start = 0; start <= dirs.size();) {
      const std::size_t end = std::min(dirs.find(':', start), dirs.size());
      const fs::path candidate = fs::path(dirs.substr(start, end - start)) / "gnuplot";
      if (end > start && access(candidate.c_str(), X_OK) == 0) return candidate.string();
      start = end + 1;
    }
    return std::string();
  }();
  return path;
}

std::atomic<const std::atomic<bool>*> g_render_interrupt{nullptr};

/// Runs gnuplot on `script` with its stderr to `log`; waits without
/// ignoring SIGINT (std::system would, so a Ctrl-C sent to qcd alone was
/// lost while a figure rendered). Returns the wait status, or -1.
int run_gnuplot(const std::string& script, const std::string& log) {
  posix_spawn_file_actions_t io;
  posix_spawn_file_actions_init(&io);
  posix_spawn_file_actions_addopen(&io, 2, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::string exe = gnuplot_path(), arg = script;
  char* argv[] = {exe.data(), arg.data(), nullptr};
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, exe.c_str(), &io, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&io);
  if (spawned != 0) return -1;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return -1;
  return status;
}

}  // namespace

bool gnuplot_available() { return !gnuplot_path().empty(); }

void set_render_interrupt(const std::atomic<bool>* flag) { g_render_interrupt.store(flag); }

namespace {
std::atomic<bool> g_figures_off{false};
}
void set_figures_off(bool off) { g_figures_off.store(off); }

Series decimate(const Series& s, std::size_t max_points) {
  if (s.x.size() <= max_points || max_points < 2) return s;
  Series out = s;
  out.x.clear();
  out.y.clear();
  out.z.clear();
  const double stride = double(s.x.size() - 1) / double(max_points - 1);
  for (std::size_t k = 0; k < max_points; ++k) {
    const std::size_t i = std::size_t(k * stride + 0.5);
    out.x.push_back(s.x[i]);
    out.y.push_back(s.y[i]);
    if (!s.z.empty()) out.z.push_back(s.z[i]);
  }
  return out;
}

namespace {
std::string quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}
}  // namespace

bool render_svg(const Plot& plot, const std::string& svg_path, std::string* error) {
  namespace fs = std::filesystem;
  if (!gnuplot_available()) {
    if (error) *error = "gnuplot is not installed; plot skipped";
    return false;
  }
  if (g_figures_off.load()) {
    if (error) *error = "plot skipped: figures are drawn by rank 0";
    return false;
  }
  if (const std::atomic<bool>* stop = g_render_interrupt.load(); stop != nullptr && stop->load()) {
    if (error) *error = "plot skipped: interrupted by the user (Ctrl-C)";
    return false;
  }
  const fs::path svg(svg_path);
  if (svg.has_parent_path()) fs::create_directories(svg.parent_path());
  const std::string data_path = svg_path + ".dat", script_path = svg_path + ".gp";
  {
    std::ofstream data(data_path);
    char buf[96];
    for (const Series& s : plot.series) {
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        if (plot.three_d)
          std::snprintf(buf, sizeof buf, "%.10g %.10g %.10g\n", s.x[i], s.y[i], i < s.z.size() ? s.z[i] : 0.0);
        else
          std::snprintf(buf, sizeof buf, "%.10g %.10g", s.x[i], s.y[i]);
        data << buf;
        if (!plot.three_d) {
          for (const auto& col : s.more) {
            std::snprintf(buf, sizeof buf, " %.10g", i < col.size() ? col[i] : 0.0);
            data << buf;
          }
          data << '\n';
        }
      }
      data << "\n\n";  // gnuplot data-set separator (index)
    }
  }
  {
    std::ofstream gp(script_path);
    // The font grows with a figure wider than kFigureWidth: the page draws
    // every figure about kFigureWidth px wide (issue 35: text ≥ 11 px there).
    const int font = std::max(kFontSize, (kFontSize * plot.width + kFigureWidth - 1) / kFigureWidth);
    gp << "set terminal svg size " << plot.width << "," << plot.height << " dynamic enhanced font 'sans," << font
       << "'\n";
    gp << "set output " << quote(svg_path) << "\n";
    // The key below the plot: beside it, it took half of a kFigureWidth
    // canvas, and in 3-D pushed the z label off the left edge (gnuplot drops it).
    gp << "set encoding utf8\nset grid\nset key outside below\n";
    if (!plot.title.empty()) gp << "set title " << quote(plot.title) << " noenhanced\n";
    gp << "set xlabel " << quote(plot.xlabel) << " noenhanced\nset ylabel " << quote(plot.ylabel) << " noenhanced\n";
    if (plot.three_d) gp << "set zlabel " << quote(plot.zlabel) << " noenhanced\nset ticslevel 0\n";
    if (plot.logx) gp << "set logscale x\n";
    if (plot.logy) gp << "set logscale y\n";
    gp << plot.extra << "\n";
    gp << (plot.three_d ? "splot " : "plot ");
    for (std::size_t k = 0; k < plot.series.size(); ++k) {
      const Series& s = plot.series[k];
      gp << (k ? ", " : "") << quote(data_path) << " index " << k << (plot.three_d ? " using 1:2:3" : " using " + (s.using_columns.empty() ? std::string("1:2") : s.using_columns))
         << " with " << s.style;
      // Line properties (the style's dashtype, the colour) before the title:
      // gnuplot rejects a colour after it when the style carries a dashtype.
      if (!s.color.empty()) gp << " lc rgb " << quote(s.color);
      gp << " title " << quote(s.title) << " noenhanced";
    }
    gp << "\n";
  }
  const int rc = run_gnuplot(script_path, svg_path + ".log");
  std::string log;
  {
    std::ifstream in(svg_path + ".log");
    std::getline(in, log, '\0');
  }
  fs::remove(data_path);
  fs::remove(script_path);
  fs::remove(svg_path + ".log");
  // gnuplot exits 0 after some script errors and leaves an empty file: that is a failure too.
  std::error_code ec;
  if (rc != 0 || !fs::exists(svg) || fs::file_size(svg, ec) == 0) {
    fs::remove(svg, ec);
    if (error)
      *error = WIFSIGNALED(rc) && WTERMSIG(rc) == SIGINT ? "plot skipped: gnuplot interrupted by the user (Ctrl-C)"
                                                         : "gnuplot failed for " + svg_path + ": " + log;
    return false;
  }
  if (!plot.svg_metadata.empty()) {  // after the <svg …> opening tag
    std::string text;
    {
      std::ifstream in(svg);
      std::getline(in, text, '\0');
    }
    const std::size_t open = text.find("<svg");
    const std::size_t close = open == std::string::npos ? open : text.find('>', open);
    if (close != std::string::npos) {
      text.insert(close + 1, "\n" + plot.svg_metadata + "\n");
      std::ofstream(svg, std::ios::trunc) << text;
    }
  }
  return true;
}

}  // namespace qcd::reports
