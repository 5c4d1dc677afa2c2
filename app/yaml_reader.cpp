#include "app/yaml_reader.hpp"

#include <algorithm>
#include <charconv>

#include <cmath>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <utility>

#include "app/errors.hpp"

namespace qcd::app {

namespace {
std::string mark_of(const std::string& file, const YAML::Node& n) {
  const YAML::Mark m = n.Mark();
  if (m.line < 0) return file;
  return file + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1);
}
std::string line_of(const YAML::Mark& m) { return std::to_string(m.line + 1); }

/// Optimal-string-alignment distance: insertions, deletions, substitutions
/// and swaps of two neighbours each cost 1.
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i)
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[a.size()][b.size()];
}

/// `written` reads as a misspelling of `valid`: at most 2 edits and at most a
/// third of the valid key's length (so "k" is not taken for "kd", nor "x" for "y").
bool misspelling_of(const std::string& written, const std::string& valid) {
  if (written == valid) return false;
  const std::size_t d = edit_distance(written, valid);
  return d <= 2 && 3 * d <= valid.size();
}

/// The closest of `valid` that `written` misspells ("" when none is close);
/// ties go to the first in order.
std::string closest_key(const std::string& written, const std::set<std::string>& valid) {
  std::string best;
  std::size_t best_d = 0;
  for (const std::string& v : valid) {
    if (!misspelling_of(written, v)) continue;
    const std::size_t d = edit_distance(written, v);
    if (best.empty() || d < best_d) best = v, best_d = d;
  }
  return best;
}

/// Throws InputError for the first key (in the text's order) that a mapping
/// of the document holds twice: yaml-cpp keeps both pairs and lookups see the
/// first, so the second would be silently ignored.
void check_duplicate_keys(const YAML::Node& root, const std::string& origin) {
  struct Pending {
    YAML::Node node;
    std::string path;
  };
  std::vector<Pending> stack{{root, ""}};
  std::set<int> visited;  // containers by position in the text: an alias is its anchor's node
  std::optional<YAML::Mark> at;
  std::string message;
  while (!stack.empty()) {
    const Pending p = stack.back();
    stack.pop_back();
    if (!p.node.IsMap() && !p.node.IsSequence()) continue;
    if (!visited.insert(p.node.Mark().pos).second) continue;
    std::vector<Pending> children;  // visited in the text's order (an alias takes its first path)
    if (p.node.IsSequence()) {
      for (std::size_t i = 0; i < p.node.size(); ++i) children.push_back({p.node[i], p.path + "[" + std::to_string(i) + "]"});
      stack.insert(stack.end(), children.rbegin(), children.rend());
      continue;
    }
    std::map<std::string, YAML::Mark> first;
    for (auto it = p.node.begin(); it != p.node.end(); ++it) {
      if (!it->first.IsScalar()) continue;  // finish() names keys that are not text
      const std::string key = it->first.Scalar();
      const std::string path = p.path.empty() ? key : p.path + "." + key;
      const YAML::Mark m = it->first.Mark();
      const auto [seen, fresh] = first.emplace(key, m);
      if (!fresh && (!at || m.pos < at->pos)) {
        at = m;
        message = mark_of(origin, it->first) + ": duplicate key '" + path + "' (first at line " + line_of(seen->second) +
                  (seen->second.line == m.line ? ", column " + std::to_string(seen->second.column + 1) : "") + ")";
      }
      children.push_back({it->second, path});
    }
    stack.insert(stack.end(), children.rbegin(), children.rend());
  }
  if (at) throw InputError(message);
}

std::mutex g_texts_mutex;
std::map<std::string, std::string>& case_texts() {
  static std::map<std::string, std::string> texts;
  return texts;
}

std::optional<std::string> case_text(const std::string& name) {
  const std::lock_guard<std::mutex> lock(g_texts_mutex);
  const auto it = case_texts().find(name);
  if (it == case_texts().end()) return std::nullopt;
  return it->second;
}
}  // namespace

void register_case_text(const std::string& name, const std::string& text) {
  const std::lock_guard<std::mutex> lock(g_texts_mutex);
  case_texts()[name] = text;
}

void unregister_case_text(const std::string& name) {
  const std::lock_guard<std::mutex> lock(g_texts_mutex);
  case_texts().erase(name);
}

YamlReader::YamlReader(YAML::Node node, std::string file, std::string path)
    : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)) {}

YamlReader YamlReader::parse(const std::string& text, const std::string& origin) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(origin + ":" + std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1) +
                     ": not valid YAML: " + e.msg);
  }
  if (!root || root.IsNull()) throw InputError(origin + ": empty case file, expected a YAML mapping of keys");
  if (!root.IsMap())
    throw InputError(mark_of(origin, root) + ": expected a YAML mapping of keys at the top level, found " +
                     describe(root));
  check_duplicate_keys(root, origin);
  return YamlReader(root, origin, "");
}

YamlReader YamlReader::open(const std::string& file) {
  if (const std::optional<std::string> text = case_text(file)) return parse(*text, file);
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file + ": cannot open case file for reading");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return parse(buffer.str(), file);
}

std::string YamlReader::key_path(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

std::string YamlReader::describe(const YAML::Node& n) {
  if (!n || n.IsNull()) return "nothing (null)";
  if (n.IsScalar()) return "'" + n.Scalar() + "'";
  if (n.IsSequence()) return "a list of " + std::to_string(n.size()) + " items";
  if (n.IsMap()) return "a mapping";
  return "an undefined value";
}

std::string YamlReader::where(const std::string& key) const {
  YAML::Node n = node_[key];
  return mark_of(file_, n ? n : node_) + ": key '" + key_path(key) + "'";
}

std::string YamlReader::where() const {
  return mark_of(file_, node_) + (path_.empty() ? std::string() : ": key '" + path_ + "'");
}

void YamlReader::fail(const std::string& key, const std::string& expected, const std::string& found) const {
  throw InputError(where(key) + ": expected " + expected + ", found " + found);
}

void YamlReader::fail(const std::string& key, const std::string& message) const {
  throw InputError(where(key) + ": " + message);
}

bool YamlReader::has(const std::string& key) const {
  asked_.insert(key);
  return static_cast<bool>(node_[key]);
}

YAML::Node YamlReader::get(const std::string& key) const {
  asked_.insert(key);
  YAML::Node n = node_[key];
  if (!n) fail_missing(key);
  used_.insert(key);
  return n;
}

void YamlReader::fail_missing(const std::string& key, const std::string& what) const {
  // A key nobody read or asked about that misspells the missing one is the
  // likelier mistake: name it, with the key it was probably meant to be.
  std::optional<YAML::Node> best_key;
  std::size_t best_d = 0;
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    if (!it->first.IsScalar()) continue;
    const std::string written = it->first.Scalar();
    if (used_.count(written) || asked_.count(written) || !misspelling_of(written, key)) continue;
    const std::size_t d = edit_distance(written, key);
    if (!best_key || d < best_d) best_key = it->first, best_d = d;
  }
  if (best_key)
    throw InputError(mark_of(file_, *best_key) + ": unknown key '" + key_path(best_key->Scalar()) + "' (did you mean '" +
                     key + "'?)");
  throw InputError(where() + ": missing required " + what + " '" + key_path(key) + "'");
}

YAML::Node YamlReader::node(const std::string& key) const { return get(key); }
bool YamlReader::is_scalar(const std::string& key) const { return has(key) && node_[key].IsScalar(); }
bool YamlReader::is_map(const std::string& key) const { return has(key) && node_[key].IsMap(); }
bool YamlReader::is_sequence(const std::string& key) const { return has(key) && node_[key].IsSequence(); }

double YamlReader::number(const std::string& key) const {
  const YAML::Node n = get(key);
  double v = 0.0;
  if (!n.IsScalar() || !YAML::convert<double>::decode(n, v)) fail(key, "a number", describe(n));
  if (!std::isfinite(v)) fail(key, "a finite number", describe(n));
  return v;
}

double YamlReader::number(const std::string& key, double fallback) const {
  return has(key) ? number(key) : fallback;
}

double YamlReader::positive_number(const std::string& key, bool allow_zero) const {
  const double v = number(key);
  if (allow_zero ? v < 0.0 : v <= 0.0) fail(key, allow_zero ? "a number >= 0" : "a positive number", describe(node_[key]));
  return v;
}

double YamlReader::positive_number(const std::string& key, double fallback, bool allow_zero) const {
  return has(key) ? positive_number(key, allow_zero) : fallback;
}

long YamlReader::integer(const std::string& key, long fallback, long lo, long hi) const {
  if (!has(key)) return fallback;
  const YAML::Node n = get(key);
  long v = 0;
  if (!n.IsScalar() || !YAML::convert<long>::decode(n, v))
    fail(key, "an integer from " + std::to_string(lo) + " to " + std::to_string(hi), describe(n));
  if (v < lo || v > hi) fail(key, "an integer from " + std::to_string(lo) + " to " + std::to_string(hi), describe(n));
  return v;
}

std::string YamlReader::text(const std::string& key) const {
  const YAML::Node n = get(key);
  if (!n.IsScalar()) fail(key, "a text value", describe(n));
  return n.Scalar();
}

std::string YamlReader::text(const std::string& key, const std::string& fallback) const {
  return has(key) ? text(key) : fallback;
}

bool YamlReader::boolean(const std::string& key, bool fallback) const {
  if (!has(key)) return fallback;
  const YAML::Node n = get(key);
  bool v = false;
  if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v)) fail(key, "true or false", describe(n));
  return v;
}

std::vector<double> YamlReader::numbers(const std::string& key, std::size_t size) const {
  const YAML::Node n = get(key);
  const std::string expected = size ? "a list of " + std::to_string(size) + " numbers" : "a list of numbers";
  if (!n.IsSequence()) fail(key, expected, describe(n));
  if (size && n.size() != size) fail(key, expected, describe(n));
  std::vector<double> out;
  for (std::size_t i = 0; i < n.size(); ++i) {
    double v = 0.0;
    if (!n[i].IsScalar() || !YAML::convert<double>::decode(n[i], v) || !std::isfinite(v))
      throw InputError(mark_of(file_, n[i]) + ": key '" + key_path(key) + "[" + std::to_string(i) +
                       "]': expected a finite number, found " + describe(n[i]));
    out.push_back(v);
  }
  return out;
}

YamlReader YamlReader::map(const std::string& key) const {
  const YAML::Node n = get(key);
  if (!n.IsMap()) fail(key, "a mapping of keys", describe(n));
  return YamlReader(n, file_, key_path(key));
}

YamlReader YamlReader::item(const std::string& key, std::size_t i) const {
  const YAML::Node list = get(key);
  if (!list.IsSequence() || i >= list.size()) fail(key, "a list with an entry " + std::to_string(i + 1), describe(list));
  const YAML::Node n = list[i];
  const std::string path = key_path(key) + "[" + std::to_string(i) + "]";
  if (!n.IsMap())
    throw InputError(mark_of(file_, n) + ": key '" + path + "': expected a mapping of keys, found " + describe(n));
  return YamlReader(n, file_, path);
}

void YamlReader::finish() const {
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    if (!it->first.IsScalar())
      throw InputError(mark_of(file_, it->first) + ": key '" + path_ + "' has a key that is not plain text (" +
                       describe(it->first) + ")");
    const std::string key = it->first.Scalar();
    if (used_.count(key)) continue;
    // Suggest among the keys asked for that the map does not hold.
    std::set<std::string> absent;
    for (const std::string& k : asked_)
      if (!node_[k]) absent.insert(k);
    const std::string close = closest_key(key, absent);
    throw InputError(mark_of(file_, it->first) + ": unknown key '" + key_path(key) + "' (" +
                     (close.empty() ? std::string("misspelt? unknown keys are errors, not ignored")
                                    : "did you mean '" + close + "'?") +
                     ")");
  }
}

std::pair<double, double> read_interval(const YamlReader& r, const std::string& key, const double* nominal) {
  double lo, hi;
  if (r.is_sequence(key)) {
    const std::vector<double> v = r.numbers(key, 2);
    lo = v[0];
    hi = v[1];
  } else if (r.is_map(key)) {
    if (!nominal) r.fail(key, "a number or [lower, upper]", "a mapping");
    const YamlReader m = r.map(key);
    const double rel = m.positive_number("relative", true);
    if (rel >= 1.0) m.fail("relative", "a relative half-width below 1", exact_text(rel));
    m.finish();
    lo = *nominal * (1.0 - rel);
    hi = *nominal * (1.0 + rel);
    if (lo > hi) std::swap(lo, hi);  // a negative nominal value
  } else {
    lo = hi = r.number(key);
  }
  if (!(lo <= hi))
    r.fail(key, "a range [lower, upper] with lower <= upper",
           "an empty box [" + exact_text(lo) + ", " + exact_text(hi) + "]");
  return {lo, hi};
}

std::string read_existing_file(const YamlReader& r, const std::string& key, const std::filesystem::path& base,
                               const std::string& kind) {
  const std::string name = r.text(key);
  std::filesystem::path file(name);
  if (file.is_relative()) file = base / file;
  file = file.lexically_normal();
  std::error_code ec;
  if (std::filesystem::is_regular_file(file, ec)) return file.string();
  const bool exists = std::filesystem::exists(file, ec);
  r.fail(key, "an existing " + kind + " (relative to the case)",
         "'" + name + "' (" + (exists ? "not a file: " : "no such file: ") +
             std::filesystem::absolute(file, ec).lexically_normal().string() + ")");
}

std::string exact_text(double v) {
  // The shortest text that reads back as the same double (0.33, not
  // 0.33000000000000002): std::to_chars without a precision.
  char buf[64];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return ec == std::errc() ? std::string(buf, end) : std::string("nan");
}

std::vector<Channel> read_channel_list(const YamlReader& r, const std::string& key) {
  const YAML::Node n = r.node(key);
  if (!n.IsSequence() || n.size() == 0) r.fail(key, "a non-empty list of channel names", "something else");
  std::vector<Channel> out;
  std::set<int> seen;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const std::string name = n[i].IsScalar() ? n[i].as<std::string>() : std::string("a non-scalar");
    int found = -1;
    for (int c = 0; c < kChannelCount; ++c)
      if (name == kChannelNames[c]) found = c;
    if (found < 0) r.fail(key, "channel names among phi, theta, psi, z, x, y", "'" + name + "'");
    if (!seen.insert(found).second) r.fail(key, "each channel once", "'" + name + "' twice");
    out.push_back(Channel(found));
  }
  return out;
}

}  // namespace qcd::app
