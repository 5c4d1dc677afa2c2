#pragma once
/// Ctrl-C for long commands (synthesize, identify, bound, certify, reproduce):
/// while a SigintScope is alive, SIGINT sets interrupt_flag() instead of
/// killing the process; the libraries poll the flag (their Options take a
/// pointer to it) and return the best result so far, which the command
/// writes marked as partial. A second SIGINT before the command has finished
/// ends the process as SIGINT does by default.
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
};

}  // namespace qcd::app
