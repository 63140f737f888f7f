#pragma once
// Detects a lost rotor from what the plant reports (the state estimate) and what was commanded.
//
// Each sample gives the measured angular acceleration by differencing omega over the sample
// interval and compares it with the model's prediction over the same interval,
//   r = (omega_k - omega_{k-1}) / dt - J^-1 (M(f_avg) - w x J w),   w = (omega_k + omega_{k-1})/2,
// where f_avg is the mean thrust the motors delivered over the interval according to the
// first-order lag of the plant (tau_up / tau_down, exact for a held command) applied to the
// clamped commands. A rotor i losing thrust df leaves r = -df J^-1 m_i (m_i: rotor i's moment
// column of Vehicle::allocation()), so r is low-pass filtered (the difference of gyro noise is
// large) and projected on each column c_i = J^-1 m_i: the thrust-loss estimate is
// df_i = -c_i.r / |c_i|^2, and the share of |r|^2 it explains is fit_i = (c_i.r)^2/(|c_i|^2 |r|^2).
// Rotor i is declared failed once df_i >= loss_threshold with fit_i >= min_fit and i the best
// fitting rotor, continuously for hold_time. The decision is latched until reset().
// Everything after construction is allocation-free.
#include "so3nmpc/control/controller.hpp"
#include "so3nmpc/core/types.hpp"
#include "so3nmpc/model/vehicle.hpp"

namespace so3nmpc {

/// Tuning; the defaults are set for the Firefly at 200 Hz with sigma_omega = 0.005 rad/s (see
/// docs/outer_loop.md for how they were chosen and the delays they give).
struct FailureDetectorSettings {
  /// First-order filter on the residual [s]: smaller reacts sooner, passes more gyro noise.
  double filter_time_constant_s = 0.02;
  /// Estimated thrust loss that counts as a failure [N] (hover is m g / n = 2.5 N per rotor
  /// on the Firefly; the filtered noise gives about 0.05 N).
  double loss_threshold_N = 1.0;
  /// Share of the residual the rotor's column must explain (0..1): a rotor loss is a single
  /// column; a model error or a disturbance generally is not.
  double min_fit = 0.8;
  /// The same rotor must satisfy both tests this long before it is declared [s].
  double hold_time_s = 0.02;
  /// A longer gap between samples restarts the differencing [s].
  double max_dt_s = 0.05;
  /// No decision for this long after a (re)start [s]: the motors' real thrusts are unknown
  /// then (the model starts them at the command) and the filter has not settled; five
  /// motor-down time constants make the start-up error e^-5 of its size.
  double warmup_s = 0.15;
  /// Predict delivered thrust through the motors' lag (false: thrust = command).
  bool model_motor_lag = true;
};

/// Empty if usable, else a message naming the field and value.
std::string validate(const FailureDetectorSettings& s);

class RotorFailureDetector {
 public:
  /// Throws std::invalid_argument naming the field for unusable settings.
  explicit RotorFailureDetector(const Vehicle& vehicle, const FailureDetectorSettings& s = {});

  /// One sample: the estimate at x.t_s and the thrust command sent with it (held until the next
  /// call). Returns the failed rotor once declared (latched), else -1. A non-finite estimate or
  /// command, or a wrong-sized command, is skipped and restarts the differencing.
  int update(const StateEstimate& x, const RotorVec& thrust_cmd_N);
  void reset();

  bool detected() const { return failed_ >= 0; }
  int failedRotor() const { return failed_; }
  /// Time of the sample that declared the failure (NaN before).
  double detectionTime() const { return t_detect_; }
  /// Filtered angular-acceleration residual [rad/s^2].
  const Vec3& residual() const { return r_filt_; }
  /// Per-rotor thrust-loss estimates from the filtered residual [N].
  const RotorVec& lossEstimate() const { return loss_; }
  /// Delivered thrust the model predicts at the last sample [N].
  const RotorVec& modelThrust() const { return f_model_; }
  const FailureDetectorSettings& settings() const { return s_; }

 private:
  void evaluate(double t_s);

  FailureDetectorSettings s_;
  int n_;
  double f_min_, f_max_, tau_up_, tau_down_;
  Mat3 J_, J_inv_;
  Mat3xU M_;          ///< moment columns
  Mat3xU C_;          ///< J^-1 M
  RotorVec c_norm2_;  ///< |c_i|^2

  bool have_prev_ = false;
  double t_prev_ = 0.0;
  double t_start_ = 0.0;  ///< time of the last (re)start
  Vec3 omega_prev_ = Vec3::Zero();
  RotorVec f_model_, f_cmd_;
  Vec3 r_filt_ = Vec3::Zero();
  RotorVec loss_;
  int candidate_ = -1;
  double candidate_since_ = 0.0;
  int failed_ = -1;
  double t_detect_;
};

}  // namespace so3nmpc
