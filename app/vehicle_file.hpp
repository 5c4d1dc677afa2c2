#pragma once
/// Vehicles by value (SPEC §14): the mapping `vehicle:` a case reads, written
/// so that it reads back to the same QuadParams bit for bit, and vehicle
/// files (`vehicle.yaml`, written by `qcd identify`) that a case names with
/// `vehicle: path`.
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/params.hpp"

namespace qcd::app {

class YamlReader;

/// The vehicle as a block mapping, one key per line, each line prefixed by
/// `indent`: name, source, m, g, l, Jxx, Jyy, Jzz, Jr, kf, km, actuator,
/// rotors and yaw_per_thrust — every number in its shortest round-trip text,
/// so that read_vehicle() of it gives back `p` field for field.
std::string vehicle_mapping_yaml(const QuadParams& p, const std::string& indent);

/// One parameter range of a vehicle file's `uncertainty:` box, as read.
struct UncertaintyRange {
  std::string name;  ///< a certify parameter name (m, Jxx, …)
  double lower = 0.0, upper = 0.0;
};

/// A mapping of parameter name → [lo, hi] (lo <= hi), in the file's order:
/// a vehicle file's `uncertainty:`, a controller file's certificate box.
std::vector<UncertaintyRange> read_ranges(const YamlReader& mapping);

/// A vehicle file: a top-level `vehicle:` mapping and, optionally,
/// `uncertainty:` (parameter → [lo, hi], the identification's intervals).
struct VehicleFile {
  QuadParams vehicle;
  std::vector<UncertaintyRange> uncertainty;  ///< empty without an `uncertainty:` box
  std::string path;
  std::string uncertainty_where;  ///< "file:line:col: key 'uncertainty'", for messages about the box
};

/// Reads a vehicle file; InputError naming file, line and key.
VehicleFile read_vehicle_file(const std::string& path);

/// Whether `text`, the scalar of a `vehicle:` key, names a file rather than a
/// named vehicle: it ends in .yaml or .yml, or contains a '/'.
bool names_a_file(const std::string& text);

}  // namespace qcd::app
