#pragma once
// The paper's experiments (Kamel et al. 2015, Sec. V, Figs. 5-8) as scenarios: the upside-down
// recovery, the climbing spiral, the square with and without a rotor failure. Each has a typed
// settings struct (defaults = the paper's experiment) and a registry factory using the defaults.
// The attitude sweep is a batch of runs and lives in scenario/sweep.hpp.
#include <cmath>
#include <string>
#include <vector>

#include "so3nmpc/control/failure_detector.hpp"
#include "so3nmpc/control/trajectories.hpp"
#include "so3nmpc/core/types.hpp"
#include "so3nmpc/scenario/scenario.hpp"

namespace so3nmpc {

/// `flip_recovery`: hover at hover_W with heading 0; at flip_time_s the attitude is overwritten
/// with exp(flip_angle (flip_axis_B)^) (the level heading-0 hover rotated about its body axis)
/// and zero rate, a plant event; position and velocity are kept. Altitude loss and recovery
/// time are measured from the flip.
struct FlipRecoverySettings {
  Vec3 hover_W = Vec3(0.0, 0.0, 5.0);
  double flip_time_s = 1.0;
  Vec3 flip_axis_B = Vec3::UnitX();  ///< normalised by the factory
  double flip_angle_rad = M_PI;
  double duration_s = 5.0;  ///< total, including the hover before the flip
};

/// `spiral`: the paper's spiral p(t) = offset + [r cos wt, r sin wt, c t], heading along the
/// velocity. The vehicle starts ON the trajectory: position, velocity, the attitude the
/// reference acceleration and heading ask for and that attitude's rate (by flatness). The rotors
/// start at the equal hover thrust (the scenario does not know the mass; the spiral needs 1.6 %
/// more on the Firefly, which the first control steps supply).
struct SpiralScenarioSettings {
  SpiralSettings spiral;  ///< offset_W gives the start altitude (1 m by default)
  double duration_s = 20.0;
};

/// `square`: hover at origin_W, one corner of the square; the WaypointReference flies the other
/// three and back (origin + side e1, + side (e1 + e2), + side e2, origin), switching to the next
/// corner once the vehicle is within the acceptance radius; heading along travel.
struct SquareSettings {
  Vec3 origin_W = Vec3(0.0, 0.0, 1.0);  ///< start and last corner; z is the altitude
  double side_m = 2.0;
  double acceptance_radius_m = 0.2;
  double max_speed_m_s = 1.0;
  double max_accel_m_s2 = 1.0;
  double max_yaw_rate_rad_s = 1.0;
  double max_yaw_accel_rad_s2 = 2.0;
  double duration_s = 20.0;
};

/// `square_rotor_failure`: the square, with rotor `failed_rotor` losing all thrust at
/// failure_time_s (a plant event). The controller is not told: the runner feeds the
/// RotorFailureDetector, which calls Controller::notifyRotorFailure when it declares a rotor.
/// Rotor numbering is the vehicle file's, 0-based: the paper's "rotor 1" (1-based, RotorS's
/// rotor 0, front-left at +30 deg on the Firefly) is index 0, the default.
struct SquareRotorFailureSettings {
  SquareSettings square;
  int failed_rotor = 0;
  double failure_time_s = 5.0;  ///< during the second leg, at speed
  double remaining_efficiency = 0.0;
  FailureDetectorSettings detector;
};

/// Empty if usable, else a message naming the field and value.
std::string validate(const FlipRecoverySettings& s);
std::string validate(const SpiralScenarioSettings& s);
std::string validate(const SquareSettings& s);
std::string validate(const SquareRotorFailureSettings& s);

/// The scenarios for given settings. Throw std::invalid_argument naming the bad field.
Scenario flipRecoveryScenario(const FlipRecoverySettings& s, const ScenarioOptions& options = {});
Scenario spiralScenario(const SpiralScenarioSettings& s, const ScenarioOptions& options = {});
Scenario squareScenario(const SquareSettings& s, const ScenarioOptions& options = {});
Scenario squareRotorFailureScenario(const SquareRotorFailureSettings& s,
                                    const ScenarioOptions& options = {});

/// The registry's factories: the paper's settings (the defaults above).
Scenario makeFlipRecoveryScenario(const ScenarioOptions& options);
Scenario makeSpiralScenario(const ScenarioOptions& options);
Scenario makeSquareScenario(const ScenarioOptions& options);
Scenario makeSquareRotorFailureScenario(const ScenarioOptions& options);

/// The corners `square` visits, in order (the last is the start again).
std::vector<Vec3> squareCorners(const SquareSettings& s);

}  // namespace so3nmpc
