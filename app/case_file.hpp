#pragma once
/// Case files (cases/*.yaml): the vehicle, the run and what drives it.
/// Loading validates everything; errors are InputError naming file, line and key.
#include <optional>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "app/closed_loop_case.hpp"
#include "app/vehicle_file.hpp"
#include "core/params.hpp"
#include "core/simulate.hpp"
#include "core/state.hpp"

namespace qcd::app {

class YamlReader;

/// Open-loop input schedule, rows held from their time to the next.
struct InputSchedule {
  std::vector<double> times;
  std::vector<Vec4<double>> inputs;
};

struct Case {
  std::string path;         ///< the file it came from
  std::string name;         ///< `name`, default the file's stem
  std::string description;  ///< `description`, free text
  QuadParams vehicle;
  /// `vehicle: path` (SPEC §14): the vehicle file, with the uncertainty box it
  /// may carry (certify and design read it as P where certify.parameters is absent).
  std::optional<VehicleFile> vehicle_file;
  SimOptions sim;
  Vec12<double> initial_state = Vec12<double>::Zero();
  std::string controller = "open_loop";  ///< `controller` (type)
  InputSchedule inputs;                  ///< for open_loop
  /// For the closed-loop types (pfoid_smc_bs, pid_smc, smc_bs): the controller,
  /// trajectory, disturbances and warnings (app/closed_loop_case.hpp).
  std::optional<ClosedLoopSpec> closed_loop;

  /// The parsed document, for the sections that commands read themselves
  /// (kSectionKeys): each command validates its own section strictly.
  YAML::Node document;
  std::string base_dir;  ///< relative paths in the case resolve against this
  std::string duration_where;  ///< "file:line: duration", for limits checked after loading
  bool has_section(const std::string& key) const { return static_cast<bool>(document[key]); }
};

/// The most control steps (duration / dt_ctrl) one run may take in a command
/// that holds its runs in memory (a record of about 2 KB per step: 2·10⁶
/// steps, 2000 s at 1 ms, need about 4 GB).
inline constexpr long kMaxRunSteps = 2'000'000;
/// The most steps of a run `qcd simulate` streams to disk (memory independent
/// of the duration; 10⁸ steps are 27.8 h at 1 ms).
inline constexpr long kMaxStreamedSteps = 100'000'000;
/// Throws InputError at `where` when `sim` would take more than `max_steps`.
void check_run_length(const SimOptions& sim, const std::string& where, long max_steps = kMaxRunSteps);

/// Top-level keys that belong to a command's own section parser rather than
/// to the common part read by load_case (add a key here when a command
/// gains a section). A key that is neither is an error.
inline const std::vector<std::string> kSectionKeys = {
    "trajectory", "disturbances", "gains", "scenarios", "synthesis", "fit",
    "identification", "bound", "certify", "falsification", "seed", "reproduction", "requirements", "design"};

/// Throws InputError unless the case has a closed-loop controller; `purpose`
/// ends the message ("whose gains are certified", "to falsify").
void require_closed_loop(const Case& c, const std::string& purpose);
/// Throws InputError "missing required section 'key'" (+ " (why)") when absent.
void require_section(const Case& c, const std::string& key, const std::string& why = "");

/// A reader for one section of a loaded case (throws when it is missing).
YamlReader case_section(const Case& c, const std::string& key);

/// Loads and validates a case file; a run longer than `max_steps` control
/// steps is an InputError (kMaxStreamedSteps for `qcd simulate`, which keeps
/// nothing per step).
Case load_case(const std::string& path, long max_steps = kMaxRunSteps);
/// The same from YAML text; `origin` names it in errors, relative paths
/// inside resolve against `base_dir`.
Case parse_case(const std::string& text, const std::string& origin, const std::string& base_dir = ".");

/// Reads `vehicle:` — a named set ("paper") or a mapping with an optional
/// `preset` and explicit values (SPEC §2). Validates physical sanity.
QuadParams read_vehicle(const YamlReader& root, const std::string& key);
/// The path of the vehicle file `key` names (relative to root's file), "" when
/// it names a vehicle or holds a mapping; InputError when the file is missing.
std::string vehicle_file_path(const YamlReader& root, const std::string& key);
/// Reads the open-loop input file (SPEC §10): columns t, u_z, u_phi, u_theta, u_psi.
InputSchedule read_input_csv(const std::string& path);

}  // namespace qcd::app
