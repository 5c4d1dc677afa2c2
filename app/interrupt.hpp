#pragma once
/// Ctrl-C for long commands (simulate, synthesize, identify, bound, certify,
/// falsify, design, reproduce): while a SigintScope is alive — the whole
/// command, its figures included — SIGINT (or SIGTERM) sets interrupt_flag() instead of
/// killing the process and prints "qcd: stopping…"; the libraries poll the
/// flag (their Options take a pointer to it, closed-loop runs every 64
/// steps), render_svg() skips the figures still to draw, and the command
/// writes what it has marked as partial. A second SIGINT before the command
/// has finished ends the process as SIGINT does by default.
#include <atomic>

namespace qcd::app {

/// The flag SIGINT sets; cleared when a SigintScope starts.
std::atomic<bool>& interrupt_flag();

/// Installs the SIGINT handler for its lifetime and restores the previous one.
class SigintScope {
 public:
  SigintScope();
  ~SigintScope();
  SigintScope(const SigintScope&) = delete;
  SigintScope& operator=(const SigintScope&) = delete;

 private:
  void (*previous_)(int);
  void (*previous_term_)(int);
};

}  // namespace qcd::app
