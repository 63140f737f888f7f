// Recorded trajectories: parsing both formats, smoothing and derivatives against the analytic
// motion the fixtures sample, glitch removal, time scaling, feasibility, file errors, and the
// real recordings in ../shared/data when present.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>

#include "so3nmpc/io/recorded_trajectory.hpp"
#include "so3nmpc/lie/so3.hpp"
#include "testing/alloc_counter.hpp"

namespace so3nmpc {
namespace {

std::string fixture(const std::string& name) {
  return std::string(SO3NMPC_FIXTURE_DIR) + "/trajectories/" + name;
}

ThrustEnvelope fireflyEnvelope() {
  static const Vehicle v(fireflyParams());
  return thrustEnvelope(v, PositionLqrSettings{}, v.rotorCount());
}

TEST(RecordedTrajectory, EurocDerivativesMatchTheSampledMotion) {
  const RecordedTrajectory tr = loadRecordedTrajectory(fixture("euroc_circle.csv"));
  EXPECT_NEAR(tr.endTime(), 4.0, 1e-9);  // nanosecond timestamps read exactly
  EXPECT_EQ(tr.outliersReplaced(), 1);   // the 0.3 m glitch at t = 2 s
  for (double t = 0.3; t <= 3.7; t += 0.1) {
    const FlatReference r = tr.at(t);
    const Vec3 p(1 + std::cos(t), std::sin(t), 1 + 0.1 * std::sin(2 * t));
    const Vec3 v(-std::sin(t), std::cos(t), 0.2 * std::cos(2 * t));
    const Vec3 a(-std::cos(t), -std::sin(t), -0.4 * std::sin(2 * t));
    const Vec3 j(std::sin(t), -std::cos(t), -0.8 * std::cos(2 * t));
    EXPECT_LT((r.p_W - p).norm(), 2e-3) << "t = " << t;
    EXPECT_LT((r.v_W - v).norm(), 5e-3) << "t = " << t;
    EXPECT_LT((r.a_W - a).norm(), 3e-2) << "t = " << t;
    EXPECT_LT((r.j_W - j).norm(), 0.15) << "t = " << t;
    // Heading along the velocity: yaw = t + pi/2, rate 1.
    EXPECT_NEAR(so3::wrapAngle(r.yaw_rad - (t + M_PI / 2)), 0.0, 1e-2) << "t = " << t;
    EXPECT_NEAR(r.yaw_rate_rad_s, 1.0, 2e-2) << "t = " << t;
  }
}

TEST(RecordedTrajectory, TumDerivativesMatchTheSampledMotion) {
  const RecordedTrajectory tr = loadRecordedTrajectory(fixture("tum_wave.txt"));
  EXPECT_EQ(tr.outliersReplaced(), 0);
  for (double t = 0.3; t <= 3.7; t += 0.1) {
    const FlatReference r = tr.at(t);
    const Vec3 p(std::sin(1.5 * t), 0.5 * std::cos(t), 0.2 * t);
    const Vec3 v(1.5 * std::cos(1.5 * t), -0.5 * std::sin(t), 0.2);
    const Vec3 a(-2.25 * std::sin(1.5 * t), -0.5 * std::cos(t), 0.0);
    const Vec3 j(-3.375 * std::cos(1.5 * t), 0.5 * std::sin(t), 0.0);
    EXPECT_LT((r.p_W - p).norm(), 2e-3) << "t = " << t;
    EXPECT_LT((r.v_W - v).norm(), 1e-2) << "t = " << t;
    EXPECT_LT((r.a_W - a).norm(), 5e-2) << "t = " << t;
    EXPECT_LT((r.j_W - j).norm(), 0.3) << "t = " << t;
    if (std::hypot(v.x(), v.y()) > 0.4) {
      EXPECT_NEAR(so3::wrapAngle(r.yaw_rad - std::atan2(v.y(), v.x())), 0.0, 3e-2) << t;
    }
  }
}

TEST(RecordedTrajectory, InterpolationIsConsistentWithItsDerivatives) {
  const RecordedTrajectory tr = loadRecordedTrajectory(fixture("tum_wave.txt"));
  const double h = 1e-4;
  for (double t = 0.2137; t < 3.8; t += 0.173) {
    const FlatReference r = tr.at(t), rp = tr.at(t + h), rm = tr.at(t - h);
    EXPECT_LT(((rp.p_W - rm.p_W) / (2 * h) - r.v_W).norm(), 1e-3) << t;
    EXPECT_LT(((rp.v_W - rm.v_W) / (2 * h) - r.a_W).norm(), 1e-2) << t;
    // a and j are separate Savitzky-Golay estimates, consistent only to their own error.
    EXPECT_LT(((rp.a_W - rm.a_W) / (2 * h) - r.j_W).norm(), 0.3) << t;
  }
}

TEST(RecordedTrajectory, TimeScaleOffsetAndStart) {
  RecordedTrajectoryOptions o;
  const RecordedTrajectory base = loadRecordedTrajectory(fixture("tum_wave.txt"), o);
  o.time_scale = 2.0;
  o.start_time_s = 1.5;
  o.start_at_origin = true;
  o.offset_W = Vec3(3, 4, 5);
  const RecordedTrajectory slow = loadRecordedTrajectory(fixture("tum_wave.txt"), o);
  EXPECT_NEAR(slow.startTime(), 1.5, 1e-15);
  EXPECT_NEAR(slow.endTime(), 1.5 + 2.0 * base.endTime(), 1e-9);
  const Vec3 shift = Vec3(3, 4, 5) - base.at(0.0).p_W;
  for (double t = 0.4; t < 3.6; t += 0.4) {
    const FlatReference b = base.at(t), s = slow.at(1.5 + 2.0 * t);
    EXPECT_LT((s.p_W - (b.p_W + shift)).norm(), 1e-12);
    EXPECT_LT((s.v_W - b.v_W / 2).norm(), 1e-12);
    EXPECT_LT((s.a_W - b.a_W / 4).norm(), 1e-12);
    EXPECT_LT((s.j_W - b.j_W / 8).norm(), 1e-12);
    EXPECT_NEAR(s.yaw_rad, b.yaw_rad, 1e-12);
    EXPECT_NEAR(s.yaw_rate_rad_s, b.yaw_rate_rad_s / 2, 1e-12);
  }
  // Before the start and after the end: at rest on the end points.
  const FlatReference before = slow.at(0.0), after = slow.at(100.0);
  EXPECT_LT((before.p_W - Vec3(3, 4, 5)).norm(), 1e-12);
  EXPECT_TRUE(before.v_W.isZero() && before.a_W.isZero() && after.v_W.isZero());
  EXPECT_LT((after.p_W - (base.at(base.endTime()).p_W + shift)).norm(), 1e-12);
  EXPECT_TRUE(slow.at(std::nan("")).p_W.allFinite());
}

TEST(RecordedTrajectory, RejectsWhatTheVehicleCannotFly) {
  RecordedTrajectoryOptions o;
  o.envelope = fireflyEnvelope();
  o.smoothing_window_s = 0.25;  // the circle turns 0.75 rad in that: a wider window rounds |a|
  std::string message;
  try {
    loadRecordedTrajectory(fixture("tum_fast_circle.txt"), o);
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("tum_fast_circle.txt"), std::string::npos) << message;
  EXPECT_NE(message.find("at t = "), std::string::npos) << message;
  EXPECT_NE(message.find("tilt of 54"), std::string::npos) << message;  // 13.5 m/s^2 sideways
  const auto pos = message.find("time_scale >= ");
  ASSERT_NE(pos, std::string::npos) << message;
  const double suggested = std::atof(message.c_str() + pos + 14);
  // 13.5 m/s^2 sideways against g tan 45 deg = 9.81 m/s^2: sqrt(13.5 / 9.81) = 1.173.
  EXPECT_NEAR(suggested, std::sqrt(13.5 / kGravity), 0.02) << message;
  o.time_scale = suggested;
  const RecordedTrajectory ok = loadRecordedTrajectory(fixture("tum_fast_circle.txt"), o);
  EXPECT_LT(ok.maxAcceleration(), kGravity + 0.01);
  o.time_scale = 0.95 * suggested;
  EXPECT_THROW(loadRecordedTrajectory(fixture("tum_fast_circle.txt"), o), ConfigError);
  // Without an envelope nothing is checked.
  EXPECT_NO_THROW(loadRecordedTrajectory(fixture("tum_fast_circle.txt")));
}

void expectFileError(const std::string& name, const std::string& where,
                     const std::string& fragment) {
  try {
    loadRecordedTrajectory(fixture(name));
    ADD_FAILURE() << "expected a ConfigError for " << name;
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(name + where), std::string::npos) << m;
    EXPECT_NE(m.find(fragment), std::string::npos) << m;
  }
}

TEST(RecordedTrajectory, FileErrorsNameFileAndLine) {
  expectFileError("euroc_bad_number.csv", ":8: y:", "'abc'");
  expectFileError("euroc_missing_column.csv", ":6:", "at least 4");
  expectFileError("tum_backwards_time.txt", ":10: timestamp:", "not after");
  expectFileError("does_not_exist.csv", ":", "cannot open");
  // A recording shorter than the smoothing window.
  try {
    parseRecordedTrajectory("0 0 0 0\n0.1 0 0 0\n0.2 0 0 0\n", "three_rows");
    ADD_FAILURE() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("shorter than smoothing_window_s"), std::string::npos)
        << e.what();
  }
  // A pause in the recording.
  try {
    parseRecordedTrajectory("0 0 0 0\n0.01 0 0 0\n2.0 0 0 0\n", "gap");
    ADD_FAILURE() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.field(), "timestamp");
  }
}

TEST(RecordedTrajectory, RejectsBadOptions) {
  RecordedTrajectoryOptions o;
  o.time_scale = 0.0;
  try {
    loadRecordedTrajectory(fixture("tum_wave.txt"), o);
    ADD_FAILURE() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "time_scale");
  }
  o = {};
  o.polynomial_order = 2;
  EXPECT_THROW(loadRecordedTrajectory(fixture("tum_wave.txt"), o), ConfigError);
  o = {};
  o.smoothing_window_s = 0.02;
  EXPECT_THROW(loadRecordedTrajectory(fixture("tum_wave.txt"), o), ConfigError);
}

TEST(RecordedTrajectory, SampleIsAllocationFree) {
  RecordedTrajectory tr = loadRecordedTrajectory(fixture("euroc_circle.csv"));
  StateEstimate x;
  double sink = 0.0;
  testing::AllocationGuard guard;
  for (int k = 0; k < 1000; ++k) sink += tr.sample(-1.0 + 0.006 * k, x).p_W.x();
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_TRUE(std::isfinite(sink));
}

// The real recordings beside the clone (skipped when absent).
std::string sharedData(const std::string& name) {
  return std::string(SO3NMPC_SHARED_DATA_DIR) + "/trajectories/" + name;
}

TEST(RecordedTrajectoryData, EurocFlightsFitTheFirefly) {
  for (const char* name : {"euroc_V1_01_easy_20hz.csv", "euroc_V1_02_medium.csv"}) {
    if (!std::filesystem::exists(sharedData(name))) GTEST_SKIP() << sharedData(name) << " absent";
    RecordedTrajectoryOptions o;
    o.envelope = fireflyEnvelope();
    const RecordedTrajectory tr = loadRecordedTrajectory(sharedData(name), o);
    EXPECT_GT(tr.endTime(), 60.0) << name;
    EXPECT_GT(tr.maxSpeed(), 0.5) << name;
    EXPECT_LT(tr.maxSpeed(), 5.0) << name;
    std::cout << name << ": " << tr.endTime() << " s, max speed " << tr.maxSpeed()
              << " m/s, max |a| " << tr.maxAcceleration() << " m/s^2, "
              << tr.outliersReplaced() << " outliers replaced\n";
    for (double t = 0.0; t < tr.endTime(); t += 0.37) {
      const FlatReference r = tr.at(t);
      ASSERT_TRUE(r.p_W.allFinite() && r.v_W.allFinite() && r.a_W.allFinite() &&
                  r.j_W.allFinite() && std::isfinite(r.yaw_rad))
          << name << " t = " << t;
    }
  }
}

TEST(RecordedTrajectoryData, RacingFlightAgainstATightEnvelope) {
  // The racing recording is fast (4.7 m/s) but its smoothed accelerations stay near 3.6 m/s^2,
  // inside the Firefly's default envelope; a 15 deg tilt limit makes it infeasible, and the
  // suggested time scale then fits.
  const std::string path = sharedData("uzhfpv_indoor_forward_5.txt");
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " absent";
  RecordedTrajectoryOptions o;
  o.envelope = fireflyEnvelope();
  const RecordedTrajectory fast = loadRecordedTrajectory(path, o);
  std::cout << "uzhfpv_indoor_forward_5: " << fast.endTime() << " s, max speed "
            << fast.maxSpeed() << " m/s, max |a| " << fast.maxAcceleration() << " m/s^2\n";
  EXPECT_GT(fast.maxSpeed(), 4.0);
  o.envelope->max_tilt_rad = 15.0 * M_PI / 180.0;
  std::string message;
  try {
    loadRecordedTrajectory(path, o);
  } catch (const ConfigError& e) {
    message = e.what();
  }
  ASSERT_FALSE(message.empty()) << "accepted despite a 15 deg tilt limit";
  std::cout << message << "\n";
  const auto pos = message.find("time_scale >= ");
  ASSERT_NE(pos, std::string::npos) << message;
  o.time_scale = std::atof(message.c_str() + pos + 14);
  EXPECT_GT(o.time_scale, 1.0);
  EXPECT_NO_THROW(loadRecordedTrajectory(path, o));
}

}  // namespace
}  // namespace so3nmpc
