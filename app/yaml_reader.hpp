#pragma once
/// Strict access to one YAML mapping of a case file: every value is checked
/// for type and range, every error names the file, line, key path, what was
/// expected and what was found, and keys nobody asked for are errors.
#include <filesystem>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "core/state.hpp"

namespace qcd::app {

/// Case text held in memory under a name (the Python module's dictionary
/// cases, python/): while registered, YamlReader::open(name) and so every
/// load_*_case(name) read this text instead of a file, with the same checks
/// and messages. Thread-safe; the name should not be a file's.
void register_case_text(const std::string& name, const std::string& text);
void unregister_case_text(const std::string& name);

class YamlReader {
 public:
  /// `node` must be a map; `path` is its key path ("" for the document root).
  YamlReader(YAML::Node node, std::string file, std::string path);

  /// Parses a whole file (must be a non-empty mapping at the top).
  static YamlReader open(const std::string& file);
  /// Parses text (for tests and stdin); `origin` names it in errors.
  static YamlReader parse(const std::string& text, const std::string& origin);

  bool has(const std::string& key) const;
  /// A finite number; throws when missing or not a number.
  double number(const std::string& key) const;
  double number(const std::string& key, double fallback) const;
  /// A finite number > 0 (or >= 0 with positive_number(..., true)).
  double positive_number(const std::string& key, bool allow_zero = false) const;
  double positive_number(const std::string& key, double fallback, bool allow_zero = false) const;
  long integer(const std::string& key, long fallback, long lo, long hi) const;
  std::string text(const std::string& key) const;
  std::string text(const std::string& key, const std::string& fallback) const;
  bool boolean(const std::string& key, bool fallback) const;
  /// A sequence of finite numbers; `size` > 0 demands exactly that many.
  std::vector<double> numbers(const std::string& key, std::size_t size = 0) const;
  /// A nested mapping.
  YamlReader map(const std::string& key) const;
  /// Entry i of the list at `key`, which must be a mapping (path "key[i]").
  YamlReader item(const std::string& key, std::size_t i) const;
  /// The raw node (marks the key as used); for values of several shapes.
  YAML::Node node(const std::string& key) const;
  /// Whether the value at key is a scalar / map / sequence.
  bool is_scalar(const std::string& key) const;
  bool is_map(const std::string& key) const;
  bool is_sequence(const std::string& key) const;

  /// Throws for the first key that was never read: unknown keys are errors,
  /// named with the closest key this reader was asked for ("did you mean").
  void finish() const;
  /// Throws "missing required key" for `key` (`what`: "key", "section"),
  /// unless a key of this map nobody read is a likely misspelling of it:
  /// then that key is named as unknown, with `key` as the suggestion.
  [[noreturn]] void fail_missing(const std::string& key, const std::string& what = "key") const;

  /// "file:line:col: key 'a.b'" for messages about `key` of this map.
  std::string where(const std::string& key) const;
  /// "file:line:col: key 'path'" for messages about this map itself.
  std::string where() const;
  /// Throws InputError "<where(key)>: expected <expected>, found <found>".
  [[noreturn]] void fail(const std::string& key, const std::string& expected, const std::string& found) const;
  [[noreturn]] void fail(const std::string& key, const std::string& message) const;

  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }
  const YAML::Node& yaml() const { return node_; }

 private:
  YAML::Node get(const std::string& key) const;
  std::string key_path(const std::string& key) const;
  static std::string describe(const YAML::Node& n);

  YAML::Node node_;
  std::string file_;
  std::string path_;
  mutable std::set<std::string> used_;
  mutable std::set<std::string> asked_;  // every key looked up: the keys this map may hold
};

/// A range at `key`: one number (fixed), [lower, upper], or, when `nominal`
/// is given, {relative: r} for nominal·[1 − r, 1 + r] with 0 <= r < 1.
/// Throws InputError naming the key unless lower <= upper.
std::pair<double, double> read_interval(const YamlReader& r, const std::string& key, const double* nominal = nullptr);

/// The file named at `key`, resolved against the folder `base` unless
/// absolute. Throws InputError naming the key unless it is an existing file:
/// "expected an existing <kind> (relative to the case), found 'x' (no such file: /abs/x)".
std::string read_existing_file(const YamlReader& r, const std::string& key, const std::filesystem::path& base,
                               const std::string& kind = "CSV file");

/// The shortest text that reads back as the same double (0.33, not
/// 0.33000000000000002), for written YAML and for messages that quote a value.
std::string exact_text(double v);

/// `key` as a non-empty list of distinct channel names (phi, theta, psi, z, x, y).
std::vector<Channel> read_channel_list(const YamlReader& r, const std::string& key);

}  // namespace qcd::app
