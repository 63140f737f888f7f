#pragma once
// log.csv: one row per controller step, one header row whose names carry the units.
#include <ostream>
#include <string>
#include <vector>

#include "so3nmpc/scenario/metrics.hpp"

namespace so3nmpc {

/// The header of log.csv for `rotor_count` rotors, in column order: t_s; p_{x,y,z}_m;
/// v_{x,y,z}_m_s; q_{w,x,y,z}; R_WB_{row}{col}; omega_{x,y,z}_rad_s; p_ref_{x,y,z}_m;
/// v_ref_{x,y,z}_m_s; yaw_ref_rad; R_d_{row}{col}; omega_d_{x,y,z}_rad_s; thrust_d_N;
/// thrust_cmd_{i}_N; thrust_{i}_N (delivered); status; command_valid; compute_time_us;
/// qp_iterations; objective; max_slack.
std::vector<std::string> logColumns(int rotor_count);

/// Writes the header and every row of `log`.
void writeLogCsv(const RunLog& log, std::ostream& out);
/// Same, to a file; throws std::runtime_error naming `path` if it cannot be written.
void writeLogCsv(const RunLog& log, const std::string& path);

}  // namespace so3nmpc
