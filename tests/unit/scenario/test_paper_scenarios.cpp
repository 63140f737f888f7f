// The paper's scenarios are what the issue says they are (initial states, events, references,
// metrics windows), bad settings are named, and the runner's failure-detection hook tells the
// controller about the rotor the plant lost.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "so3nmpc/control/flatness.hpp"
#include "so3nmpc/control/geometric_controller.hpp"
#include "so3nmpc/lie/so3.hpp"
#include "so3nmpc/model/vehicle.hpp"
#include "so3nmpc/scenario/paper_scenarios.hpp"
#include "so3nmpc/scenario/registry.hpp"
#include "so3nmpc/scenario/runner.hpp"

namespace so3nmpc {
namespace {

const PlantEvent* findEvent(const Scenario& s, PlantEvent::Type type) {
  for (const PlantEvent& e : s.events)
    if (e.type == type) return &e;
  return nullptr;
}

template <typename F>
std::string errorOf(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(PaperScenarios, AllAreRegisteredUnderTheirContractNames) {
  for (const char* name :
       {"flip_recovery", "spiral", "square", "square_rotor_failure", "attitude_sweep"}) {
    const Scenario s = makeScenario(name);
    EXPECT_EQ(s.name, name);
    EXPECT_EQ(validate(s), "") << name;
  }
}

TEST(PaperScenarios, FlipRecoveryTurnsTheHoverExactlyUpsideDownAboutBodyX) {
  const Scenario s = makeScenario("flip_recovery");
  EXPECT_EQ(s.initial_state.p_W, Vec3(0, 0, 5));
  EXPECT_TRUE(s.initial_state.R_WB.isIdentity());
  EXPECT_DOUBLE_EQ(s.duration_s, 5.0);
  ASSERT_EQ(s.events.size(), 1u);
  const PlantEvent& e = s.events.front();
  EXPECT_EQ(e.type, PlantEvent::Type::kSetAttitude);
  EXPECT_DOUBLE_EQ(e.t_s, 1.0);
  EXPECT_TRUE(e.omega_B.isZero());
  // 180 deg about x: b1 stays, b2 and b3 reverse.
  EXPECT_NEAR((e.R_WB.col(0) - Vec3::UnitX()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((e.R_WB.col(1) + Vec3::UnitY()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((e.R_WB.col(2) + Vec3::UnitZ()).norm(), 0.0, 1e-12);
  EXPECT_NEAR(so3::angle(e.R_WB), M_PI, 1e-12);
  EXPECT_DOUBLE_EQ(s.metrics.evaluation_start_s, 1.0);
  // The reference holds the hover point, level, heading 0.
  auto ref = s.make_reference();
  const FlatReference r = ref->sample(3.0, StateEstimate{});
  EXPECT_EQ(r.p_W, Vec3(0, 0, 5));
  EXPECT_EQ(r.yaw_rad, 0.0);
  EXPECT_TRUE(r.a_W.isZero());
}

TEST(PaperScenarios, SpiralStartsOnItsTrajectoryWithTheFlatAttitudeAndRate) {
  const Scenario s = makeScenario("spiral");
  EXPECT_DOUBLE_EQ(s.duration_s, 20.0);
  auto ref = s.make_reference();
  const StateEstimate x;
  const FlatReference r0 = ref->sample(0.0, x);
  // The paper's formula plus the 1 m start altitude: [2, 0, 1], moving along +y at 2 * 0.943.
  EXPECT_NEAR((r0.p_W - Vec3(2.0, 0.0, 1.0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((r0.v_W - Vec3(0.0, 2.0 * 0.943, 0.2)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(r0.yaw_rad, M_PI / 2.0, 1e-12);
  const FlatReference r10 = ref->sample(10.0, x);
  EXPECT_NEAR((r10.p_W - Vec3(2 * std::cos(9.43), 2 * std::sin(9.43), 3.0)).norm(), 0.0, 1e-12);

  const PlantState& x0 = s.initial_state;
  EXPECT_EQ(x0.p_W, r0.p_W);
  EXPECT_EQ(x0.v_W, r0.v_W);
  // b3 along a + g e3 (centripetal: tilted towards the centre, -x), heading along travel.
  const Vec3 thrust_dir = (r0.a_W + kGravity * Vec3::UnitZ()).normalized();
  EXPECT_NEAR((x0.R_WB.col(2) - thrust_dir).norm(), 0.0, 1e-12);
  EXPECT_LT(x0.R_WB(0, 2), -0.1);
  EXPECT_NEAR(so3::heading(x0.R_WB), M_PI / 2.0, 1e-9);
  // The initial rate is the rate of the reference's attitude: compare with a central
  // difference of R_d(t) along the reference (right perturbation, body frame).
  auto attitudeAt = [&](double t) {
    const FlatReference r = ref->sample(t, x);
    return so3::desiredAttitude(r.a_W + kGravity * Vec3::UnitZ(), r.yaw_rad);
  };
  const double h = 1e-5;
  const Vec3 omega_fd = so3::log(attitudeAt(-h).transpose() * attitudeAt(h)) / (2.0 * h);
  EXPECT_NEAR((x0.omega_B - omega_fd).norm(), 0.0, 1e-6) << x0.omega_B.transpose() << " vs "
                                                        << omega_fd.transpose();
  // Heading along a counter-clockwise circle turns at +0.943 rad/s about world z.
  EXPECT_NEAR((x0.R_WB * x0.omega_B).z(), 0.943 * thrust_dir.z(), 0.05);
}

TEST(PaperScenarios, SquareFliesTheCornersInOrderAndFinishesWhereItStarted) {
  const Scenario s = makeScenario("square");
  EXPECT_EQ(s.initial_state.p_W, Vec3(0, 0, 1));
  const std::vector<Vec3> c = squareCorners(SquareSettings{});
  ASSERT_EQ(c.size(), 4u);
  EXPECT_EQ(c[0], Vec3(2, 0, 1));
  EXPECT_EQ(c[1], Vec3(2, 2, 1));
  EXPECT_EQ(c[2], Vec3(0, 2, 1));
  EXPECT_EQ(c[3], Vec3(0, 0, 1));
  EXPECT_TRUE(s.events.empty());
  EXPECT_FALSE(s.failure_detection.has_value());

  // The reference is a waypoint follower: a vehicle within 0.2 m of corner 0 switches the
  // set-point towards corner 1 and the heading to +y; one 0.25 m away does not.
  auto ref = s.make_reference();
  StateEstimate at_start;
  at_start.p_W = Vec3(0, 0, 1);
  ref->sample(0.0, at_start);
  StateEstimate near_corner = at_start;
  near_corner.p_W = Vec3(2.0 - 0.25, 0.0, 1.0);
  ref->sample(5.0, near_corner);
  const FlatReference still = ref->sample(10.0, near_corner);
  EXPECT_NEAR((still.p_W - c[0]).norm(), 0.0, 1e-9);
  near_corner.p_W = Vec3(2.0 - 0.19, 0.0, 1.0);
  ref->sample(10.0, near_corner);
  const FlatReference later = ref->sample(20.0, near_corner);
  EXPECT_NEAR((later.p_W - c[1]).norm(), 0.0, 1e-9);
  EXPECT_NEAR(later.yaw_rad, M_PI / 2.0, 1e-9);

  SquareSettings wide;
  wide.acceptance_radius_m = 0.5;
  ScenarioOptions o;
  o.duration_s = 3.0;
  EXPECT_DOUBLE_EQ(squareScenario(wide, o).duration_s, 3.0);
}

TEST(PaperScenarios, SquareRotorFailureLosesRotorZeroAndRunsTheDetector) {
  const Scenario s = makeScenario("square_rotor_failure");
  const PlantEvent* e = findEvent(s, PlantEvent::Type::kRotorFailure);
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->rotor, 0);  // the paper's "rotor 1", 1-based
  EXPECT_DOUBLE_EQ(e->t_s, 5.0);
  EXPECT_DOUBLE_EQ(e->efficiency, 0.0);
  ASSERT_TRUE(s.failure_detection.has_value());
  EXPECT_DOUBLE_EQ(s.metrics.evaluation_start_s, 5.0);
  EXPECT_EQ(s.initial_state.p_W, Vec3(0, 0, 1));
}

TEST(PaperScenarios, OptionsReachThePlant) {
  ScenarioOptions o;
  o.noise = true;
  o.delay_s = 0.005;
  o.seed = 42;
  for (const char* name : {"flip_recovery", "spiral", "square", "square_rotor_failure"}) {
    const Scenario s = makeScenario(name, o);
    EXPECT_TRUE(s.plant.sensor.noise.any()) << name;
    EXPECT_DOUBLE_EQ(s.plant.sensor.delay_s, 0.005) << name;
    EXPECT_EQ(s.plant.seed, 42u) << name;
    EXPECT_TRUE(s.plant.motor_dynamics) << name;  // motor lag on by default
  }
  EXPECT_FALSE(makeScenario("spiral").plant.sensor.noise.any());
}

TEST(PaperScenarios, BadSettingsAreNamed) {
  FlipRecoverySettings f;
  f.flip_axis_B = Vec3::Zero();
  EXPECT_NE(errorOf([&] { flipRecoveryScenario(f); }).find("flip_axis_B"), std::string::npos);
  f = {};
  f.duration_s = 0.5;
  EXPECT_NE(errorOf([&] { flipRecoveryScenario(f); }).find("duration_s"), std::string::npos);
  SpiralScenarioSettings sp;
  sp.spiral.radius_m = -1.0;
  EXPECT_NE(errorOf([&] { spiralScenario(sp); }).find("radius_m"), std::string::npos);
  SquareSettings sq;
  sq.acceptance_radius_m = 0.0;
  EXPECT_NE(errorOf([&] { squareScenario(sq); }).find("acceptance_radius_m"), std::string::npos);
  SquareRotorFailureSettings rf;
  rf.failed_rotor = -1;
  EXPECT_NE(errorOf([&] { squareRotorFailureScenario(rf); }).find("failed_rotor"),
            std::string::npos);
  rf = {};
  rf.failure_time_s = 100.0;
  EXPECT_NE(errorOf([&] { squareRotorFailureScenario(rf); }).find("failure_time_s"),
            std::string::npos);
}

/// Records what the runner tells it; flies like the geometric controller.
class RecordingController final : public Controller {
 public:
  explicit RecordingController(const Vehicle& v) : inner_(makeGeometricController(v)) {}
  std::string name() const override { return "recording"; }
  RotorCommand update(const StateEstimate& x, const FlatReference& ref) override {
    last_t_ = x.t_s;
    return inner_->update(x, ref);
  }
  void notifyRotorFailure(int rotor) override {
    notified_.push_back(rotor);
    notified_at_ = last_t_;
    inner_->notifyRotorFailure(rotor);
  }
  void reset() override { inner_->reset(); }
  std::vector<int> notified_;
  double notified_at_ = -1.0;

 private:
  std::unique_ptr<Controller> inner_;
  double last_t_ = 0.0;
};

TEST(RunnerFailureHook, TheDetectorFindsTheFailedRotorAndTellsTheControllerOnce) {
  const Vehicle vehicle(fireflyParams());
  for (int rotor : {0, 3}) {
    SquareRotorFailureSettings rf;
    rf.failed_rotor = rotor;
    rf.failure_time_s = 1.0;
    ScenarioOptions o;
    o.duration_s = 2.0;
    const Scenario s = squareRotorFailureScenario(rf, o);
    RecordingController c(vehicle);
    const RunResult r = runScenario(s, vehicle, c);
    ASSERT_EQ(c.notified_.size(), 1u) << "rotor " << rotor;
    EXPECT_EQ(c.notified_.front(), rotor);
    EXPECT_EQ(r.detected_rotor, rotor);
    // Detected after the failure, within a fraction of a second.
    EXPECT_GT(r.detection_time_s, 1.0);
    EXPECT_LT(r.detection_time_s, 1.3);
    EXPECT_GE(c.notified_at_, r.detection_time_s - 1e-9);
  }
}

TEST(RunnerFailureHook, NoFailureNoDetectionAndNoDetectorNoNotification) {
  const Vehicle vehicle(fireflyParams());
  SquareRotorFailureSettings rf;
  rf.failure_time_s = 1.5;
  ScenarioOptions o;
  o.duration_s = 1.4;  // ends before the failure
  RecordingController c(vehicle);
  const RunResult quiet = runScenario(squareRotorFailureScenario(rf, o), vehicle, c);
  EXPECT_TRUE(c.notified_.empty());
  EXPECT_EQ(quiet.detected_rotor, -1);
  EXPECT_TRUE(std::isnan(quiet.detection_time_s));

  o.duration_s = 2.5;
  Scenario undetected = squareRotorFailureScenario(rf, o);
  undetected.failure_detection.reset();
  RecordingController c2(vehicle);
  const RunResult r = runScenario(undetected, vehicle, c2);
  EXPECT_TRUE(c2.notified_.empty());
  EXPECT_EQ(r.detected_rotor, -1);
}

}  // namespace
}  // namespace so3nmpc
