#pragma once
// Reads the NMPC attitude controller's settings from YAML. The schema, with units, ranges and
// defaults, is documented in configs/controllers/nmpc.yaml (which equals the defaults).
#include <string>

#include "so3nmpc/io/config_error.hpp"
#include "so3nmpc/nmpc/nmpc_attitude_controller.hpp"

namespace so3nmpc {

/// Parses `yaml_text`; `source_name` names the text in error messages. Every key is optional
/// (missing = the default of NmpcControllerSettings). Unknown or duplicate keys, wrong types
/// (quoted numbers included), non-finite values, wrong list lengths, unknown names and
/// everything nmpc::validate() rejects throw ConfigError naming the field, the value and, where
/// known, the line. The result always passes nmpc::validate().
nmpc::NmpcControllerSettings parseNmpcConfig(const std::string& yaml_text,
                                             const std::string& source_name);

/// Reads and parses the file at `path`; ConfigError also if it cannot be read.
nmpc::NmpcControllerSettings loadNmpcConfig(const std::string& path);

}  // namespace so3nmpc
