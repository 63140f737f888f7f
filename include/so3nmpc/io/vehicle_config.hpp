#pragma once
// Reads a multirotor description from YAML into VehicleParams. The schema, with units, ranges
// and defaults, is documented in configs/vehicles/firefly.yaml; docs/conventions.md has the
// frames and sign conventions the numbers are in.
#include <string>

#include "so3nmpc/io/config_error.hpp"
#include "so3nmpc/model/vehicle_params.hpp"

namespace so3nmpc {

/// Parses the vehicle YAML in `yaml_text`. `source_name` names the text in error messages and
/// gives the default vehicle name (its file stem). Unknown or duplicate keys, missing required
/// keys, non-numbers (including quoted numbers), non-finite values, wrong list lengths, values
/// out of range and everything validate() rejects throw ConfigError naming the field and value.
/// The result always passes validate().
VehicleParams parseVehicleConfig(const std::string& yaml_text, const std::string& source_name);

/// Reads and parses the file at `path`; ConfigError also if it cannot be read.
VehicleParams loadVehicleConfig(const std::string& path);

}  // namespace so3nmpc
