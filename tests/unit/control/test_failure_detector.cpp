// Rotor-failure detector on synthetic flights: the Firefly's attitude dynamics integrated here
// (Lie-group step for R, RK4 for omega, the plant's asymmetric first-order motor lag), flown by
// a simple geometric attitude controller through aggressive hover manoeuvres, with gyro noise.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>
#include <stdexcept>
#include <string>

#include "so3nmpc/control/failure_detector.hpp"
#include "so3nmpc/lie/so3.hpp"
#include "so3nmpc/model/attitude_dynamics.hpp"
#include "testing/alloc_counter.hpp"

namespace so3nmpc {
namespace {

const Vehicle& firefly() {
  static const Vehicle v(fireflyParams());
  return v;
}

constexpr double kSampleDt = 0.005;  // the plant reports at 200 Hz
constexpr int kSubsteps = 10;

struct FlightOptions {
  double gyro_sigma = 0.005;
  unsigned seed = 1;
  int failed_rotor = -1;
  double t_fail = 1e300;
  double efficiency_after_fail = 0.0;  ///< 0: the propeller is gone
  double aggressiveness = 1.0;         ///< scales the manoeuvre amplitudes
  int nan_sample = -1;                 ///< index of a sample whose gyro reading is NaN
};

struct FlightResult {
  int detected = -1;
  double t_detect = std::nan("");
  double max_loss_before_fail = 0.0;  ///< largest per-rotor loss estimate before t_fail [N]
  double max_rate = 0.0;              ///< to show the manoeuvre is aggressive [rad/s]
  double max_tilt = 0.0;              ///< [rad]
  double saturated_fraction = 0.0;    ///< samples with a rotor command at 0 or f_max
};

/// Desired attitude of the manoeuvre: roll/pitch swings of 20-23 deg at 0.65-0.8 Hz and a
/// +-34 deg heading swing, composed as Rz(psi) Rx(phi) Ry(theta).
Mat3 manoeuvre(double t, double k) {
  const double phi = k * 0.4 * std::sin(2 * M_PI * 0.8 * t);
  const double theta = k * 0.35 * std::sin(2 * M_PI * 0.65 * t + 1.0);
  const double psi = k * 0.6 * std::sin(2 * M_PI * 0.25 * t);
  return so3::exp(Vec3(0, 0, psi)) * so3::exp(Vec3(phi, 0, 0)) * so3::exp(Vec3(0, theta, 0));
}

FlightResult fly(const FlightOptions& o, double duration_s, RotorFailureDetector& det) {
  const Vehicle& v = firefly();
  const int n = v.rotorCount();
  const Mat3& J = v.inertia();
  // A has full row rank: A^+ = A^T (A A^T)^-1.
  const AllocationMatrix& A = v.allocation();
  const Eigen::Matrix4d AAt = A * A.transpose();
  const Eigen::Matrix<double, Eigen::Dynamic, 4, 0, kMaxRotors, 4> pinv =
      A.transpose() * AAt.inverse();
  const double tau_up = v.params().motor_tau_up_s, tau_down = v.params().motor_tau_down_s;
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> noise(0.0, o.gyro_sigma);

  Mat3 R = Mat3::Identity();
  Vec3 w = Vec3::Zero();
  RotorVec f = RotorVec::Constant(n, v.hoverThrustPerRotor());
  RotorVec eff = RotorVec::Ones(n);
  const double wn = 10.0, zeta = 0.8;  // attitude loop bandwidth [rad/s]
  FlightResult res;
  const int samples = static_cast<int>(std::lround(duration_s / kSampleDt));
  for (int k = 0; k <= samples; ++k) {
    const double t = k * kSampleDt;
    StateEstimate x;
    x.t_s = t;
    x.R_WB = R;
    x.omega_B = w + Vec3(noise(rng), noise(rng), noise(rng));
    if (k == o.nan_sample) x.omega_B.x() = std::nan("");
    // Geometric attitude control (Lee et al.) on the measured state, unaware of any failure.
    const Mat3 R_d = manoeuvre(t, o.aggressiveness);
    const Vec3 e_R = so3::attitudeError(R, R_d);
    const Vec3 wm = x.omega_B.allFinite() ? x.omega_B : w;
    const Vec3 M = -(wn * wn) * (J * e_R) - (2 * zeta * wn) * (J * wm) + wm.cross(J * wm);
    const double T = v.mass() * kGravity / std::max(0.5, R(2, 2));
    Vec4 wrench;
    wrench << T, M;
    RotorVec f_cmd = (pinv * wrench).cwiseMax(0.0).cwiseMin(v.params().f_max_N);

    det.update(x, f_cmd);
    if (det.detected() && res.detected < 0) {
      res.detected = det.failedRotor();
      res.t_detect = det.detectionTime();
    }
    if (t < o.t_fail && t >= det.settings().warmup_s)
      res.max_loss_before_fail = std::max(res.max_loss_before_fail, det.lossEstimate().maxCoeff());
    res.max_rate = std::max(res.max_rate, w.norm());
    res.max_tilt = std::max(res.max_tilt, std::acos(std::clamp(R(2, 2), -1.0, 1.0)));
    if ((f_cmd.array() <= 0.0).any() || (f_cmd.array() >= v.params().f_max_N).any())
      res.saturated_fraction += 1.0 / (samples + 1);

    // Truth over the sample: motor lag exact per substep, RK4 on omega with the substep's mean
    // thrust, R <- R exp(h w_mid).
    const double h = kSampleDt / kSubsteps;
    for (int s = 0; s < kSubsteps; ++s) {
      const double ts = t + s * h;
      if (o.failed_rotor >= 0 && ts >= o.t_fail) eff(o.failed_rotor) = o.efficiency_after_fail;
      RotorVec f_mean(n);
      for (int i = 0; i < n; ++i) {
        const double tau = f_cmd(i) > f(i) ? tau_up : tau_down;
        const double e = std::exp(-h / tau);
        f_mean(i) = f_cmd(i) + (f(i) - f_cmd(i)) * (tau / h) * (1.0 - e);
        f(i) = f_cmd(i) + (f(i) - f_cmd(i)) * e;
      }
      const Vec3 moment = v.momentAllocation() * eff.cwiseProduct(f_mean);
      auto wdot = [&](const Vec3& ww) { return angularAcceleration(v, ww, moment); };
      const Vec3 k1 = wdot(w), k2 = wdot(w + 0.5 * h * k1), k3 = wdot(w + 0.5 * h * k2),
                 k4 = wdot(w + h * k3);
      const Vec3 w_new = w + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
      R = R * so3::exp(0.5 * h * (w + w_new));
      w = w_new;
    }
  }
  return res;
}

TEST(FailureDetector, DetectsEachRotorQuickly) {
  double worst = 0.0;
  for (int i = 0; i < firefly().rotorCount(); ++i) {
    RotorFailureDetector det(firefly());
    FlightOptions o;
    o.seed = 10 + static_cast<unsigned>(i);
    o.failed_rotor = i;
    o.t_fail = 2.0 + 0.0013 * i;  // between samples, at different phases of the manoeuvre
    const FlightResult r = fly(o, o.t_fail + 0.5, det);
    ASSERT_EQ(r.detected, i) << "rotor " << i;
    const double delay = r.t_detect - o.t_fail;
    EXPECT_GT(delay, 0.0) << "declared before the failure, rotor " << i;
    EXPECT_LT(delay, 0.045) << "rotor " << i;
    worst = std::max(worst, delay);
    std::cout << "rotor " << i << ": detected after " << 1e3 * delay << " ms\n";
    RecordProperty("delay_ms_rotor_" + std::to_string(i), std::to_string(1e3 * delay));
  }
  std::cout << "worst detection delay " << 1e3 * worst << " ms\n";
}

TEST(FailureDetector, NoFalseAlarmInTenSecondsOfAggressiveFlight) {
  for (unsigned seed : {3u, 4u, 5u}) {
    RotorFailureDetector det(firefly());
    FlightOptions o;
    o.seed = seed;
    const FlightResult r = fly(o, 10.0, det);
    EXPECT_EQ(r.detected, -1) << "seed " << seed << " at t = " << r.t_detect;
    EXPECT_LT(r.max_loss_before_fail, 0.5 * det.settings().loss_threshold_N) << "seed " << seed;
    // It really was aggressive: tilts beyond 25 deg, rates above 2 rad/s, at times saturating.
    EXPECT_GT(r.max_tilt, 25.0 * M_PI / 180.0);
    EXPECT_GT(r.max_rate, 2.0);
    EXPECT_GT(r.saturated_fraction, 0.0);
    if (seed == 3u)
      std::cout << "no failure: largest loss estimate " << r.max_loss_before_fail
                << " N (threshold " << det.settings().loss_threshold_N << " N), max rate "
                << r.max_rate << " rad/s, max tilt " << r.max_tilt * 180 / M_PI << " deg, saturated "
                << 100 * r.saturated_fraction << " %\n";
  }
}

TEST(FailureDetector, MotorLagIsModelled) {
  // Without noise the residual is model error only: with the lag modelled it is nearly zero,
  // without it the manoeuvre's fast thrust changes show up as apparent rotor losses.
  FlightOptions o;
  o.gyro_sigma = 0.0;
  o.aggressiveness = 1.4;
  RotorFailureDetector with_lag(firefly());
  FailureDetectorSettings s;
  s.model_motor_lag = false;
  RotorFailureDetector without_lag(firefly(), s);
  const FlightResult a = fly(o, 6.0, with_lag);
  const FlightResult b = fly(o, 6.0, without_lag);
  EXPECT_EQ(a.detected, -1);
  EXPECT_LT(a.max_loss_before_fail, 0.05);
  EXPECT_GT(b.max_loss_before_fail, 50.0 * a.max_loss_before_fail);
  std::cout << "largest apparent loss: lag modelled " << a.max_loss_before_fail
            << " N, not modelled " << b.max_loss_before_fail << " N\n";
}

TEST(FailureDetector, SmallEfficiencyLossIsNotAFailure) {
  RotorFailureDetector det(firefly());
  FlightOptions o;
  o.failed_rotor = 2;
  o.t_fail = 1.0;
  o.efficiency_after_fail = 0.85;  // a damaged propeller: ~0.4 N lost at hover
  const FlightResult r = fly(o, 4.0, det);
  EXPECT_EQ(r.detected, -1);
  EXPECT_GT(det.lossEstimate()(2), 0.1);  // but it is seen, on the right rotor
}

TEST(FailureDetector, SkipsBadSamplesAndResets) {
  RotorFailureDetector det(firefly());
  FlightOptions o;
  o.failed_rotor = 4;
  o.t_fail = 1.5;
  o.nan_sample = 100;  // t = 0.5 s
  FlightResult r = fly(o, 2.0, det);
  EXPECT_EQ(r.detected, 4);
  EXPECT_LT(r.t_detect - o.t_fail, 0.045);
  det.reset();
  EXPECT_FALSE(det.detected());
  EXPECT_TRUE(std::isnan(det.detectionTime()));
  // A wrong-sized command is skipped, not a crash.
  StateEstimate x;
  EXPECT_EQ(det.update(x, RotorVec::Zero(4)), -1);
  o.failed_rotor = -1;
  r = fly(o, 2.0, det);
  EXPECT_EQ(r.detected, -1);
}

TEST(FailureDetector, RejectsBadSettings) {
  FailureDetectorSettings s;
  s.loss_threshold_N = 0.0;
  EXPECT_THROW(RotorFailureDetector(firefly(), s), std::invalid_argument);
  s = {};
  s.min_fit = 1.5;
  try {
    RotorFailureDetector d(firefly(), s);
    ADD_FAILURE() << "expected a throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("min_fit"), std::string::npos) << e.what();
  }
}

TEST(FailureDetector, UpdateIsAllocationFree) {
  RotorFailureDetector det(firefly());
  const int n = firefly().rotorCount();
  RotorVec f = RotorVec::Constant(n, firefly().hoverThrustPerRotor());
  StateEstimate x;
  testing::AllocationGuard guard;
  for (int k = 0; k < 400; ++k) {
    x.t_s = k * kSampleDt;
    x.omega_B = Vec3(0.1 * std::sin(0.05 * k), 0.0, -0.2 * k / 400.0);
    f(k % n) += 0.01;
    det.update(x, f);
  }
  EXPECT_EQ(guard.count(), 0u);
}

}  // namespace
}  // namespace so3nmpc
