// The command line (issue 19's first items): --version, an unknown command
// that names itself and the list, and outputs that cannot be written: one
// message naming the path, exit 2, before any work and with nothing written.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "tests/support/files.hpp"
#include "tests/support/run_qcd.hpp"

namespace {

namespace fs = std::filesystem;
using qcd::testing::fresh_dir;
using qcd::testing::run_qcd;

const std::string kCase = std::string(QCD_SOURCE_DIR) + "/cases/paper/t1_smc_bs_nominal_sen0p1.yaml";

TEST(Cli, VersionFlagPrintsWhatTheVersionCommandPrints) {
  const auto flag = run_qcd("--version");
  const auto command = run_qcd("version");
  EXPECT_EQ(flag.status, 0) << flag.output;
  EXPECT_EQ(flag.output.rfind("qcd ", 0), 0u) << flag.output;
  EXPECT_EQ(flag.output, command.output);
}

TEST(Cli, AnUnknownCommandNamesItselfAndTheCommands) {
  const auto r = run_qcd("simulat x");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("unknown command 'simulat'"), std::string::npos) << r.output;
  for (const char* c : {"simulate", "reproduce", "bound", "certify", "falsify", "synthesize", "identify", "fracop"})
    EXPECT_NE(r.output.find(c), std::string::npos) << c << ": " << r.output;
}

TEST(Cli, AnOutputThatCannotBeWrittenIsOneMessageAndExitTwo) {
  const std::string dir = fresh_dir("cli_unwritable");
  const std::string file = dir + "/a_file";
  std::ofstream(file) << "not a folder\n";
  for (const std::string& out : {file + "/out", std::string("/proc/qcd_out"), file}) {
    for (const std::string& command : {"simulate " + kCase, "falsify " + std::string(QCD_SOURCE_DIR) +
                                                                 "/tests/verify/cases/falsify_gentle.yaml"}) {
      const auto r = run_qcd(command + " --out " + out);
      EXPECT_EQ(r.status, 2) << command << " --out " << out << ": " << r.output;
      EXPECT_NE(r.output.find("cannot write the output: " + out), std::string::npos) << r.output;
      EXPECT_EQ(r.output.find("internal error"), std::string::npos) << r.output;
      // Refused before any run: no progress line, no partial file beside it.
      EXPECT_EQ(r.output.find("falsify: screen"), std::string::npos) << r.output;
    }
  }
  EXPECT_EQ(qcd::testing::slurp(file), "not a folder\n");  // untouched
  EXPECT_FALSE(fs::exists("/proc/qcd_out"));
}

}  // namespace
