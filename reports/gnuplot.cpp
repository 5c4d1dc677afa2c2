#include "reports/gnuplot.hpp"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace qcd::reports {

bool gnuplot_available() { return std::system("command -v gnuplot >/dev/null 2>&1") == 0; }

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
          std::snprintf(buf, sizeof buf, "%.10g %.10g\n", s.x[i], s.y[i]);
        data << buf;
      }
      data << "\n\n";  // gnuplot data-set separator (index)
    }
  }
  {
    std::ofstream gp(script_path);
    gp << "set terminal svg size " << plot.width << "," << plot.height << " dynamic enhanced font 'sans,11'\n";
    gp << "set output " << quote(svg_path) << "\n";
    gp << "set encoding utf8\nset grid\nset key outside right top\n";
    if (!plot.title.empty()) gp << "set title " << quote(plot.title) << " noenhanced\n";
    gp << "set xlabel " << quote(plot.xlabel) << " noenhanced\nset ylabel " << quote(plot.ylabel) << " noenhanced\n";
    if (plot.three_d) gp << "set zlabel " << quote(plot.zlabel) << " noenhanced\nset ticslevel 0\n";
    if (plot.logx) gp << "set logscale x\n";
    if (plot.logy) gp << "set logscale y\n";
    gp << plot.extra << "\n";
    gp << (plot.three_d ? "splot " : "plot ");
    for (std::size_t k = 0; k < plot.series.size(); ++k) {
      const Series& s = plot.series[k];
      gp << (k ? ", " : "") << quote(data_path) << " index " << k << (plot.three_d ? " using 1:2:3" : " using 1:2")
         << " with " << s.style;
      // Line properties (the style's dashtype, the colour) before the title:
      // gnuplot rejects a colour after it when the style carries a dashtype.
      if (!s.color.empty()) gp << " lc rgb " << quote(s.color);
      gp << " title " << quote(s.title) << " noenhanced";
    }
    gp << "\n";
  }
  const std::string cmd = "gnuplot " + quote(script_path) + " 2>" + quote(svg_path + ".log");
  const int rc = std::system(cmd.c_str());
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
    if (error) *error = "gnuplot failed for " + svg_path + ": " + log;
    return false;
  }
  return true;
}

}  // namespace qcd::reports
