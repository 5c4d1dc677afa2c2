#pragma once
/// The one status shape of every operation's Summary (issue 21): what ended
/// it, beside the operation's own verdict (converged, holds, achieved …).
#include <string_view>

namespace qcd {

enum class Termination {
  completed,        ///< ran to its own end (converged or not: see the Summary's verdict)
  interrupted,      ///< stopped by the interrupt flag: the Summary holds the best so far (partial)
  out_of_budget,    ///< stopped by its simulation, box or time budget
  invalid_options,  ///< nothing ran; the message says what is wrong
};

constexpr std::string_view termination_name(Termination t) {
  switch (t) {
    case Termination::completed: return "completed";
    case Termination::interrupted: return "interrupted";
    case Termination::out_of_budget: return "out_of_budget";
    case Termination::invalid_options: return "invalid_options";
  }
  return "?";
}

}  // namespace qcd
