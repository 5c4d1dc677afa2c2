// `qcd fracop` (SPEC §10): applies one fractional operator of SPEC §6 to a
// uniformly sampled signal read from stdin, so users and tests can check the
// operators against other tools.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "app/commands.hpp"
#include "app/csv.hpp"
#include "app/errors.hpp"
#include "app/fracop.hpp"
#include "core/fractional/fractional_operator.hpp"

namespace qcd::app {

namespace {

std::string number_text(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

// Line numbers (1-based) of the data rows of a CSV text, skipping blank and
// '#' lines and the header, as parse_csv does.
std::vector<long> data_row_lines(const std::string& text) {
  std::vector<long> lines;
  std::istringstream in(text);
  std::string line;
  long no = 0;
  bool header = true;
  while (std::getline(in, line)) {
    ++no;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    if (header) {
      header = false;
      continue;
    }
    lines.push_back(no);
  }
  return lines;
}

}  // namespace

namespace {

FractionalOptions fracop_options(double order, const std::string& kind, const std::string& method, double dt, double tol,
                                 const std::string& prefix) {
  if (kind != "rl" && kind != "caputo") throw InputError(prefix + "kind: expected rl or caputo, found '" + kind + "'");
  FractionalOptions options;
  if (!parse_fractional_method(method, &options.method))
    throw InputError(prefix + "method: expected one of " + std::string(fractional_method_names()) + ", found '" + method + "'");
  if (!(dt > 0.0) || !std::isfinite(dt)) throw InputError(prefix + "dt: expected a positive number, found " + number_text(dt));
  options.tolerance = tol;
  std::string error;
  if (!options.is_valid(&error)) throw InputError(prefix + "tol: " + error);
  if (!std::isfinite(order) || !fractional_order_supported(options.method, order, &error))
    throw InputError(prefix + "order: " + error);
  return options;
}

}  // namespace

std::vector<double> apply_fracop(const std::vector<double>& f, double order, const std::string& kind,
                                 const std::string& method, double dt, double tol, const std::string& prefix) {
  FractionalOptions options = fracop_options(order, kind, method, dt, tol, prefix);
  options.horizon = std::max<long>(16, long(f.size()));
  std::vector<double> out;
  out.reserve(f.size());
  if (kind == "caputo") {
    CaputoDerivative<double> op(order, dt, options, CaputoInput::value);
    for (double v : f) out.push_back(op.step(v));
  } else {
    FractionalOperator<double> op(order, dt, options);
    for (double v : f) out.push_back(op.step(v));
  }
  return out;
}

int run_fracop(double order, const std::string& kind, const std::string& method, double dt, double tol) {
  (void)fracop_options(order, kind, method, dt, tol, "--");  // the arguments before stdin is read

  const std::string text((std::istreambuf_iterator<char>(std::cin)), std::istreambuf_iterator<char>());
  const CsvTable table = parse_csv(text, "stdin", {"t", "f"});
  if (table.rows.empty()) throw InputError("stdin: expected at least one data row after the header 't,f', found none");
  const std::size_t it = table.column_index("t"), jf = table.column_index("f");
  const std::vector<long> lines = data_row_lines(text);
  for (std::size_t k = 0; k < table.rows.size(); ++k) {
    const double t = table.rows[k][it], expected = double(k) * dt;
    if (std::fabs(t - expected) > 1e-6 * dt + 1e-12 * std::fabs(expected)) {
      const std::string where = k < lines.size() ? ":" + std::to_string(lines[k]) : "";
      throw InputError("stdin" + where + ": column 't': expected uniform steps of --dt from t = 0, i.e. " +
                       number_text(expected) + ", found " + number_text(t));
    }
  }

  std::vector<double> f;
  f.reserve(table.rows.size());
  for (const auto& row : table.rows) f.push_back(row[jf]);
  const std::vector<double> value = apply_fracop(f, order, kind, method, dt, tol);
  std::vector<std::vector<double>> out;
  out.reserve(table.rows.size());
  for (std::size_t k = 0; k < table.rows.size(); ++k) out.push_back({table.rows[k][it], value[k]});
  std::cout << format_csv({"t", "value"}, out);
  return kExitOk;
}

}  // namespace qcd::app
