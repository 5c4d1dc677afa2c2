#pragma once
// Files of the tests: a fresh scratch folder under the build tree, a
// whole file as a string, and an edited copy of a shipped case.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

namespace qcd::testing {

/// QCD_BINARY_DIR/test_scratch/<relative>, emptied and created.
inline std::string fresh_dir(const std::string& relative) {
  const auto dir = std::filesystem::path(QCD_BINARY_DIR) / "test_scratch" / relative;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

/// The whole file (empty when it cannot be read).
inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Writes `out`: the file at `path` with each (from, to) replacement applied
/// once (a test's variant of a shipped case); a `from` not found fails the test.
inline std::string edited_copy(const std::string& path, const std::vector<std::pair<std::string, std::string>>& edits,
                               const std::string& out) {
  std::string text = slurp(path);
  for (const auto& [from, to] : edits) {
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
  }
  std::ofstream(out) << text;
  return out;
}

}  // namespace qcd::testing
