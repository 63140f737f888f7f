#pragma once
// Pieces the subcommands share: the vehicle option and the terminal progress line.
#include <chrono>
#include <string>

#include "so3nmpc/model/vehicle_params.hpp"

namespace so3nmpc::cli {

/// The vehicle file at `path` (ConfigError naming the file and field if it is bad), or the
/// paper's Firefly when `path` is empty.
VehicleParams loadVehicleOrDefault(const std::string& path);

/// A "\r"-updated progress line on stderr, shown only when stderr is a terminal and the run
/// is long enough to be worth it.
class ProgressLine {
 public:
  ProgressLine(std::string label, double duration_s, double min_duration_s = 3.0);
  ~ProgressLine();
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

  bool enabled() const { return enabled_; }
  /// Redraws at most every 100 ms of wall time.
  void update(double t_s);
  /// Clears the line (also done by the destructor).
  void finish();

 private:
  std::string label_;
  double duration_s_;
  bool enabled_;
  bool shown_ = false;
  std::chrono::steady_clock::time_point last_draw_{};
};

}  // namespace so3nmpc::cli
