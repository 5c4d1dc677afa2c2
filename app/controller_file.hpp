#pragma once
/// The controller file (SPEC §14), DIR/gains.yaml of `qcd synthesize` and
/// `qcd design`: everything that decides what flies — the law's type, each
/// channel's gains and orders, the reaching form, the switching function and
/// Φ, the tilt limit, the thrust floor, the command filter, the fractional
/// operators, dt_ctrl, the nominal vehicle the law cancels with (by value)
/// and, when a certificate was made for it, the box it was made over.
///
///     controller:
///       type: pfoid_smc_bs
///       reaching: first_order
///       switching: tanh
///       boundary_layer: 1
///       …
///       dt_ctrl: 0.001
///       nominal_vehicle: {…every value…}
///       gains: {phi: {kp: …, ki: …, kd: …, kf: …, lambda: …, k: …, gamma: …, eta: …, a: …, b: …}, …}
///     certificate: {box: {m: [lo, hi], …}, T_max: null, covers: "…"}   # optional
///
/// A case flies it with `controller: path/to/gains.yaml`; reading it back
/// gives the ControllerConfig that was written, bit for bit, and a file that
/// lacks a key is refused naming it.
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "app/vehicle_file.hpp"
#include "core/controllers/controller.hpp"

namespace qcd::app {

class YamlReader;

/// What a certificate said of the controller when the file was written: the
/// box P it was made over, the motor lags it covers and what it proves.
struct CertificateRecord {
  std::vector<UncertaintyRange> box;  ///< certify parameter → [lo, hi]
  std::optional<double> t_max;        ///< largest motor lag covered; none: a plant without actuator lag
  std::string covers;                 ///< what was proved, in words
  std::string verdict;                ///< holds | violated | undecided
};

struct ControllerFile {
  ControllerConfig<double> config;  ///< smooth_limits is always false: a file is what flies
  double dt_ctrl = 1e-3;            ///< the control period the law was designed and checked at (s)
  std::optional<CertificateRecord> certificate;
};

/// YAML text of a controller file; `comment` lines first, each prefixed "# ".
std::string controller_file_yaml(const ControllerFile& file, const std::string& comment);
/// Only the `gains:` mapping's channel lines (phi … y), each prefixed by `indent`.
std::string gains_mapping_yaml(const std::array<ChannelGains<double>, kChannelCount>& gains, const std::string& indent);

/// Whether two controller files fly the same law, bit for bit (every gain,
/// setting, fractional option, nominal-vehicle value and certificate field);
/// false with the first difference named in *difference.
bool same_controller(const ControllerFile& a, const ControllerFile& b, std::string* difference = nullptr);

/// Reads a controller file (every key required). Throws InputError naming file, line and key.
ControllerFile read_controller_file(const std::string& path);
/// The same from text; `origin` names it in errors, a relative nominal_vehicle file resolves against `base_dir`.
ControllerFile parse_controller_file(const std::string& text, const std::string& origin);

/// A `controller:` mapping's law, shared by case files and controller files.
/// With `defaults` (a case file) absent keys keep the seed's settings for the
/// type and the nominal vehicle defaults to *defaults; without (a controller
/// file) every key is required. `dt_ctrl` is read only without defaults.
ControllerConfig<double> read_controller_mapping(const YamlReader& c, const QuadParams* defaults, double* dt_ctrl);

}  // namespace qcd::app
