#pragma once
/// Reading numeric CSV files written by people and other programs.
#include <cstdio>
#include <string>
#include <vector>

namespace qcd::app {

/// A numeric table: named columns, rows of doubles.
struct CsvTable {
  std::string path;
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;

  /// Index of a column; throws InputError naming the file and the columns present.
  std::size_t column_index(const std::string& name) const;
  /// All values of one column.
  std::vector<double> column(const std::string& name) const;
};

/// A CSV whose fields may be text (the seed's tables): the header and every
/// data row's trimmed fields with the line they came from.
struct TextCsv {
  struct Row {
    long line = 0;
    std::vector<std::string> fields;
  };
  std::string path;
  std::vector<std::string> columns;
  std::vector<Row> rows;

  /// Index of a column; throws InputError naming the file and the columns present.
  std::size_t column_index(const std::string& name) const;
  /// "path:line" of a row, for messages.
  std::string where(const Row& row) const { return path + ":" + std::to_string(row.line); }
};

/// Reads a CSV with one header row, fields kept as text; '#' lines are
/// comments; a row with another field count than the header, or a file
/// without a header, throws InputError naming the file and line.
TextCsv read_text_csv(const std::string& path);

/// Reads a CSV with one header row; '#' lines are comments. Every field must
/// parse as a finite number; a row with too few or too many fields, a NaN, an
/// empty file or a header without the `required` columns throws InputError
/// naming the file and line.
CsvTable read_csv(const std::string& path, const std::vector<std::string>& required = {});
/// The same from text already in memory (stdin); `origin` names it in errors.
CsvTable parse_csv(const std::string& text, const std::string& origin, const std::vector<std::string>& required = {});

/// Writes `text` to `path` through a temporary file and a rename, so that an
/// interrupted run never leaves a truncated file under the final name.
/// Throws OutputError naming the path when it cannot.
void write_file_atomic(const std::string& path, const std::string& text);

/// Creates the output folder `dir` (and its parents) and checks that a file
/// can be written in it, before any long work starts; throws OutputError
/// naming the path otherwise.
void ensure_output_dir(const std::string& dir);

/// Removes the SVG figures directly in `dir` (none there, or no `dir`: nothing
/// to do): a run with --no-plots must not leave an earlier run's figures
/// beside its own results.
void remove_stale_figures(const std::string& dir);

/// Formats a table as CSV with every value printed as %.17g.
std::string format_csv(const std::vector<std::string>& columns, const std::vector<std::vector<double>>& rows);

/// A CSV written row by row, so that a long run's trajectory never sits in
/// memory (issue 19): rows go to `path`.partial, commit() renames it into
/// place; destroyed without commit() the partial file is removed. Values are
/// printed with `precision` significant digits (17: every double exact).
/// Throws OutputError naming the path on any failure.
class CsvStreamWriter {
 public:
  CsvStreamWriter(std::string path, const std::vector<std::string>& columns, int precision = 17);
  ~CsvStreamWriter();
  CsvStreamWriter(const CsvStreamWriter&) = delete;
  CsvStreamWriter& operator=(const CsvStreamWriter&) = delete;

  void row(const double* values, std::size_t n);
  void row(const std::vector<double>& values) { row(values.data(), values.size()); }
  /// A '#' comment line (readers skip it), e.g. a mark that the file is partial.
  void comment(const std::string& text);
  void commit();
  long rows() const { return rows_; }

 private:
  void check(bool ok, const char* what);
  std::string path_, tmp_;
  std::FILE* file_ = nullptr;
  char format_[8];
  long rows_ = 0;
  bool committed_ = false;
};

}  // namespace qcd::app
