// NmpcAttitudeController: the AttitudeController contract (hover, bounds, status), horizon
// references extrapolated from the target, rotor failure handling, bad inputs, the governor's
// engagement, reset, timings, and no heap allocation in update().
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <random>

#include "so3nmpc/lie/so3.hpp"
#include "so3nmpc/model/attitude_dynamics.hpp"
#include "so3nmpc/nmpc/nmpc_attitude_controller.hpp"
#include "testing/alloc_counter.hpp"

using namespace so3nmpc;
using namespace so3nmpc::nmpc;

namespace {

const Vehicle& firefly() {
  static const Vehicle v(fireflyParams());
  return v;
}

double hover() { return firefly().mass() * kGravity; }

StateEstimate estimate(const Mat3& R, const Vec3& w = Vec3::Zero(), double t = 0.0) {
  StateEstimate e;
  e.t_s = t;
  e.R_WB = R;
  e.omega_B = w;
  return e;
}

AttitudeTarget target(const Mat3& R_d = Mat3::Identity(), const Vec3& w_d = Vec3::Zero()) {
  AttitudeTarget t;
  t.R_d = R_d;
  t.omega_d = w_d;
  t.thrust_N = hover();
  return t;
}

bool inBounds(const RotorVec& u, const RotorVec& lo, const RotorVec& hi) {
  return u.allFinite() && (u.array() >= lo.array() - 1e-12).all() &&
         (u.array() <= hi.array() + 1e-12).all();
}

/// Runs the controller on its own prediction model (one interval per update).
Vec12 fly(NmpcAttitudeController* c, Vec12 x, const AttitudeTarget& t, int steps,
          RotorVec* last = nullptr) {
  for (int i = 0; i < steps; ++i) {
    const RotorCommand cmd = c->update(estimate(attitudeOf(x), rateOf(x)), t);
    c->ocp().dynamics(x, cmd.thrust_N, &x);
    if (last) *last = cmd.thrust_N;
  }
  return x;
}

TEST(NmpcAttitudeController, HoversAtHoverThrust) {
  NmpcAttitudeController c(firefly());
  EXPECT_EQ(c.name(), "nmpc");
  const RotorCommand cmd = c.update(estimate(Mat3::Identity()), target());
  EXPECT_EQ(cmd.status, ControlStatus::kOk);
  ASSERT_EQ(cmd.thrust_N.size(), 6);
  EXPECT_LT((cmd.thrust_N - RotorVec::Constant(6, hover() / 6)).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_GT(c.lastStep().feedback_time_s, 0.0);
  EXPECT_GT(c.lastStep().prepare_time_s, 0.0);
  EXPECT_FALSE(c.lastStep().governor_engaged);
}

TEST(NmpcAttitudeController, HorizonReferencesFollowTheTargetRate) {
  NmpcAttitudeController c(firefly());
  const Mat3 R_d = so3::exp(Vec3(0.1, 0.0, 0.4));
  const Vec3 w_d(0.2, -0.1, 0.8);
  c.update(estimate(R_d), target(R_d, w_d));
  // Prepared for the next step: node k is (1 + k) intervals after the target's time.
  const double dt = c.ocp().dt();
  for (int k = 0; k <= c.ocp().N(); ++k) {
    const Mat3 expected = R_d * so3::exp((1 + k) * dt * w_d);
    EXPECT_LT((c.solver().nodeParams(k).R_d - expected).cwiseAbs().maxCoeff(), 1e-12) << k;
    EXPECT_EQ(c.solver().nodeParams(k).omega_d, w_d);
  }
}

TEST(NmpcAttitudeController, TracksAModerateErrorWithThrustsInBounds) {
  NmpcAttitudeController c(firefly());
  RotorVec u;
  const Vec12 x =
      fly(&c, packAttitude(so3::exp(Vec3(0.3, -0.2, 0.1)), Vec3::Zero()), target(), 200, &u);
  EXPECT_LT(so3::angle(attitudeOf(x)), 1.0 * M_PI / 180.0);
  EXPECT_TRUE(inBounds(u, firefly().fMin(), firefly().fMax()));
}

TEST(NmpcAttitudeController, RotorFailureZeroesTheRotorSharesThrustOverFourAndFreesHeading) {
  NmpcAttitudeController c(firefly());
  Vec12 x = packAttitude(Mat3::Identity(), Vec3::Zero());
  x = fly(&c, x, target(), 5);
  const int failed = 2, opposite = firefly().oppositeRotor(failed);
  c.notifyRotorFailure(failed);
  EXPECT_TRUE(c.rotorFailed(failed));
  EXPECT_FALSE(c.rotorFailed(opposite));
  const ocp::NodeParams& p = c.solver().nodeParams(0);
  EXPECT_EQ(p.f_max(failed), 0.0);
  EXPECT_GT(p.f_max(opposite), 0.0);
  EXPECT_EQ(p.u_ss(failed), 0.0);
  EXPECT_EQ(p.u_ss(opposite), 0.0);
  EXPECT_NEAR(p.u_ss.sum(), hover(), 1e-9);
  for (int i = 0; i < 6; ++i) {
    if (i != failed && i != opposite) {
      EXPECT_NEAR(p.u_ss(i), hover() / 4, 1e-12);
    }
  }
  EXPECT_TRUE(p.free_heading);
  // The very next command already respects the failure; the vehicle stays level, also with a
  // noisy estimate (the references are built from the iterate, which must not leak its
  // off-SO(3) drift into them).
  RotorCommand cmd = c.update(estimate(attitudeOf(x), rateOf(x)), target());
  EXPECT_EQ(cmd.thrust_N(failed), 0.0);
  std::mt19937 rng(4);
  std::normal_distribution<double> noise(0.0, 0.01);
  const AttitudeTarget turn = target(so3::exp(Vec3(0.0, 0.0, 1.0)));
  for (int i = 0; i < 200; ++i) {
    const Mat3 R_meas = attitudeOf(x) * so3::exp(Vec3(noise(rng), noise(rng), noise(rng)));
    const Vec3 w_meas = rateOf(x) + Vec3(noise(rng), noise(rng), noise(rng));
    cmd = c.update(estimate(R_meas, w_meas), turn);
    ASSERT_EQ(cmd.thrust_N(failed), 0.0) << "step " << i;
    ASSERT_FALSE(c.lastStep().references_rejected) << "step " << i;
    c.ocp().dynamics(x, cmd.thrust_N, &x);
  }
  RotorVec u;
  x = fly(&c, x, turn, 100, &u);
  EXPECT_EQ(u(failed), 0.0);
  EXPECT_GT(attitudeOf(x)(2, 2), std::cos(2.0 * M_PI / 180.0));
  // Out-of-range rotor ids are ignored; reset() forgets the failure.
  c.notifyRotorFailure(-1);
  c.notifyRotorFailure(6);
  c.reset();
  EXPECT_FALSE(c.rotorFailed(failed));
  cmd = c.update(estimate(Mat3::Identity()), target());
  EXPECT_GT(cmd.thrust_N(failed), 1.0);
}

TEST(NmpcAttitudeController, BadStateOrTargetGivesASafeCommandAndRecovers) {
  NmpcAttitudeController c(firefly());
  Vec12 x = packAttitude(so3::exp(Vec3(0.2, 0, 0)), Vec3::Zero());
  x = fly(&c, x, target(), 3);
  StateEstimate bad = estimate(attitudeOf(x), rateOf(x));
  bad.omega_B.x() = std::numeric_limits<double>::quiet_NaN();
  RotorCommand cmd = c.update(bad, target());
  EXPECT_EQ(cmd.status, ControlStatus::kInvalidInput);
  EXPECT_TRUE(inBounds(cmd.thrust_N, firefly().fMin(), firefly().fMax()));
  AttitudeTarget nan_target = target();
  nan_target.thrust_N = std::numeric_limits<double>::quiet_NaN();
  cmd = c.update(estimate(attitudeOf(x), rateOf(x)), nan_target);
  EXPECT_EQ(cmd.status, ControlStatus::kInvalidInput);
  EXPECT_TRUE(c.lastStep().target_rejected);
  EXPECT_TRUE(inBounds(cmd.thrust_N, firefly().fMin(), firefly().fMax()));
  EXPECT_NEAR(cmd.target.thrust_N, hover(), 1e-12);  // the last good target was used
  cmd = c.update(estimate(attitudeOf(x), rateOf(x)), target());
  EXPECT_TRUE(cmd.status == ControlStatus::kOk || cmd.status == ControlStatus::kRelaxed);
}

TEST(NmpcAttitudeController, GovernorEngagesOnlyForLargeErrors) {
  NmpcAttitudeController c(firefly());
  c.update(estimate(so3::exp(Vec3(0.2, 0, 0))), target());
  EXPECT_FALSE(c.lastStep().governor_engaged);
  c.reset();
  c.update(estimate(so3::exp(Vec3(M_PI, 0, 0))), target());
  EXPECT_TRUE(c.lastStep().governor_engaged);
  // The relaxed cone never asks for more than the planned terminal attitude.
  const ocp::NodeParams& pN = c.solver().nodeParams(c.ocp().N());
  EXPECT_LE(pN.cone_cos_min, pN.R_d(2, 2));
}

// A measurement far from the prepared prediction (here a hover that is suddenly upside down)
// is re-planned before the feedback: the very first command after the jump already flies the
// governor's turn, where without it the command is the one prepared for hover.
TEST(NmpcAttitudeController, AJumpInTheStateIsReplannedBeforeTheFeedback) {
  for (const bool on : {true, false}) {
    NmpcControllerSettings s;
    if (!on) s.replan_angle_rad = 0.0;
    NmpcAttitudeController c(firefly(), s);
    for (int i = 0; i < 5; ++i) c.update(estimate(Mat3::Identity()), target());
    EXPECT_FALSE(c.lastStep().replanned);
    so3nmpc::testing::AllocationGuard guard;
    const RotorCommand cmd = c.update(estimate(so3::exp(Vec3(M_PI, 0, 0))), target());
    EXPECT_EQ(guard.count(), 0u);
    EXPECT_EQ(c.lastStep().replanned, on);
    EXPECT_EQ(cmd.governed, on);
    EXPECT_TRUE(inBounds(cmd.thrust_N, firefly().fMin(), firefly().fMax()));
    // Turning: one side of rotors well above the other (roll about x).
    const double spread = cmd.thrust_N.maxCoeff() - cmd.thrust_N.minCoeff();
    if (on) {
      EXPECT_GT(spread, 4.0);
    } else {
      EXPECT_LT(spread, 0.5);
    }
  }
  NmpcControllerSettings bad;
  bad.replan_angle_rad = -1.0;
  EXPECT_NE(validate(bad).find("replan_angle_rad"), std::string::npos);
}

TEST(NmpcAttitudeController, ControlPeriodSetsTheShift) {
  NmpcControllerSettings s;
  s.control_period_s = 0.01;  // two 5 ms intervals
  NmpcAttitudeController c(firefly(), s);
  EXPECT_EQ(c.solver().settings().shift_intervals, 2);
  // Measured from the estimates' time stamps when the period is not given.
  NmpcAttitudeController m(firefly());
  EXPECT_EQ(m.solver().settings().shift_intervals, 1);
  m.update(estimate(Mat3::Identity(), Vec3::Zero(), 1.0), target());
  m.update(estimate(Mat3::Identity(), Vec3::Zero(), 1.015), target());
  EXPECT_EQ(m.solver().settings().shift_intervals, 3);
  s.control_period_s = -1.0;
  EXPECT_THROW(NmpcAttitudeController(firefly(), s), std::invalid_argument);
  s = NmpcControllerSettings{};
  s.ocp.num_intervals = 0;
  try {
    NmpcAttitudeController bad(firefly(), s);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ocp.num_intervals"), std::string::npos) << e.what();
  }
}

// With the governor's spin target every node asks for the one target attitude, heading and yaw
// rate free, at the ordinary input weight, and U_ss is a collective with no moment whose sum is
// the thrust asked for.
TEST(NmpcAttitudeController, SpinTargetNodesAskForTheTargetWithoutMoments) {
  NmpcAttitudeController c(firefly());
  const Vec12 x = packAttitude(so3::exp(Vec3(1.9, 0.2, 0.0)), Vec3(1.0, 0.0, 9.0));
  const RotorCommand cmd = c.update(estimate(attitudeOf(x), rateOf(x)), target());
  ASSERT_TRUE(c.lastStep().spin_target);
  // The command says what it flew (the log's spin_target column).
  EXPECT_TRUE(cmd.governed && cmd.spin_target);
  NmpcAttitudeController slow(firefly());
  const RotorCommand tilt_only =
      slow.update(estimate(attitudeOf(x), Vec3(1.0, 0.0, 0.5)), target());
  EXPECT_TRUE(tilt_only.governed);
  EXPECT_FALSE(tilt_only.spin_target);
  // ... the references its feedback solved with, not the ones prepared after it: from hover,
  // without re-planning, the jump into the spin is flown with the hover's references while the
  // next step's are already the spin target's.
  for (const bool replan : {true, false}) {
    NmpcControllerSettings s;
    if (!replan) s.replan_angle_rad = 0.0;
    NmpcAttitudeController h(firefly(), s);
    for (int i = 0; i < 5; ++i) h.update(estimate(Mat3::Identity()), target());
    const RotorCommand jump = h.update(estimate(attitudeOf(x), rateOf(x)), target());
    EXPECT_TRUE(h.lastStep().spin_target) << "replan " << replan;
    EXPECT_EQ(jump.spin_target, replan);
    EXPECT_EQ(jump.governed, replan);
  }
  const ocp::NodeParams& p0 = c.solver().nodeParams(0);
  for (int k = 0; k <= c.ocp().N(); ++k) {
    const ocp::NodeParams& p = c.solver().nodeParams(k);
    EXPECT_TRUE(p.R_d.isApprox(p0.R_d, 1e-12)) << "node " << k;
    EXPECT_TRUE(p.free_heading && p.free_yaw_rate) << "node " << k;
    EXPECT_EQ(p.input_weight_scale, 1.0) << "node " << k;
    const Vec4 w = firefly().allocation() * p.u_ss;
    EXPECT_LT(w.tail<3>().norm(), 1e-6) << "node " << k;
    EXPECT_NEAR(p.thrust_N, p.u_ss.sum(), 1e-9) << "node " << k;
  }
  // The target leans b3 up toward level, away from the measured 110 deg.
  EXPECT_GT(p0.R_d(2, 2), attitudeOf(x)(2, 2) + 0.5);
}

// Sweep case 206 of the 1003-case sweep: 104 deg from up, spinning at 3.7 rad/s about b3.
Mat3 case206() {
  return Eigen::Quaterniond(0.275307663, 0.7756731616, -0.1412942725, -0.5500661466)
      .normalized()
      .toRotationMatrix();
}
const Vec3 kCase206Rate(-9.204, 11.176, -3.714);

// The recovery law (nmpc/recovery_law.hpp): from case 206's start the spin target applies and a
// law's rollout recovers within the trusted loss, so that law's command is flown until b3 is
// within exit_tilt_rad of up, and not again in that engagement; not with the law disabled, not
// for a spin faster than max_spin_rad_s, not with a rotor failed.
TEST(NmpcAttitudeController, TheRecoveryLawFliesWhatItsRolloutRecovers) {
  NmpcAttitudeController c(firefly());
  Vec12 x = packAttitude(case206(), kCase206Rate);
  RotorCommand cmd = c.update(estimate(attitudeOf(x), rateOf(x)), target());
  ASSERT_TRUE(cmd.spin_target);
  // The 32 rollouts take 6 steps of 6 (laws_per_step); the best so far flies from the first.
  const int laws = static_cast<int>(defaultRecoveryFamily().size());
  const int choosing = (laws + c.settings().recovery_law.laws_per_step - 1) /
                       c.settings().recovery_law.laws_per_step;
  EXPECT_TRUE(cmd.recovery_law);
  ASSERT_GE(c.lastStep().recovery_law, 0);
  EXPECT_LE(c.lastStep().recovery_prediction.loss_m, c.settings().recovery_law.max_predicted_loss_m);
  EXPECT_TRUE(inBounds(cmd.thrust_N, firefly().fMin(), firefly().fMax()));
  int law_steps = 0, after = 0;
  bool ended = false;
  const double cos_exit = std::cos(c.settings().recovery_law.exit_tilt_rad);
  for (int i = 0; i < 300; ++i) {
    c.ocp().dynamics(x, cmd.thrust_N, &x);
    const double cz = attitudeOf(x)(2, 2);
    cmd = c.update(estimate(attitudeOf(x), rateOf(x)), target());
    if (cmd.recovery_law) {
      ++law_steps;
      EXPECT_FALSE(ended) << "step " << i << ": the law came back";
      EXPECT_LT(cz, cos_exit) << "step " << i << ": flown below the exit tilt";
    } else {
      ended = true;
      ++after;
    }
  }
  EXPECT_GT(law_steps, 20);
  EXPECT_TRUE(ended);
  // It got b3 up (attitude only: the law's collective does not matter here).
  EXPECT_GT(attitudeOf(x)(2, 2), cos_exit);

  // Never: disabled, spinning faster than max_spin_rad_s, a rotor failed. (Held at the start
  // for the few steps the choice would take.)
  const auto flown = [&](NmpcAttitudeController& k, const Vec3& w) {
    bool any = false;
    for (int i = 0; i < choosing + 2; ++i) any |= k.update(estimate(case206(), w), target()).recovery_law;
    return any;
  };
  NmpcControllerSettings s;
  s.recovery_law.enabled = false;
  NmpcAttitudeController off(firefly(), s);
  EXPECT_FALSE(flown(off, kCase206Rate));
  NmpcAttitudeController fast(firefly());
  EXPECT_TRUE(fast.update(estimate(case206(), Vec3(-9.204, 11.176, -9.0)), target()).spin_target);
  EXPECT_FALSE(flown(fast, Vec3(-9.204, 11.176, -9.0)));
  NmpcAttitudeController failed(firefly());
  failed.notifyRotorFailure(2);
  EXPECT_FALSE(flown(failed, kCase206Rate));
  NmpcAttitudeController held(firefly());
  EXPECT_TRUE(flown(held, kCase206Rate));
}

// The altitude the law's flight may lose is counted from where the choice began: with more
// than the trusted loss already gone while choosing, no law is flown; flying, a rotor failure, a
// reset or a flight that leaves its prediction by more than 1 m of altitude hand back to the
// NMPC.
// The long-way latch (nmpc/recovery_law.hpp) is the flown law's: the command flown and the
// re-rollout of the law flying carry it, a law chosen anew starts with its own open latch, as
// its rollout did. Checked against a RecoveryLaw of the same settings fed the same states: case
// 573's attitude, its rate turning away from up, once reversed (which ends the long way of the
// law flying), then away again, with the choice spread over one law per step.
TEST(NmpcAttitudeController, TheLongWayLatchIsCarriedAsTheRolloutsCarryIt) {
  NmpcControllerSettings s;
  const std::vector<RecoveryLawGains> fam = defaultRecoveryFamily();
  s.recovery_law.family.clear();
  for (const RecoveryLawGains& g : fam)
    if (g.long_way_gain > 0.0) s.recovery_law.family.push_back(g);
  ASSERT_EQ(s.recovery_law.family.size(), 8u);
  s.recovery_law.laws_per_step = 1;
  NmpcAttitudeController c(firefly(), s);
  RecoveryLaw ref(firefly(), s.recovery_law);
  const Mat3 R = Eigen::Quaterniond(0.3412379208, -0.01688964332, 0.9202179063, -0.190972318)
                     .normalized()
                     .toRotationMatrix();
  const Vec3 away(-1.299285939, 7.280011518, 3.519318814);
  const Vec3 toward(-away.x(), -away.y(), away.z());
  bool latch = true;
  int prev = -1, flown = 0, rerolled = 0, latch_closed_while_choosing = 0;
  RotorVec last = RotorVec::Constant(6, firefly().hoverThrustPerRotor());
  for (int i = 0; i < 10; ++i) {
    const Vec3& w = i == 2 ? toward : away;
    const RotorCommand cmd = c.update(estimate(R, w), target());
    const int law = c.lastStep().recovery_law;
    if (cmd.recovery_law) {
      ASSERT_GE(law, 0);
      if (law != prev) {
        latch = true;
      } else {
        const RecoveryPrediction p =
            ref.predict(law, R, w, 0.0, last, s.recovery_law.max_predicted_loss_m, latch);
        EXPECT_NEAR(p.loss_m, c.lastStep().recovery_prediction.loss_m, 1e-9) << "step " << i;
        ++rerolled;
      }
      const RotorVec expected = ref.command(law, R, w, 0.0, &latch);
      EXPECT_TRUE(cmd.thrust_N.isApprox(expected, 1e-12)) << "step " << i << " law " << law;
      if (!latch && i < 8) ++latch_closed_while_choosing;
      ++flown;
      prev = law;
    } else {
      prev = -1;
    }
    last = cmd.thrust_N;
  }
  EXPECT_GT(flown, 3);
  EXPECT_GT(rerolled, 0);
  EXPECT_GT(latch_closed_while_choosing, 0);  // the script does reach the latch
}

TEST(NmpcAttitudeController, TheRecoveryLawIsGivenUpWhenItsPredictionNoLongerHolds) {
  const auto at = [](double z) {
    StateEstimate e = estimate(case206(), kCase206Rate);
    e.p_W.z() = z;
    return e;
  };
  const auto flyUntilTheLaw = [&](NmpcAttitudeController& c, double z) {
    for (int i = 0; i < 6; ++i)
      if (c.update(at(z), target()).recovery_law) return true;
    return false;
  };
  const double trusted = NmpcControllerSettings{}.recovery_law.max_predicted_loss_m;
  const double abort_loss = trusted + NmpcAttitudeController::kLawAbortLoss_m;
  // While choosing: sinking more than the best rollout so far predicts (but less than the
  // trusted loss) leaves no law that can do better; given up at once.
  NmpcAttitudeController sunk(firefly());
  EXPECT_TRUE(sunk.update(at(10.0), target()).recovery_law);
  const double predicted = sunk.lastStep().recovery_prediction.loss_m;
  ASSERT_LT(predicted + 1.0, trusted);
  bool any = false;
  for (int i = 0; i < 8; ++i) any |= sunk.update(at(9.0 - predicted), target()).recovery_law;
  EXPECT_FALSE(any);
  // Flying once the choice is over (32 laws at 6 per step): 0.1 m short of the trusted loss +
  // 1 m below where the choice began it flies on, 0.1 m beyond it is given up.
  NmpcAttitudeController low(firefly());
  for (int i = 0; i < 8; ++i) ASSERT_TRUE(low.update(at(10.0), target()).recovery_law) << i;
  EXPECT_TRUE(low.update(at(10.1 - abort_loss), target()).recovery_law);
  EXPECT_FALSE(low.update(at(9.9 - abort_loss), target()).recovery_law);
  EXPECT_FALSE(low.update(at(9.7), target()).recovery_law);  // and not again
  // A rotor failure while flying.
  NmpcAttitudeController failing(firefly());
  ASSERT_TRUE(flyUntilTheLaw(failing, 10.0));
  failing.notifyRotorFailure(3);
  EXPECT_FALSE(failing.update(at(10.0), target()).recovery_law);
  // Given up, it stays given up for the engagement; a reset starts a new one, which chooses
  // afresh.
  NmpcAttitudeController reset(firefly());
  const double deep = 9.0 - abort_loss;  // beyond the abort and any prediction
  ASSERT_TRUE(flyUntilTheLaw(reset, 10.0));
  EXPECT_FALSE(reset.update(at(deep), target()).recovery_law);
  EXPECT_FALSE(flyUntilTheLaw(reset, deep));
  reset.reset();
  EXPECT_TRUE(reset.update(at(deep), target()).recovery_law);
  NmpcControllerSettings s;
  s.recovery_law.max_predicted_loss_m = -1.0;
  EXPECT_NE(validate(s).find("recovery_law.max_predicted_loss_m"), std::string::npos);
  s = NmpcControllerSettings{};
  s.recovery_law.exit_tilt_rad = 1.5;
  s.recovery_law.min_tilt_rad = 1.0;
  EXPECT_NE(validate(s).find("recovery_law.min_tilt_rad must be above exit_tilt_rad"),
            std::string::npos) << validate(s);
}

TEST(NmpcAttitudeController, UpdateDoesNotAllocate) {
  NmpcAttitudeController c(firefly());
  Vec12 x = packAttitude(so3::exp(Vec3(2.8, 0.3, 0.0)), Vec3::Zero());  // governor engaged
  RotorCommand cmd = c.update(estimate(attitudeOf(x)), target());
  StateEstimate bad = estimate(Mat3::Zero());
  NmpcAttitudeController r(firefly());
  r.update(estimate(Mat3::Identity()), target());
  so3nmpc::testing::AllocationGuard guard;
  for (int i = 0; i < 100; ++i) {
    cmd = c.update(i == 50 ? bad : estimate(attitudeOf(x), rateOf(x)), target());
    c.ocp().dynamics(x, cmd.thrust_N, &x);
  }
  // A fast spin about b3, far from level: the governor's spin target.
  x = packAttitude(so3::exp(Vec3(1.9, 0.2, 0.0)), Vec3(1.0, 0.0, 9.0));
  int spin_steps = 0;
  for (int i = 0; i < 10; ++i) {
    cmd = c.update(estimate(attitudeOf(x), rateOf(x)), target());
    c.ocp().dynamics(x, cmd.thrust_N, &x);
    spin_steps += c.lastStep().spin_target ? 1 : 0;
  }
  EXPECT_GT(spin_steps, 0);
  // A jump from hover into a moderate spin the recovery law flies: its choice (the rollouts)
  // and its commands.
  Vec12 y = packAttitude(case206(), kCase206Rate);
  int law_steps = 0;
  for (int i = 0; i < 20; ++i) {
    cmd = r.update(estimate(attitudeOf(y), rateOf(y)), target());
    r.ocp().dynamics(y, cmd.thrust_N, &y);
    law_steps += cmd.recovery_law ? 1 : 0;
  }
  EXPECT_GT(law_steps, 0);
  c.notifyRotorFailure(1);
  for (int i = 0; i < 10; ++i) cmd = c.update(estimate(attitudeOf(x), rateOf(x)), target());
  const std::size_t n = guard.count();
  EXPECT_FALSE(c.lastStep().references_rejected);
  EXPECT_EQ(n, 0u);
  EXPECT_TRUE(so3nmpc::testing::AllocationGuard::active());
}

}  // namespace
