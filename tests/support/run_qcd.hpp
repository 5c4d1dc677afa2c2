#pragma once
// Runs the `qcd` binary under test (QCD_EXE, defined by the test's CMake
// target) and captures its exit status and its stdout and stderr together.
#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace qcd::testing {

struct CommandRun {
  int status;
  std::string output;  // stdout and stderr together
};

/// Runs a shell command line, stdout and stderr together.
inline CommandRun run_shell(const std::string& command) {
  const std::string cmd = command + " 2>&1";
  CommandRun r{-1, {}};
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return r;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, pipe)) r.output += buf;
  const int raw = pclose(pipe);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return r;
}

inline CommandRun run_qcd(const std::string& args) { return run_shell(std::string(QCD_EXE) + " " + args); }

/// `mpirun -np N` with the flags CI needs (it runs as root, on a machine
/// with fewer cores than some tests' ranks), when the build has MPI.
#ifdef QCD_MPIEXEC
inline std::string mpirun(int ranks) {
  return std::string(QCD_MPIEXEC) + " --allow-run-as-root --oversubscribe -np " + std::to_string(ranks) + " ";
}

/// Runs `qcd ARGS` on `ranks` MPI processes.
inline CommandRun run_qcd_mpi(int ranks, const std::string& args) {
  return run_shell(mpirun(ranks) + QCD_EXE + " " + args);
}
#define QCD_SKIP_WITHOUT_MPI() (void)0
#else
#define QCD_SKIP_WITHOUT_MPI() GTEST_SKIP() << "built without MPI (-DQCD_WITH_MPI=OFF)"
#endif

}  // namespace qcd::testing
