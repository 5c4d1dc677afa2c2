#pragma once
// Files of the tests: a fresh scratch folder under the build tree and a
// whole file as a string.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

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

}  // namespace qcd::testing
