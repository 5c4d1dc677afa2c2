#include "app/gains_file.hpp"

#include <cstdio>
#include <sstream>

#include "app/errors.hpp"
#include "app/yaml_reader.hpp"

namespace qcd::app {

namespace {

/// Shortest round-trip text (yaml_reader's exact_text): reads back bit-identical.
std::string num(double v) { return exact_text(v); }

std::array<ChannelGains<double>, kChannelCount> read_from(const YamlReader& root) {
  const YamlReader g = root.map("gains");
  std::array<ChannelGains<double>, kChannelCount> out{};
  for (int c = 0; c < kChannelCount; ++c) {
    const YamlReader r = g.map(std::string(kChannelNames[std::size_t(c)]));
    ChannelGains<double>& x = out[std::size_t(c)];
    x.kp = r.positive_number("kp", true);
    x.ki = r.positive_number("ki", true);
    x.kd = r.positive_number("kd");
    x.kf = r.positive_number("kf", true);
    x.lambda = r.positive_number("lambda", true);
    x.k = r.positive_number("k", true);
    x.gamma = r.positive_number("gamma", true);
    x.eta = r.positive_number("eta", true);
    x.a = r.number("a");
    x.b = r.number("b");
    if (!(x.a > 0.0 && x.a <= 1.0)) r.fail("a", "an integral order in (0, 1]", num(x.a));
    if (!(x.b > 0.0 && x.b < 1.0)) r.fail("b", "a derivative order in (0, 1)", num(x.b));
    r.finish();
  }
  g.finish();
  root.finish();
  return out;
}

}  // namespace

std::string gains_yaml(const std::array<ChannelGains<double>, kChannelCount>& gains, const std::string& comment) {
  std::ostringstream o;
  std::istringstream lines(comment);
  for (std::string line; std::getline(lines, line);) o << "# " << line << "\n";
  o << "gains:\n";
  for (int c = 0; c < kChannelCount; ++c) {
    const ChannelGains<double>& g = gains[std::size_t(c)];
    o << "  " << kChannelNames[std::size_t(c)] << ": {kp: " << num(g.kp) << ", ki: " << num(g.ki) << ", kd: " << num(g.kd)
      << ", kf: " << num(g.kf) << ", lambda: " << num(g.lambda) << ", k: " << num(g.k) << ", gamma: " << num(g.gamma)
      << ", eta: " << num(g.eta) << ", a: " << num(g.a) << ", b: " << num(g.b) << "}\n";
  }
  return o.str();
}

std::array<ChannelGains<double>, kChannelCount> read_gains_file(const std::string& path) {
  return read_from(YamlReader::open(path));
}

std::array<ChannelGains<double>, kChannelCount> parse_gains_text(const std::string& text, const std::string& origin) {
  return read_from(YamlReader::parse(text, origin));
}

}  // namespace qcd::app
