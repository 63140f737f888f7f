// The paper's experiments: flip recovery, spiral, square, square with a rotor failure.
#include "so3nmpc/scenario/paper_scenarios.hpp"

#include <cmath>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "so3nmpc/control/flatness.hpp"
#include "so3nmpc/lie/so3.hpp"

namespace so3nmpc {

namespace {

bool positive(double v) { return std::isfinite(v) && v > 0.0; }

template <typename T>
std::string bad(const char* field, const T& value, const char* expected) {
  std::ostringstream e;
  e << field << " must be " << expected << ", got " << value;
  return e.str();
}

void require(const std::string& error, const char* what) {
  if (!error.empty()) throw std::invalid_argument(std::string(what) + ": " + error);
}

}  // namespace

std::string validate(const FlipRecoverySettings& s) {
  if (!s.hover_W.allFinite()) return "hover_W must be finite";
  if (!(s.hover_W.z() > 0.0)) return bad("hover_W.z", s.hover_W.z(), "above the ground (> 0 m)");
  if (!(std::isfinite(s.flip_time_s) && s.flip_time_s >= 0.0))
    return bad("flip_time_s", s.flip_time_s, ">= 0");
  if (!(s.flip_axis_B.allFinite() && s.flip_axis_B.norm() > 1e-9))
    return "flip_axis_B must be a finite non-zero vector";
  if (!std::isfinite(s.flip_angle_rad)) return bad("flip_angle_rad", s.flip_angle_rad, "finite");
  if (!(positive(s.duration_s) && s.duration_s > s.flip_time_s))
    return bad("duration_s", s.duration_s, "longer than flip_time_s");
  return {};
}

std::string validate(const SpiralScenarioSettings& s) {
  if (!positive(s.duration_s)) return bad("duration_s", s.duration_s, "> 0");
  if (!(std::isfinite(s.spiral.radius_m) && s.spiral.radius_m > 0.0))
    return bad("spiral.radius_m", s.spiral.radius_m, "> 0");
  if (!(std::isfinite(s.spiral.angular_rate_rad_s) && s.spiral.angular_rate_rad_s != 0.0))
    return bad("spiral.angular_rate_rad_s", s.spiral.angular_rate_rad_s, "finite and non-zero");
  if (!std::isfinite(s.spiral.climb_rate_m_s))
    return bad("spiral.climb_rate_m_s", s.spiral.climb_rate_m_s, "finite");
  if (!(s.spiral.offset_W.allFinite() && s.spiral.offset_W.z() > 0.0))
    return "spiral.offset_W must be finite with z > 0 (the start altitude)";
  return {};
}

std::string validate(const SquareSettings& s) {
  if (!(s.origin_W.allFinite() && s.origin_W.z() > 0.0))
    return "origin_W must be finite with z > 0 (the altitude)";
  if (!positive(s.side_m)) return bad("side_m", s.side_m, "> 0");
  if (!(positive(s.acceptance_radius_m) && s.acceptance_radius_m < s.side_m))
    return bad("acceptance_radius_m", s.acceptance_radius_m, "in (0, side_m)");
  if (!positive(s.max_speed_m_s)) return bad("max_speed_m_s", s.max_speed_m_s, "> 0");
  if (!positive(s.max_accel_m_s2)) return bad("max_accel_m_s2", s.max_accel_m_s2, "> 0");
  if (!positive(s.max_yaw_rate_rad_s))
    return bad("max_yaw_rate_rad_s", s.max_yaw_rate_rad_s, "> 0");
  if (!positive(s.max_yaw_accel_rad_s2))
    return bad("max_yaw_accel_rad_s2", s.max_yaw_accel_rad_s2, "> 0");
  if (!positive(s.duration_s)) return bad("duration_s", s.duration_s, "> 0");
  return {};
}

std::string validate(const SquareRotorFailureSettings& s) {
  const std::string sq = validate(s.square);
  if (!sq.empty()) return "square." + sq;
  if (s.failed_rotor < 0 || s.failed_rotor >= kMaxRotors)
    return bad("failed_rotor", s.failed_rotor, "a rotor index (0-based)");
  if (!(std::isfinite(s.failure_time_s) && s.failure_time_s >= 0.0 &&
        s.failure_time_s < s.square.duration_s))
    return bad("failure_time_s", s.failure_time_s, "in [0, square.duration_s)");
  if (!(std::isfinite(s.remaining_efficiency) && s.remaining_efficiency >= 0.0 &&
        s.remaining_efficiency < 1.0))
    return bad("remaining_efficiency", s.remaining_efficiency, "in [0, 1)");
  const std::string d = validate(s.detector);
  if (!d.empty()) return "detector." + d;
  return {};
}

Scenario flipRecoveryScenario(const FlipRecoverySettings& s, const ScenarioOptions& options) {
  require(validate(s), "flip_recovery");
  Scenario sc;
  sc.name = "flip_recovery";
  sc.description =
      "hover at 5 m; at t = 1 s the attitude is set upside down (180 deg about body x, zero "
      "rate); 5 s";
  sc.duration_s = s.duration_s;
  sc.initial_state = hoverState(s.hover_W);
  const Vec3 p = s.hover_W;
  sc.make_reference = [p] { return std::make_unique<ConstantReference>(hoverReference(p)); };
  // The hover is level at heading 0, so the flipped attitude is the rotation itself: exactly
  // 180 deg from R_d = I, the error function's worst point.
  const Mat3 R_flip = so3::exp(s.flip_angle_rad * s.flip_axis_B.normalized());
  sc.events.push_back(PlantEvent::setAttitude(s.flip_time_s, R_flip, Vec3::Zero()));
  sc.metrics.evaluation_start_s = s.flip_time_s;
  applyOptions(options, &sc);
  return sc;
}

Scenario spiralScenario(const SpiralScenarioSettings& s, const ScenarioOptions& options) {
  require(validate(s), "spiral");
  Scenario sc;
  sc.name = "spiral";
  sc.description =
      "the paper's spiral p(t) = [2 cos 0.943t, 2 sin 0.943t, 0.2t] + 1 m, heading along the "
      "velocity, 20 s, starting on it";
  sc.duration_s = s.duration_s;
  const SpiralSettings spiral = s.spiral;
  const FlatReference r0 = SpiralReference(spiral).at(0.0);
  // Mass cancels in the direction of T_d and in omega_d (T_dot / |T| = j / |a + g e3|).
  const FlatAttitude att =
      flatAttitudeFromAcceleration(1.0, r0.a_W, r0.j_W, r0.yaw_rad, r0.yaw_rate_rad_s);
  PlantState x0 = hoverState(r0.p_W);
  x0.v_W = r0.v_W;
  x0.R_WB = att.R_d;
  x0.omega_B = att.omega_d;
  sc.initial_state = x0;
  sc.make_reference = [spiral] { return std::make_unique<SpiralReference>(spiral); };
  applyOptions(options, &sc);
  return sc;
}

std::vector<Vec3> squareCorners(const SquareSettings& s) {
  const Vec3 o = s.origin_W;
  const Vec3 ex = s.side_m * Vec3::UnitX(), ey = s.side_m * Vec3::UnitY();
  return {o + ex, o + ex + ey, o + ey, o};
}

Scenario squareScenario(const SquareSettings& s, const ScenarioOptions& options) {
  require(validate(s), "square");
  Scenario sc;
  sc.name = "square";
  sc.description =
      "hover at a corner of a 2 m square at 1 m altitude, fly the others and back; next corner "
      "once within 0.2 m; heading along travel";
  sc.duration_s = s.duration_s;
  sc.initial_state = hoverState(s.origin_W);
  WaypointSettings w;
  w.corners_W = squareCorners(s);
  w.acceptance_radius_m = s.acceptance_radius_m;
  w.max_speed_m_s = s.max_speed_m_s;
  w.max_accel_m_s2 = s.max_accel_m_s2;
  w.max_yaw_rate_rad_s = s.max_yaw_rate_rad_s;
  w.max_yaw_accel_rad_s2 = s.max_yaw_accel_rad_s2;
  w.loop = false;
  sc.make_reference = [w] { return std::make_unique<WaypointReference>(w); };
  applyOptions(options, &sc);
  return sc;
}

Scenario squareRotorFailureScenario(const SquareRotorFailureSettings& s,
                                    const ScenarioOptions& options) {
  require(validate(s), "square_rotor_failure");
  Scenario sc = squareScenario(s.square, options);
  sc.name = "square_rotor_failure";
  sc.description =
      "the square; rotor 1 (index 0) loses its thrust at t = 5 s, found by the failure "
      "detector; the heading is given up, the position kept";
  sc.events.push_back(
      PlantEvent::rotorFailure(s.failure_time_s, s.failed_rotor, s.remaining_efficiency));
  sc.failure_detection = s.detector;
  sc.metrics.evaluation_start_s = s.failure_time_s;
  return sc;
}

Scenario makeFlipRecoveryScenario(const ScenarioOptions& options) {
  return flipRecoveryScenario(FlipRecoverySettings{}, options);
}

Scenario makeSpiralScenario(const ScenarioOptions& options) {
  return spiralScenario(SpiralScenarioSettings{}, options);
}

Scenario makeSquareScenario(const ScenarioOptions& options) {
  return squareScenario(SquareSettings{}, options);
}

Scenario makeSquareRotorFailureScenario(const ScenarioOptions& options) {
  return squareRotorFailureScenario(SquareRotorFailureSettings{}, options);
}

}  // namespace so3nmpc
