#pragma once
// Reads the LQR position loop's settings from YAML. The schema, with units, ranges and
// defaults, is documented in configs/controllers/position_lqr.yaml (which equals the defaults).
#include <string>

#include "so3nmpc/control/position_lqr.hpp"
#include "so3nmpc/io/config_error.hpp"

namespace so3nmpc {

/// Parses `yaml_text`; `source_name` names the text in error messages. Every key is optional
/// (missing = the default of PositionLqrSettings). Unknown or duplicate keys, wrong types,
/// non-finite values and everything validate(PositionLqrSettings) rejects throw ConfigError
/// naming the field, the value and, where known, the line.
PositionLqrSettings parsePositionLqrConfig(const std::string& yaml_text,
                                           const std::string& source_name);

/// Reads and parses the file at `path`; ConfigError also if it cannot be read.
PositionLqrSettings loadPositionLqrConfig(const std::string& path);

}  // namespace so3nmpc
