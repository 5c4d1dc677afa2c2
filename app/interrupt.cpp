#include "app/interrupt.hpp"

#include <csignal>

#include <unistd.h>

#include "reports/gnuplot.hpp"

namespace qcd::app {

namespace {
std::atomic<bool> g_interrupted{false};
// A second Ctrl-C while the first is being honoured ends the process the
// default way (signal and raise are async-signal-safe).
extern "C" void set_interrupt_flag(int sig) {
  if (g_interrupted.exchange(true)) {
    std::signal(sig, SIG_DFL);
    std::raise(sig);
    return;
  }
  // write(2) is async-signal-safe; stdio is not.
  static const char kStopping[] = "\nqcd: stopping… (keeping what it has; Ctrl-C again to quit at once)\n";
  const ssize_t written = write(STDERR_FILENO, kStopping, sizeof kStopping - 1);
  (void)written;
}
}  // namespace

std::atomic<bool>& interrupt_flag() { return g_interrupted; }

SigintScope::SigintScope() {
  g_interrupted.store(false);
  previous_ = std::signal(SIGINT, set_interrupt_flag);
  reports::set_render_interrupt(&g_interrupted);
}

SigintScope::~SigintScope() {
  reports::set_render_interrupt(nullptr);
  std::signal(SIGINT, previous_);
}

}  // namespace qcd::app
