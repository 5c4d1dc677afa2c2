#include "app/interrupt.hpp"

#include <csignal>

#include <unistd.h>

#include "core/distributed.hpp"
#include "reports/gnuplot.hpp"

namespace qcd::app {

namespace {
std::atomic<bool> g_interrupted{false};
// A second Ctrl-C while the first is being honoured ends the process the
// default way (signal and raise are async-signal-safe).
extern "C" void set_interrupt_flag(int sig) {
  // Under mpirun only rank 0's flag steers the command; another rank's
  // signal reaches it through the next distributed loop (core/distributed.hpp).
  std::atomic<bool>& flag = qcd::distributed_rank() == 0 ? g_interrupted : qcd::distributed_local_stop();
  if (flag.exchange(true)) {
    std::signal(sig, SIG_DFL);
    std::raise(sig);
    return;
  }
  // write(2) is async-signal-safe; stdio is not.
  static const char kStopping[] = "\nqcd: stopping… (keeping what it has; Ctrl-C again to quit at once)\n";
  if (qcd::distributed_rank() > 0) return;
  const ssize_t written = write(STDERR_FILENO, kStopping, sizeof kStopping - 1);
  (void)written;
}
}  // namespace

std::atomic<bool>& interrupt_flag() { return g_interrupted; }

SigintScope::SigintScope() {
  g_interrupted.store(false);
  previous_ = std::signal(SIGINT, set_interrupt_flag);
  // SIGTERM too: what mpirun sends every rank on Ctrl-C, and a batch
  // scheduler at the end of a job's time.
  previous_term_ = std::signal(SIGTERM, set_interrupt_flag);
  qcd::distributed_local_stop().store(false);
  reports::set_render_interrupt(&g_interrupted);
}

SigintScope::~SigintScope() {
  reports::set_render_interrupt(nullptr);
  std::signal(SIGINT, previous_);
  std::signal(SIGTERM, previous_term_);
}

}  // namespace qcd::app
