// configs/controllers/position_lqr.yaml and its reader: the shipped file is exactly the
// defaults, every key reaches its setting, bad input names the field, value and line, and the
// gains really come from the file's weights.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "so3nmpc/io/position_lqr_config.hpp"

using namespace so3nmpc;

namespace {

std::string errorOf(const std::string& yaml) {
  try {
    parsePositionLqrConfig(yaml, "test.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

void expectSame(const PositionLqrSettings& a, const PositionLqrSettings& b) {
  for (const auto& [x, y] : {std::pair{a.xy, b.xy}, std::pair{a.z, b.z}}) {
    EXPECT_DOUBLE_EQ(x.q_int, y.q_int);
    EXPECT_DOUBLE_EQ(x.q_pos, y.q_pos);
    EXPECT_DOUBLE_EQ(x.q_vel, y.q_vel);
    EXPECT_DOUBLE_EQ(x.r, y.r);
  }
  EXPECT_NEAR(a.max_tilt_rad, b.max_tilt_rad, 1e-12);
  EXPECT_DOUBLE_EQ(a.thrust_margin, b.thrust_margin);
  EXPECT_DOUBLE_EQ(a.min_thrust_fraction, b.min_thrust_fraction);
  EXPECT_DOUBLE_EQ(a.max_integral_accel_m_s2, b.max_integral_accel_m_s2);
  EXPECT_DOUBLE_EQ(a.integral_band_m, b.integral_band_m);
  EXPECT_DOUBLE_EQ(a.max_dt_s, b.max_dt_s);
  EXPECT_DOUBLE_EQ(a.max_position_error_m, b.max_position_error_m);
  EXPECT_NEAR(a.max_feedback_tilt_rad, b.max_feedback_tilt_rad, 1e-12);
  EXPECT_NEAR(a.max_braking_tilt_rad, b.max_braking_tilt_rad, 1e-12);
  EXPECT_DOUBLE_EQ(a.return_speed_m_s, b.return_speed_m_s);
  EXPECT_DOUBLE_EQ(a.return_gain_per_s, b.return_gain_per_s);
  EXPECT_DOUBLE_EQ(a.return_jerk_m_s3, b.return_jerk_m_s3);
  EXPECT_EQ(a.rotor_drag_feedforward, b.rotor_drag_feedforward);
  EXPECT_DOUBLE_EQ(a.far_return.start_m, b.far_return.start_m);
  EXPECT_DOUBLE_EQ(a.far_return.full_m, b.far_return.full_m);
  EXPECT_NEAR(a.far_return_tilt_rad, b.far_return_tilt_rad, 1e-12);
  EXPECT_DOUBLE_EQ(a.far_return_speed_m_s, b.far_return_speed_m_s);
  EXPECT_DOUBLE_EQ(a.braking_thrust_floor, b.braking_thrust_floor);
}

TEST(PositionLqrConfig, ShippedFileIsTheDefaults) {
  expectSame(loadPositionLqrConfig(std::string(SO3NMPC_CONFIG_DIR) +
                                   "/controllers/position_lqr.yaml"),
             PositionLqrSettings{});
  expectSame(parsePositionLqrConfig("", "empty"), PositionLqrSettings{});
}

TEST(PositionLqrConfig, EveryKeyReachesItsSetting) {
  const PositionLqrSettings s = parsePositionLqrConfig(R"(
xy: {q_int: 1, q_pos: 2, q_vel: 3, r: 4}
z: {q_pos: 50}
max_tilt_deg: 30
thrust_margin: 0.1
min_thrust_fraction: 0.5
max_integral_accel_m_s2: 1
integral_band_m: .inf
max_dt_s: 0.1
max_position_error_m: 2
max_feedback_tilt_deg: 10
return_speed_m_s: 2.5
return_gain_per_s: 1.5
return_jerk_m_s3: 2.5
rotor_drag_feedforward: false
far_return_start_m: 3
far_return_full_m: 7
far_return_tilt_deg: 20
far_return_speed_m_s: 6
braking_thrust_floor: 0.3
)",
                                                       "inline");
  EXPECT_EQ(s.xy.q_int, 1.0);
  EXPECT_EQ(s.xy.q_pos, 2.0);
  EXPECT_EQ(s.xy.q_vel, 3.0);
  EXPECT_EQ(s.xy.r, 4.0);
  EXPECT_EQ(s.z.q_pos, 50.0);
  EXPECT_EQ(s.z.q_int, PositionLqrSettings{}.z.q_int);  // untouched default
  EXPECT_NEAR(s.max_tilt_rad, M_PI / 6, 1e-12);
  EXPECT_EQ(s.thrust_margin, 0.1);
  EXPECT_EQ(s.min_thrust_fraction, 0.5);
  EXPECT_EQ(s.max_integral_accel_m_s2, 1.0);
  EXPECT_EQ(s.integral_band_m, std::numeric_limits<double>::infinity());
  EXPECT_EQ(s.max_dt_s, 0.1);
  EXPECT_EQ(s.max_position_error_m, 2.0);
  EXPECT_NEAR(s.max_feedback_tilt_rad, 10 * M_PI / 180, 1e-12);
  EXPECT_EQ(s.return_speed_m_s, 2.5);
  EXPECT_EQ(s.return_gain_per_s, 1.5);
  EXPECT_EQ(s.return_jerk_m_s3, 2.5);
  EXPECT_FALSE(s.rotor_drag_feedforward);
  EXPECT_EQ(s.far_return.start_m, 3.0);
  EXPECT_EQ(s.far_return.full_m, 7.0);
  EXPECT_NEAR(s.far_return_tilt_rad, 20 * M_PI / 180, 1e-12);
  EXPECT_EQ(s.far_return_speed_m_s, 6.0);
  EXPECT_EQ(s.braking_thrust_floor, 0.3);
  // The weights are what the gains are computed from.
  const Eigen::RowVector3d K = axisLqrGain(s.xy);
  EXPECT_NEAR(K(0), std::sqrt(1.0 / 4.0), 1e-9);  // K_int = sqrt(q_int / r)
  EXPECT_GT(std::abs(K(1) - axisLqrGain(PositionLqrSettings{}.xy)(1)), 1.0);
}

TEST(PositionLqrConfig, BadInputNamesFieldValueAndLine) {
  std::string e = errorOf("xy:\n  q_poss: 1\n");
  EXPECT_NE(e.find("test.yaml:2: xy.q_poss: unknown key"), std::string::npos) << e;
  e = errorOf("thrust_margin: lots\n");
  EXPECT_NE(e.find("thrust_margin: expected a number, got 'lots'"), std::string::npos) << e;
  e = errorOf("z:\n  r: 0\n");
  EXPECT_NE(e.find("test.yaml:2: z.r: must be positive"), std::string::npos) << e;
  e = errorOf("max_tilt_deg: 95\n");
  EXPECT_NE(e.find("max_tilt_deg"), std::string::npos) << e;
  e = errorOf("max_feedback_tilt_deg: 0\n");
  EXPECT_NE(e.find("test.yaml:1: max_feedback_tilt_deg: must be positive"), std::string::npos)
      << e;
  e = errorOf("max_position_error_m: -1\n");
  EXPECT_NE(e.find("max_position_error_m: must be positive"), std::string::npos) << e;
  e = errorOf("max_braking_tilt_deg: 95\n");
  EXPECT_NE(e.find("test.yaml:1: max_braking_tilt_deg: must be in (0, pi/2)"), std::string::npos)
      << e;
  EXPECT_NE(e.find("the file says 95"), std::string::npos) << e;
  e = errorOf("return_speed_m_s: -2\n");
  EXPECT_NE(e.find("test.yaml:1: return_speed_m_s: must be finite and >= 0, got -2"),
            std::string::npos) << e;
  e = errorOf("return_jerk_m_s3: -1\n");
  EXPECT_NE(e.find("test.yaml:1: return_jerk_m_s3: must be finite and >= 0, got -1"),
            std::string::npos) << e;
  e = errorOf("return_gain_per_s: 0\n");
  EXPECT_NE(e.find("test.yaml:1: return_gain_per_s: must be positive"), std::string::npos) << e;
  e = errorOf("far_return_start_m: 8\nfar_return_full_m: 6\n");
  EXPECT_NE(e.find("test.yaml:2: far_return_full_m: must be finite and above "
                   "far_return_start_m = 8, got 6"),
            std::string::npos) << e;
  e = errorOf("far_return_start_m: .inf\nfar_return_tilt_deg: 90\n");
  EXPECT_NE(e.find("test.yaml:2: far_return_tilt_deg: must be in (0, pi/2)"), std::string::npos)
      << e;
  e = errorOf("far_return_speed_m_s: 0\n");
  EXPECT_NE(e.find("test.yaml:1: far_return_speed_m_s: must be positive"), std::string::npos)
      << e;
  e = errorOf("braking_thrust_floor: 1.5\n");
  EXPECT_NE(e.find("test.yaml:1: braking_thrust_floor: must be in [0, 1], got 1.5"),
            std::string::npos) << e;
  e = errorOf("xy: [1, 2\n");
  EXPECT_NE(e.find("not valid YAML"), std::string::npos) << e;
  EXPECT_THROW(loadPositionLqrConfig("/nonexistent/position_lqr.yaml"), ConfigError);
}

}  // namespace
