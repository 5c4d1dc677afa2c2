#include "app/csv.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "app/errors.hpp"

namespace qcd::app {

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) out.push_back(trim(field));
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

std::string missing_column(const std::string& path, const std::string& name, const std::vector<std::string>& columns) {
  std::string present;
  for (const auto& c : columns) present += (present.empty() ? "" : ", ") + c;
  return path + ": missing column '" + name + "' (columns present: " + present + ")";
}

/// The one CSV tokenizer: comment and blank lines skipped, the first other
/// line the header (no empty names), every later line split into trimmed
/// fields and checked against the header's count, then handed to on_row in
/// file order. Throws InputError naming origin and line.
template <class OnRow>
std::vector<std::string> tokenize_csv(const std::string& text, const std::string& origin, OnRow&& on_row) {
  std::istringstream in(text);
  std::string line;
  long line_no = 0;
  bool have_header = false;
  std::vector<std::string> columns;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    std::vector<std::string> fields = split(t);
    if (!have_header) {
      columns = fields;
      for (std::size_t i = 0; i < fields.size(); ++i) {
        if (fields[i].empty())
          throw InputError(origin + ":" + std::to_string(line_no) + ": header has an empty column name (column " +
                           std::to_string(i + 1) + ")");
      }
      have_header = true;
      continue;
    }
    if (fields.size() != columns.size())
      throw InputError(origin + ":" + std::to_string(line_no) + ": expected " + std::to_string(columns.size()) +
                       " fields as in the header, found " + std::to_string(fields.size()));
    on_row(line_no, columns, std::move(fields));
  }
  if (!have_header) throw InputError(origin + ": empty file, expected a header row and data rows");
  return columns;
}

std::string slurp_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open file for reading");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

}  // namespace

std::size_t TextCsv::column_index(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return i;
  throw InputError(missing_column(path, name, columns));
}

TextCsv read_text_csv(const std::string& path) {
  TextCsv table;
  table.path = path;
  table.columns = tokenize_csv(slurp_file(path), path, [&](long line, const std::vector<std::string>&,
                                                           std::vector<std::string> fields) {
    table.rows.push_back({line, std::move(fields)});
  });
  return table;
}

std::size_t CsvTable::column_index(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return i;
  throw InputError(missing_column(path, name, columns));
}

std::vector<double> CsvTable::column(const std::string& name) const {
  const std::size_t j = column_index(name);
  std::vector<double> out;
  out.reserve(rows.size());
  for (const auto& r : rows) out.push_back(r[j]);
  return out;
}

CsvTable parse_csv(const std::string& text, const std::string& origin, const std::vector<std::string>& required) {
  CsvTable table;
  table.path = origin;
  table.columns = tokenize_csv(text, origin, [&](long line_no, const std::vector<std::string>& columns,
                                                 std::vector<std::string> fields) {
    std::vector<double> row(fields.size());
    for (std::size_t i = 0; i < fields.size(); ++i) {
      const std::string& f = fields[i];
      double v = 0.0;
      const auto [ptr, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
      if (f.empty() || ec != std::errc() || ptr != f.data() + f.size())
        throw InputError(origin + ":" + std::to_string(line_no) + ": column '" + columns[i] +
                         "': expected a number, found '" + f + "'");
      if (!std::isfinite(v))
        throw InputError(origin + ":" + std::to_string(line_no) + ": column '" + columns[i] +
                         "': expected a finite number, found '" + f + "'");
      row[i] = v;
    }
    table.rows.push_back(std::move(row));
  });
  for (const auto& name : required) table.column_index(name);
  if (table.rows.empty()) throw InputError(origin + ": no data rows after the header");
  return table;
}

CsvTable read_csv(const std::string& path, const std::vector<std::string>& required) {
  return parse_csv(slurp_file(path), path, required);
}

void write_file_atomic(const std::string& path, const std::string& text) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  std::error_code ec;
  if (target.has_parent_path()) fs::create_directories(target.parent_path(), ec);
  if (ec) throw OutputError(target.parent_path().string() + ": cannot create the folder (" + ec.message() + ")");
  const fs::path tmp = target.string() + ".partial";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw OutputError(tmp.string() + ": cannot open for writing");
    out << text;
    out.flush();
    if (!out) {
      out.close();
      fs::remove(tmp, ec);
      throw OutputError(tmp.string() + ": write failed (disk full?)");
    }
  }
  fs::rename(tmp, target, ec);
  if (ec) throw OutputError(target.string() + ": cannot rename the finished file into place (" + ec.message() + ")");
}

void ensure_output_dir(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir, ec))
    throw OutputError(dir + ": cannot create the output folder" + (ec ? " (" + ec.message() + ")" : std::string()));
  const fs::path probe = fs::path(dir) / ".qcd-write-test";
  {
    std::ofstream out(probe, std::ios::binary | std::ios::trunc);
    if (!out) throw OutputError(dir + ": the output folder is not writable");
  }
  fs::remove(probe, ec);
}

std::string format_csv(const std::vector<std::string>& columns, const std::vector<std::vector<double>>& rows) {
  std::string out;
  for (std::size_t i = 0; i < columns.size(); ++i) out += (i ? "," : "") + columns[i];
  out += '\n';
  char buf[32];
  for (const auto& r : rows) {
    for (std::size_t i = 0; i < r.size(); ++i) {
      if (i) out += ',';
      const int n = std::snprintf(buf, sizeof buf, "%.17g", r[i]);
      out.append(buf, n);
    }
    out += '\n';
  }
  return out;
}

CsvStreamWriter::CsvStreamWriter(std::string path, const std::vector<std::string>& columns, int precision)
    : path_(std::move(path)), tmp_(path_ + ".partial") {
  if (precision < 1 || precision > 17)
    throw std::invalid_argument("CsvStreamWriter: precision " + std::to_string(precision) + " outside 1..17");
  std::snprintf(format_, sizeof format_, "%%.%dg", precision);
  namespace fs = std::filesystem;
  std::error_code ec;
  if (const fs::path parent = fs::path(path_).parent_path(); !parent.empty()) fs::create_directories(parent, ec);
  if (ec) throw OutputError(fs::path(path_).parent_path().string() + ": cannot create the folder (" + ec.message() + ")");
  file_ = std::fopen(tmp_.c_str(), "wb");
  if (file_ == nullptr) throw OutputError(tmp_ + ": cannot open for writing");
  std::setvbuf(file_, nullptr, _IOFBF, 1 << 20);
  std::string header;
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (i) header += ',';
    header += columns[i];
  }
  header += '\n';
  check(std::fputs(header.c_str(), file_) >= 0, "write failed (disk full?)");
}

CsvStreamWriter::~CsvStreamWriter() {
  if (file_ != nullptr) std::fclose(file_);
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove(tmp_, ec);
  }
}

void CsvStreamWriter::check(bool ok, const char* what) {
  if (!ok) throw OutputError(tmp_ + ": " + what);
}

void CsvStreamWriter::row(const double* values, std::size_t n) {
  char buf[40];
  for (std::size_t i = 0; i < n; ++i) {
    if (i) std::fputc(',', file_);
    const int len = std::snprintf(buf, sizeof buf, format_, values[i]);
    std::fwrite(buf, 1, std::size_t(len), file_);
  }
  check(std::fputc('\n', file_) != EOF, "write failed (disk full?)");
  ++rows_;
}

void CsvStreamWriter::comment(const std::string& text) {
  check(std::fprintf(file_, "# %s\n", text.c_str()) >= 0, "write failed (disk full?)");
}

void CsvStreamWriter::commit() {
  const bool flushed = std::fflush(file_) == 0 && !std::ferror(file_);
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  check(flushed && closed, "write failed (disk full?)");
  std::error_code ec;
  std::filesystem::rename(tmp_, path_, ec);
  if (ec) throw OutputError(path_ + ": cannot rename the finished file into place (" + ec.message() + ")");
  committed_ = true;
}

void remove_stale_figures(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return;
  std::vector<fs::path> stale;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file() && e.path().extension() == ".svg") stale.push_back(e.path());
  for (const fs::path& f : stale)
    if (!fs::remove(f, ec) && ec) throw OutputError(f.string() + ": cannot remove the earlier run's figure (" + ec.message() + ")");
}

}  // namespace qcd::app
