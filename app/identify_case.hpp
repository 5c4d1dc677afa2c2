#pragma once
/// The case file of `qcd identify` (issue 6): vehicle structure, the
/// `identification` section (free parameters with bounds and priors, the
/// CSV column mapping and units, time windows, solver settings), and the
/// reading of a flight log with that mapping.
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/csv.hpp"
#include "design/identify.hpp"

namespace qcd::app {

/// How the columns of a flight-log CSV map onto the identification signals.
struct LogColumns {
  std::string time = "time_s";
  double time_scale = 1.0;  ///< to seconds (time_unit s | ms | us)
  std::vector<std::string> gyro = {"gyro_x_radps", "gyro_y_radps", "gyro_z_radps"};
  double gyro_scale = 1.0;  ///< to rad/s (gyro_unit rad/s | deg/s)
  std::string accel_z = "acc_z_mps2";
  double accel_scale = 1.0;  ///< to m/s² (accel_unit m/s^2 | g)
  std::vector<std::string> motors = {"motor_m1_pwm", "motor_m2_pwm", "motor_m3_pwm", "motor_m4_pwm"};
  double motor_full_scale = 65536.0;  ///< command = raw / motor_full_scale
};

/// A thrust curve to compare the fit with (from the case, e.g. the literature).
struct ReferenceCurve {
  std::string name;
  double c0 = 0.0, c1 = 0.0, c2 = 0.0;
};

/// One flight of a joint identification (`identification.logs`).
struct LogSpec {
  std::string name;  ///< names its nuisance terms ("tau_bx[log10]")
  std::string file;  ///< resolved against the case's folder
  std::vector<std::pair<double, double>> windows;  ///< empty: all of it
};

/// Held-out data to predict (`identification.validation`, or --validate).
struct ValidationSpec {
  std::string name;  ///< a fitted log's name (its nuisance terms apply) or a new one
  std::string file;
  std::vector<std::pair<double, double>> windows;  ///< empty: all of it
  int fitted_log = -1;  ///< index in IdentifyCase::logs when it names one
};

struct IdentifyCase {
  std::string path, name, description;
  LogColumns columns;
  design::IdentificationOptions options;  ///< vehicle, free parameters, windows, solver settings
  std::vector<ReferenceCurve> reference_curves;
  std::vector<LogSpec> logs;              ///< empty: one log, given by --data (windows in options)
  std::vector<ValidationSpec> validation;
  double validation_horizon = 0.05;       ///< s, open-loop prediction horizon
  std::string reference_name;             ///< the reference set to predict with (empty: none)
  bool motor_lag_given = false;           ///< the case sets vehicle.actuator.motor_lag (not a preset's guess)
  QuadParams reference_vehicle;
};

/// Loads and validates a case (top-level keys: name, description, vehicle,
/// identification). Throws InputError naming file, line and key.
IdentifyCase load_identify_case(const std::string& path);

/// Reads a flight log with the case's column mapping; rejects missing
/// columns, non-finite values and non-increasing time (InputError naming
/// the file and the data row).
design::FlightLog read_flight_log(const std::string& csv_path, const LogColumns& columns);
/// The same from a table already read (table.path names it in errors): the
/// Python module's logs given as arrays. The table must hold every column of
/// log_column_names(); its values finite (read_csv's checks).
design::FlightLog flight_log_of(const CsvTable& table, const LogColumns& columns);
/// The columns a flight log needs under the mapping: time, acc_z, gyro ×3, motors ×4.
std::vector<std::string> log_column_names(const LogColumns& columns);

/// The flights of an identification, each log read and checked once.
struct IdentifyLogs {
  std::vector<design::LogInput> inputs;             ///< the flights to fit, in order
  std::vector<std::string> files;                   ///< their names, in order
  std::vector<ValidationSpec> validation;           ///< the case's held-out logs, then `validate`'s
  std::map<std::string, design::FlightLog> read;    ///< every log, by file name
};

/// The case's logs (identification.logs), or, when it lists none, the one
/// log `data` names: a CSV path read here, or with `data_log` a log already
/// in memory under that name; then the held-out logs, the case's and each
/// CSV of `validate`. Each log is read once and checked (finite values,
/// increasing time), each window against its log. `data_flag` and
/// `validate_flag` name the arguments in messages ("--data", "--validate").
/// Whether data is required or excluded the caller checks.
IdentifyLogs read_identify_logs(const IdentifyCase& c, const std::string& data, const design::FlightLog* data_log,
                                const std::vector<std::string>& validate, const std::string& data_flag,
                                const std::string& validate_flag);
/// The identification of those logs (one log of a case without
/// identification.logs is fitted as identify(log) fits it).
design::IdentificationSummary identify_logs(const IdentifyCase& c, const IdentifyLogs& logs,
                                            const design::IdentificationOptions& options);

/// The identify command's warnings about the case itself (a motor lag held
/// at a preset's guess), first in s->warnings.
void add_case_warnings(const IdentifyCase& c, design::IdentificationSummary* s);

/// Prediction of each held-out log (`identification.validation`, --validate)
/// by the fitted set (a fitted log's own model terms on its held-out
/// windows), the case's reference vehicle and hold; `logs` by file name.
std::vector<design::ValidationResult> validate_fit(const IdentifyCase& c, const design::IdentificationSummary& s,
                                                   const std::vector<ValidationSpec>& validation,
                                                   const std::map<std::string, design::FlightLog>& logs);
/// One validation's entry of identification.json.
nlohmann::json validation_json(const design::ValidationResult& v);

/// identification.json (SPEC §10) of a fit on `files` (the logs' names, in
/// order), with "vehicle_problem" when the fitted vehicle is not physical and
/// the validations' entries.
nlohmann::json identification_json(const IdentifyCase& c, const design::IdentificationSummary& s,
                                   const std::vector<std::string>& files,
                                   const std::vector<design::ValidationResult>& validation);

/// Checks the case's windows against the log: each must overlap the logged
/// time span (InputError naming the window otherwise).
void check_windows(const IdentifyCase& c, const design::FlightLog& log, const std::string& csv_path);
/// The same for a list of windows under `key` of the identification section.
void check_windows(const std::string& where, const std::vector<std::pair<double, double>>& windows,
                   const design::FlightLog& log, const std::string& csv_path);

}  // namespace qcd::app
