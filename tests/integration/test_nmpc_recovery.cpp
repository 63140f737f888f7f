// Recovery from large attitude errors, attitude only: the NMPC at 200 Hz on a 1 kHz plant made of
// the attitude dynamics (Crouch-Grossman, small steps) and first-order rotor lag with the
// vehicle's up/down time constants. R_d = I, |T_d| = m g, zero initial rate.
//  - 90 deg and exactly 180 deg about x, y and a diagonal axis: error below 2 deg within 1 s and
//    staying there, every command inside [f_min, f_max].
//  - The paper's OCP taken literally (no reference governor) stays upside down from exactly
//    180 deg: the false minimum of the issue, reproduced.
//  - A sweep of 50 random attitudes (Haar-uniform).
//  - 180 deg in the full plant of sim/ (rigid body, motors, rotor drag), attitude loop alone and
//    under the LQR position loop (the `nmpc` controller of the CLI) from a 5 m hover.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>

#include "so3nmpc/control/cascade.hpp"
#include "so3nmpc/control/position_lqr.hpp"
#include "so3nmpc/integrator/attitude_integrator.hpp"
#include "so3nmpc/lie/so3.hpp"
#include "so3nmpc/model/attitude_dynamics.hpp"
#include "so3nmpc/nmpc/nmpc_attitude_controller.hpp"
#include "so3nmpc/sim/plant.hpp"
#include "testing/random_so3.hpp"

using namespace so3nmpc;
using namespace so3nmpc::nmpc;

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kPlantDt = 1e-3;
constexpr int kStepsPerControl = 5;  // 200 Hz: one shooting interval per control step

const Vehicle& firefly() {
  static const Vehicle v(fireflyParams());
  return v;
}

struct RunStats {
  double settle_s = -1.0;       ///< from then on the error stayed below 2 deg (-1: never)
  double tilt_settle_s = -1.0;  ///< same for the tilt (angle between b3 and e3)
  double final_error_deg = 0.0;
  double max_bound_violation_N = 0.0;  ///< how far a command left [f_min, f_max]
  int bad_status = 0;                  ///< fallback or invalid-input commands
  bool finite = true;
  double max_rate = 0.0;
  double first_tilt_s = -1.0;   ///< first time the tilt was below 2 deg
  double max_tilt_after = 0.0;  ///< largest tilt after that [deg]
};

/// The attitude-only plant loop; `R0` is the initial attitude. With `stop_when_still`, the run
/// ends early once the vehicle has been at rest at the target (error < 0.2 deg, rate < 0.01
/// rad/s) for 0.2 s: from there hover is an equilibrium and nothing more would happen.
RunStats run(NmpcAttitudeController* c, const Mat3& R0, double duration_s,
             bool stop_when_still = false) {
  const Vehicle& v = firefly();
  const int n = v.rotorCount();
  AttitudeIntegrator plant(v, IntegratorSettings{});
  Vec12 x = packAttitude(R0, Vec3::Zero());
  RotorVec f = RotorVec::Constant(n, v.hoverThrustPerRotor());
  RotorVec cmd = f;
  AttitudeTarget target;
  target.thrust_N = v.mass() * kGravity;
  const double tau_up = v.params().motor_tau_up_s, tau_down = v.params().motor_tau_down_s;
  RunStats st;
  const int steps = static_cast<int>(std::lround(duration_s / kPlantDt));
  int still = 0;
  for (int i = 0; i < steps; ++i) {
    if (i % kStepsPerControl == 0) {
      StateEstimate e;
      e.t_s = i * kPlantDt;
      e.R_WB = attitudeOf(x);
      e.omega_B = rateOf(x);
      const RotorCommand rc = c->update(e, target);
      cmd = rc.thrust_N;
      if (rc.status == ControlStatus::kFallback || rc.status == ControlStatus::kInvalidInput) {
        ++st.bad_status;
      }
      st.finite = st.finite && cmd.allFinite() && cmd.size() == n;
      for (int j = 0; j < n; ++j) {
        st.max_bound_violation_N = std::max(
            {st.max_bound_violation_N, v.params().f_min_N - cmd(j), cmd(j) - v.params().f_max_N});
      }
    }
    for (int j = 0; j < n; ++j) {
      const double tau = cmd(j) > f(j) ? tau_up : tau_down;
      f(j) = cmd(j) + (f(j) - cmd(j)) * std::exp(-kPlantDt / tau);
    }
    plant.step(x, f, kPlantDt, &x);
    const double t = (i + 1) * kPlantDt;
    const double err = so3::angle(attitudeOf(x)) / kDeg;
    const double tilt = std::acos(std::clamp(x(8), -1.0, 1.0)) / kDeg;
    if (err >= 2.0) {
      st.settle_s = -1.0;
    } else if (st.settle_s < 0.0) {
      st.settle_s = t;
    }
    if (tilt >= 2.0) {
      st.tilt_settle_s = -1.0;
    } else if (st.tilt_settle_s < 0.0) {
      st.tilt_settle_s = t;
    }
    st.max_rate = std::max(st.max_rate, rateOf(x).norm());
    if (st.first_tilt_s < 0.0 && tilt < 2.0) st.first_tilt_s = t;
    if (st.first_tilt_s >= 0.0) st.max_tilt_after = std::max(st.max_tilt_after, tilt);
    still = (err < 0.2 && rateOf(x).norm() < 0.01) ? still + 1 : 0;
    if (stop_when_still && still >= 200) break;
  }
  st.final_error_deg = so3::angle(attitudeOf(x)) / kDeg;
  return st;
}

struct Start {
  const char* name;
  Vec3 axis;
  double angle_deg;
};

class RecoveryTest : public ::testing::TestWithParam<Start> {};

TEST_P(RecoveryTest, ErrorBelowTwoDegreesWithinOneSecondThrustsInBounds) {
  const Start s = GetParam();
  NmpcAttitudeController c(firefly());
  const RunStats st = run(&c, so3::exp(s.axis.normalized() * s.angle_deg * kDeg), 1.5);
  std::cout << s.name << ": settled below 2 deg at " << st.settle_s << " s, max rate "
            << st.max_rate << " rad/s\n";
  EXPECT_TRUE(st.finite);
  EXPECT_LE(st.max_bound_violation_N, 0.0);
  EXPECT_EQ(st.bad_status, 0);
  ASSERT_GE(st.settle_s, 0.0) << "never settled; final error " << st.final_error_deg << " deg";
  EXPECT_LE(st.settle_s, 1.0);
}

INSTANTIATE_TEST_SUITE_P(
    PaperStarts, RecoveryTest,
    ::testing::Values(Start{"x90", Vec3(1, 0, 0), 90.0}, Start{"y90", Vec3(0, 1, 0), 90.0},
                      Start{"diag90", Vec3(1, 1, 0), 90.0}, Start{"x180", Vec3(1, 0, 0), 180.0},
                      Start{"y180", Vec3(0, 1, 0), 180.0}, Start{"diag180", Vec3(1, 1, 0), 180.0}),
    [](const ::testing::TestParamInfo<Start>& i) { return std::string(i.param.name); });

TEST(LiteralPaperOcp, StaysUpsideDownFromExactly180DegreesAndFallsIntoTheFalseMinimum) {
  // No governor: e_R, e_omega and the cone all have zero gradient at the exact flip, so the
  // Gauss-Newton step is zero and the vehicle hovers upside down...
  NmpcControllerSettings s;
  s.governor.enabled = false;
  NmpcAttitudeController c(firefly(), s);
  RunStats st = run(&c, so3::exp(Vec3(M_PI, 0.0, 0.0)), 1.0);
  EXPECT_GT(st.final_error_deg, 179.0);
  EXPECT_LE(st.max_bound_violation_N, 0.0);
  // ... and from 150 deg about a tilted axis it turns the wrong way, into the false minimum of
  // |e_R|^2 = sin^2(angle) at 180 deg.
  c.reset();
  st = run(&c, so3::exp(Vec3(1.0, 0.0, 1.0).normalized() * 150.0 * kDeg), 2.0);
  EXPECT_GT(st.final_error_deg, 170.0);
}

TEST(RecoverySweep, FiftyRandomAttitudes) {
  std::mt19937 rng(20150926);
  NmpcAttitudeController c(firefly());
  double worst_tilt = 0.0, worst_after = 0.0, worst = 0.0, worst_violation = 0.0;
  int bad = 0;
  for (int trial = 0; trial < 50; ++trial) {
    c.reset();
    const Mat3 R0 = so3nmpc::testing::randomRotation(rng);
    const RunStats st = run(&c, R0, 3.5, /*stop_when_still=*/true);
    SCOPED_TRACE("trial " + std::to_string(trial) + ", initial error " +
                 std::to_string(so3::angle(R0) / kDeg) + " deg");
    EXPECT_TRUE(st.finite);
    // Upright within 1 s from every attitude, and it stays near upright (the heading manoeuvre
    // that follows may tilt it a little) ...
    EXPECT_GE(st.first_tilt_s, 0.0);
    EXPECT_LE(st.first_tilt_s, 1.0);
    EXPECT_LE(st.max_tilt_after, 3.0);
    // ... and the whole attitude, whose yaw authority is an order of magnitude smaller (rotor
    // drag torque only), below 2 deg for good within 3 s.
    EXPECT_GE(st.settle_s, 0.0) << "final error " << st.final_error_deg;
    EXPECT_LE(st.settle_s, 3.0);
    bad += st.bad_status;
    worst_violation = std::max(worst_violation, st.max_bound_violation_N);
    worst_tilt = std::max(worst_tilt, st.first_tilt_s < 0 ? 99.0 : st.first_tilt_s);
    worst_after = std::max(worst_after, st.max_tilt_after);
    worst = std::max(worst, st.settle_s < 0 ? 99.0 : st.settle_s);
  }
  std::cout << "sweep: upright (tilt < 2 deg) at worst after " << worst_tilt
            << " s, largest tilt after that " << worst_after << " deg, attitude settled at worst "
            << worst << " s\n";
  EXPECT_EQ(bad, 0);
  EXPECT_LE(worst_violation, 0.0);
}

TEST(RecoveryInFullPlant, FromExactly180DegreesWithMotorsAndRotorDrag) {
  const Vehicle& v = firefly();
  PlantSettings ps;
  Plant plant(fireflyParams(), ps);
  PlantState init = hoverState(Vec3(0, 0, 50));
  init.R_WB = so3::exp(Vec3(0.0, M_PI, 0.0));
  plant.reset(init);
  NmpcAttitudeController c(v);
  AttitudeTarget target;
  target.thrust_N = v.mass() * kGravity;
  double settle = -1.0;
  double violation = 0.0;
  for (int i = 0; i < 1500; ++i) {
    if (i % kStepsPerControl == 0) {
      const RotorCommand rc = c.update(plant.measure(), target);
      for (int j = 0; j < v.rotorCount(); ++j) {
        violation = std::max({violation, -rc.thrust_N(j), rc.thrust_N(j) - v.params().f_max_N});
      }
      plant.setCommand(rc.thrust_N);
    }
    plant.step();
    const double err = so3::angle(plant.state().R_WB) / kDeg;
    if (err >= 2.0) {
      settle = -1.0;
    } else if (settle < 0.0) {
      settle = plant.time();
    }
  }
  std::cout << "full plant, 180 deg about y: settled below 2 deg at " << settle << " s\n";
  EXPECT_LE(violation, 0.0);
  ASSERT_GE(settle, 0.0);
  EXPECT_LE(settle, 1.0);
}

TEST(RecoveryInFullPlant, CascadeRecoversExactFlipsFromFiveMetresWithoutGroundContact) {
  // What the position loop adds: it sees the vehicle fall and asks for its maximum thrust; the
  // governor asks for the least collective the turn needs while the thrust points away from b3_d
  // and for that maximum once it points up, and the loop's integrator holds while governed.
  const Vehicle& v = firefly();
  for (const Vec3& axis : {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(1, 1, 0)}) {
    CascadeController c(std::make_unique<PositionLqrController>(v),
                        std::make_unique<NmpcAttitudeController>(v), "nmpc");
    Plant plant(fireflyParams(), PlantSettings{});
    PlantState init = hoverState(Vec3(0, 0, 5));
    init.R_WB = so3::exp(axis.normalized() * M_PI);
    plant.reset(init);
    FlatReference ref;
    ref.p_W = Vec3(0, 0, 5);
    double z_min = 5.0, upright = -1.0;
    for (int i = 0; i < 4000; ++i) {
      if (i % kStepsPerControl == 0) plant.setCommand(c.update(plant.measure(), ref).thrust_N);
      plant.step();
      z_min = std::min(z_min, plant.state().p_W.z());
      if (upright < 0.0 && plant.state().R_WB(2, 2) > std::cos(10.0 * kDeg)) upright = plant.time();
    }
    std::cout << "cascade flip about [" << axis.transpose() << "]: upright at " << upright
              << " s, lowest altitude " << z_min << " m\n";
    EXPECT_GT(z_min, 0.0);
    EXPECT_GE(upright, 0.0);
    EXPECT_LT(upright, 1.0);
    EXPECT_NEAR(plant.state().p_W.z(), 5.0, 0.2);  // back at the reference after 4 s
  }
}

}  // namespace
