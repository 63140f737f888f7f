#pragma once
// Recorded flights as references: EuRoC ground-truth CSV or TUM pose text files turned into a
// ReferenceSource with position, velocity, acceleration, jerk, heading and heading rate.
//
// Pipeline (each step documented in docs/outer_loop.md):
//  1. parse: EuRoC `t[ns], px, py, pz, ...` (comma separated, >= 4 columns, '#' header) or TUM
//     `t[s] tx ty tz qx qy qz qw` (whitespace separated, >= 4 columns); only time and position
//     are used. Timestamps must increase strictly; errors name the file and the line;
//  2. outliers: a Hampel test on the raw samples flags a coordinate farther than
//     max(outlier_threshold, 3 x 1.4826 x MAD) from the median of its +-outlier_window
//     neighbourhood (EuRoC positions have short glitches); flagged values are replaced by
//     linear interpolation between the nearest good samples;
//  3. resample onto a uniform grid (linear interpolation);
//  4. smooth and differentiate with a Savitzky-Golay filter (local polynomial least squares,
//     centred; one-sided at the ends) giving p, v, a, j on the grid;
//  5. heading along the smoothed horizontal velocity, with the exact rate
//     (v_x a_y - v_y a_x)/|v_xy|^2, where the recorded speed reaches min_heading_speed; across
//     slower stretches it turns at a constant rate between the headings either side (no jumps),
//     and it is held before the first and after the last fast sample;
//  6. optional time scaling: time_scale = 2 flies the recording at half speed (v/2, a/4, j/8);
//  7. optional feasibility check against a ThrustEnvelope: the first sample whose acceleration
//     the vehicle cannot produce is rejected with its time and value, and the smallest
//     time_scale that would fit is suggested.
// sample() interpolates between grid points (cubic Hermite on p, v, a and heading) and never
// allocates; before the start it holds the first point, after the end the last, at rest.
#include <optional>
#include <string>
#include <vector>

#include "so3nmpc/control/position_lqr.hpp"
#include "so3nmpc/control/reference.hpp"
#include "so3nmpc/io/config_error.hpp"

namespace so3nmpc {

enum class TrajectoryFormat {
  kAuto,   ///< comma-separated rows are EuRoC, whitespace-separated rows TUM
  kEuroc,  ///< timestamps in nanoseconds
  kTum,    ///< timestamps in seconds
};

struct RecordedTrajectoryOptions {
  TrajectoryFormat format = TrajectoryFormat::kAuto;
  double sample_period_s = 0.01;       ///< grid the recording is resampled onto
  double smoothing_window_s = 0.5;     ///< Savitzky-Golay window, full width
  int polynomial_order = 4;            ///< >= 3 so the jerk is a fitted quantity
  double outlier_threshold_m = 0.05;   ///< smallest deviation from the median that is a glitch
  double outlier_window_s = 0.1;       ///< Hampel neighbourhood, each side
  double max_gap_s = 0.5;              ///< a longer pause between raw samples is an error
  double time_scale = 1.0;             ///< > 1 slows the recording down
  double start_time_s = 0.0;           ///< controller time at which the recording starts
  bool start_at_origin = false;        ///< subtract the first position before adding offset_W
  Vec3 offset_W = Vec3::Zero();
  double min_heading_speed_m_s = 0.2;  ///< below this the heading is held
  /// When set, reject a reference whose acceleration leaves the envelope.
  std::optional<ThrustEnvelope> envelope;
};

class RecordedTrajectory final : public ReferenceSource {
 public:
  FlatReference sample(double t_s, const StateEstimate& x) override;
  /// The reference at controller time t_s (stateless).
  FlatReference at(double t_s) const;

  /// Controller time of the first and last grid point [s].
  double startTime() const { return start_s_; }
  double endTime() const { return start_s_ + dt_ * static_cast<double>(p_.size() - 1); }
  std::size_t gridSize() const { return p_.size(); }
  /// Grid spacing in controller time (sample_period x time_scale) [s].
  double gridPeriod() const { return dt_; }
  const std::string& source() const { return source_; }
  /// Raw samples the Hampel filter replaced.
  int outliersReplaced() const { return outliers_; }
  /// Largest |a| and speed on the grid [m/s^2, m/s].
  double maxAcceleration() const { return max_accel_; }
  double maxSpeed() const { return max_speed_; }

 private:
  friend RecordedTrajectory parseRecordedTrajectory(const std::string&, const std::string&,
                                                    const RecordedTrajectoryOptions&);
  RecordedTrajectory() = default;

  std::string source_;
  double start_s_ = 0.0, dt_ = 0.01;
  std::vector<Vec3> p_, v_, a_, j_;
  std::vector<double> yaw_, yaw_rate_;  ///< yaw unwrapped
  int outliers_ = 0;
  double max_accel_ = 0.0, max_speed_ = 0.0;
};

/// Parses `text` (the contents of a recording); `source_name` names it in error messages.
/// Throws ConfigError: unreadable rows (with the line), unusable options (naming the option),
/// too short a recording, an infeasible reference (with the time and value).
RecordedTrajectory parseRecordedTrajectory(const std::string& text,
                                           const std::string& source_name,
                                           const RecordedTrajectoryOptions& options = {});

/// Reads the file at `path` and parses it; ConfigError also if it cannot be read.
RecordedTrajectory loadRecordedTrajectory(const std::string& path,
                                          const RecordedTrajectoryOptions& options = {});

}  // namespace so3nmpc
