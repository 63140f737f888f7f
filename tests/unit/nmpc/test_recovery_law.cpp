// RecoveryLaw: the law's command (bounded, finite, turning b3 up, hover when level; the long
// way carrying a turn away on, once), its rollout (agrees with an independent integration of
// the same law, levels from upside down with a plausible loss), the choice (the least loss of
// the family; the long way where the short way cannot), the settings' validation, and no heap
// allocation.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "so3nmpc/lie/so3.hpp"
#include "so3nmpc/nmpc/recovery_law.hpp"
#include "testing/alloc_counter.hpp"

using namespace so3nmpc;
using namespace so3nmpc::nmpc;

namespace {

const Vehicle& firefly() {
  static const Vehicle v(fireflyParams());
  return v;
}

// A law's command at its start (the long-way latch open), as the controller's first step of it.
RotorVec firstCommand(RecoveryLaw& law, int l, const Mat3& R, const Vec3& w, double v_z) {
  bool long_way = true;
  return law.command(l, R, w, v_z, &long_way);
}

bool inBounds(const RotorVec& f) {
  return f.allFinite() && (f.array() >= firefly().params().f_min_N - 1e-9).all() &&
         (f.array() <= firefly().params().f_max_N + 1e-9).all();
}

// Sweep case 206 of the 1003-case sweep (seed 1): 104 deg from up, spinning at 3.7 rad/s about
// b3; the NMPC under the spin target crashed from 5 m.
Mat3 case206() {
  return Eigen::Quaterniond(0.275307663, 0.7756731616, -0.1412942725, -0.5500661466).normalized()
      .toRotationMatrix();
}

TEST(RecoveryLaw, CommandsAreBoundedAndFiniteEverywhere) {
  RecoveryLaw law(firefly(), {});
  ASSERT_EQ(law.familySize(), 32);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    const Mat3 R = so3::exp(Vec3(u(rng), u(rng), u(rng)) * 3.0);
    const Vec3 w(15 * u(rng), 15 * u(rng), 15 * u(rng));
    for (int l = 0; l < law.familySize(); ++l)
      EXPECT_TRUE(inBounds(firstCommand(law, l, R, w, 3.0 * u(rng)))) << i << " law " << l;
  }
  // Exactly upside down, and unusable inputs: still a bounded command.
  EXPECT_TRUE(inBounds(firstCommand(law, 0, so3::exp(Vec3(M_PI, 0, 0)), Vec3::Zero(), 0.0)));
  EXPECT_TRUE(inBounds(firstCommand(law, 0, Mat3::Constant(NAN), Vec3::Zero(), 0.0)));
  EXPECT_TRUE(inBounds(firstCommand(law, 0, Mat3::Identity(), Vec3::Zero(), NAN)));
  EXPECT_TRUE(inBounds(firstCommand(law, 99, Mat3::Identity(), Vec3::Zero(), 0.0)));
}

TEST(RecoveryLaw, LevelAndAtRestItHovers) {
  RecoveryLaw law(firefly(), {});
  for (int l = 0; l < law.familySize(); ++l) {
    const Vec4 w = firefly().wrench(firstCommand(law, l, Mat3::Identity(), Vec3::Zero(), 0.0));
    EXPECT_NEAR(w(0), firefly().mass() * kGravity, 1e-6) << "law " << l;
    EXPECT_LT(w.tail<3>().norm(), 1e-6) << "law " << l;
  }
  // Sinking it asks for more, climbing for less (k_v).
  const double sink =
      firefly().wrench(firstCommand(law, 0, Mat3::Identity(), Vec3::Zero(), -1.0))(0);
  const double climb =
      firefly().wrench(firstCommand(law, 0, Mat3::Identity(), Vec3::Zero(), 1.0))(0);
  EXPECT_GT(sink, firefly().mass() * kGravity + 1.0);
  EXPECT_LT(climb, firefly().mass() * kGravity - 1.0);
}

TEST(RecoveryLaw, TheMomentTurnsB3BackUp) {
  RecoveryLaw law(firefly(), {});
  // Rolled +60 deg about body x (b3 leaning toward -y): the moment rolls back (negative x),
  // pitched +60 deg about y: back about -y. Beyond 90 deg no collective is asked for.
  for (int l = 0; l < law.familySize(); ++l) {
    const Vec4 roll =
        firefly().wrench(firstCommand(law, l, so3::exp(Vec3(1.05, 0, 0)), Vec3::Zero(), 0));
    EXPECT_LT(roll(1), -0.1) << "law " << l;
    const Vec4 pitch =
        firefly().wrench(firstCommand(law, l, so3::exp(Vec3(0, 1.05, 0)), Vec3::Zero(), 0));
    EXPECT_LT(pitch(2), -0.1) << "law " << l;
    const RotorVec f_down = firstCommand(law, l, so3::exp(Vec3(2.4, 0, 0)), Vec3::Zero(), 0);
    EXPECT_LT(firefly().wrench(f_down)(1), -0.1) << "law " << l;
    // Only the rotors the moment needs: the others off.
    EXPECT_NEAR(f_down.minCoeff(), firefly().params().f_min_N, 1e-6) << "law " << l;
  }
}

// The rollout is checked against a plain integration of the same law written here (the full
// attitude R, explicit Euler on omega, per-millisecond rotor lag), so a sign or frame slip in
// the rollout's up-vector shortcut shows.
TEST(RecoveryLaw, TheRolloutAgreesWithAPlainIntegration) {
  RecoveryLawSettings s;
  s.rollout_s = 3.0;
  RecoveryLaw law(firefly(), s);
  const Vec3 w0(-9.204, 11.176, -3.714);
  const VehicleParams& p = firefly().params();
  for (const int l : {0, 1, 7, 23, 26, 29, 31}) {
    const RecoveryPrediction pr = law.predict(l, case206(), w0, 0.0, RotorVec::Constant(6, 2.5179));
    ASSERT_EQ(pr.law, l);
    Mat3 R = case206();
    Vec3 w = w0;
    RotorVec f = RotorVec::Constant(6, 2.5179);
    double z = 0.0, vz = 0.0, low = 0.0, t_level = -1.0;
    const double h = 0.001;
    RotorVec held = f;
    bool long_way = true;  // the latch, carried as the controller carries it
    for (int k = 0; k < 3000 && t_level < 0.0; ++k) {
      if (k % 5 == 0) held = law.command(l, R, w, vz, &long_way);  // held for the 5 ms period
      for (int i = 0; i < 6; ++i) {
        const double tau = held(i) > f(i) ? p.motor_tau_up_s : p.motor_tau_down_s;
        f(i) = held(i) + (f(i) - held(i)) * std::exp(-h / tau);
      }
      const Vec4 wr = firefly().wrench(f);
      const Mat3& J = firefly().inertia();
      w += h * firefly().inertiaInverse() * (wr.tail<3>() - w.cross(J * w));
      R = R * so3::exp(h * w);
      vz += h * (wr(0) * R(2, 2) / p.mass_kg - kGravity);
      z += h * vz;
      low = std::min(low, z);
      if ((k + 1) % 5 == 0 && R(2, 2) >= std::cos(s.exit_tilt_rad) && vz >= -0.05)
        t_level = (k + 1) * h;
    }
    ASSERT_GT(t_level, 0.0) << "law " << l;
    EXPECT_NEAR(pr.loss_m, -low, 0.02) << "law " << l;
    EXPECT_NEAR(pr.time_s, t_level, 0.011) << "law " << l;
  }
}

// The long way (long_way_gain): below the horizon and turning away from up, a long-way law
// carries the turn on where its short-way twin (the same k_p, c and cancellation at w_y = 1)
// brakes it, and takes the spin about b3 out as its twin does; above the horizon or turning
// toward up the two command the same, and once the long way has ended the law stays its twin.
TEST(RecoveryLaw, TheLongWayCarriesATurnAwayOn) {
  RecoveryLaw law(firefly(), {});
  const std::vector<RecoveryLawGains> fam = defaultRecoveryFamily();
  const auto moment = [&](int l, const Mat3& R, const Vec3& w) {
    return Vec3(firefly().wrench(firstCommand(law, l, R, w, 0.0)).tail<3>());
  };
  int long_laws = 0;
  for (int l = 0; l < law.familySize(); ++l) {
    const RecoveryLawGains& g = fam[static_cast<std::size_t>(l)];
    if (g.long_way_gain == 0.0) continue;
    ++long_laws;
    // Its twin among the short-way laws: the same k_p, c and cancellation at w_y = 1.
    int twin = -1;
    for (int k = 0; k < law.familySize(); ++k) {
      const RecoveryLawGains& h = fam[static_cast<std::size_t>(k)];
      if (h.long_way_gain == 0.0 && h.kp_per_s == g.kp_per_s &&
          h.rate_fraction == g.rate_fraction && h.cancel_gyroscopic == g.cancel_gyroscopic &&
          h.yaw_weight == g.yaw_weight)
        twin = k;
    }
    ASSERT_GE(twin, 0) << "law " << l;
    // Rolled 150 deg about body x: turning about -x takes b3 up again, about +x further away.
    const Mat3 R = so3::exp(Vec3(150.0 * M_PI / 180.0, 0, 0));
    const Vec3 away(5.0, 0.0, 0.0);  // R^T e3 has u_y > 0: e3 x u along -x, so +x turns away
    const Vec3 u = R.transpose() * Vec3::UnitZ();
    ASSERT_LT(Vec3(-u.y(), u.x(), 0.0).dot(away), 0.0);
    EXPECT_GT(moment(l, R, away).x(), 0.1) << "law " << l << ": the turn away is not carried on";
    EXPECT_LT(moment(twin, R, away).x(), -0.1) << "law " << twin << ": the turn is not braked";
    // With a spin about b3 as well: the spin is not carried on (its yaw moment opposes it).
    const Vec3 spinning(5.0, 0.0, 3.0);
    EXPECT_LT(moment(l, R, spinning).z(), -1e-3) << "law " << l;
    // Turning toward up, or above the horizon: as its twin.
    const auto same = [&](const Mat3& Ra, const Vec3& w) {
      return firstCommand(law, l, Ra, w, 0.0).isApprox(firstCommand(law, twin, Ra, w, 0.0), 1e-12);
    };
    EXPECT_TRUE(same(R, -away)) << "law " << l;
    EXPECT_TRUE(same(so3::exp(Vec3(M_PI / 3.0, 0, 0)), away)) << "law " << l;
    // The latch: once the long way has ended (here: turning toward up), a turn away below the
    // horizon is braked like the twin's, for good; while it holds, it stays open.
    bool open = true;
    law.command(l, R, away, 0.0, &open);
    EXPECT_TRUE(open) << "law " << l;
    law.command(l, R, -away, 0.0, &open);
    EXPECT_FALSE(open) << "law " << l;
    EXPECT_TRUE(law.command(l, R, away, 0.0, &open).isApprox(firstCommand(law, twin, R, away, 0.0),
                                                              1e-12))
        << "law " << l;
    EXPECT_FALSE(open);
  }
  EXPECT_EQ(long_laws, 8);
}

// What the long way is for: sweep case 573 (1003-case sweep, seed 1), 134 deg from up turning
// away at 7.4 rad/s with 3.5 rad/s of spin, crashed from 5 m under the NMPC and every short-way
// law; carried on over the bottom it levels within the trusted loss.
TEST(RecoveryLaw, TheLongWayRecoversATurnAwayTheShortWayCannot) {
  RecoveryLaw law(firefly(), {});
  const Mat3 R = Eigen::Quaterniond(0.3412379208, -0.01688964332, 0.9202179063, -0.190972318)
                     .normalized()
                     .toRotationMatrix();
  const Vec3 w(-1.299285939, 7.280011518, 3.519318814);
  const RotorVec f = RotorVec::Constant(6, 2.5179);
  const std::vector<RecoveryLawGains> fam = defaultRecoveryFamily();
  const auto long_way = [&](int l) { return fam[static_cast<std::size_t>(l)].long_way_gain > 0.0; };
  double short_best = 1e9, long_best = 1e9;
  for (int l = 0; l < law.familySize(); ++l) {
    const RecoveryPrediction p = law.predict(l, R, w, 0.0, f);
    if (p.law < 0) continue;
    double& best = long_way(l) ? long_best : short_best;
    best = std::min(best, p.loss_m);
  }
  EXPECT_GT(short_best, 4.5);
  EXPECT_LT(long_best, 3.5);
  const int chosen = law.choose(R, w, 0.0, f).law;
  ASSERT_GE(chosen, 0);
  EXPECT_TRUE(long_way(chosen)) << "law " << chosen;
}

TEST(RecoveryLaw, FromUpsideDownItLevelsWithAPlausibleLoss) {
  RecoveryLaw law(firefly(), {});
  const RecoveryPrediction p = law.choose(so3::exp(Vec3(M_PI, 0, 0)), Vec3::Zero(), 0.0,
                                          RotorVec::Constant(6, firefly().hoverThrustPerRotor()));
  ASSERT_GE(p.law, 0);
  // No schedule beats the minimum-altitude-loss flip (~1.6 m, tools/flip_floor.py); the law is
  // a simple one, within a few metres of it.
  EXPECT_GT(p.loss_m, 1.5);
  EXPECT_LT(p.loss_m, 4.0);
  EXPECT_GT(p.time_s, 0.3);
  EXPECT_LT(p.time_s, 2.0);
  // Level, at rest: levelled at once, nothing lost.
  const RecoveryPrediction h = law.predict(0, Mat3::Identity(), Vec3::Zero(), 0.0,
                                           RotorVec::Constant(6, firefly().hoverThrustPerRotor()));
  EXPECT_EQ(h.law, 0);
  EXPECT_LT(h.loss_m, 1e-6);
}

TEST(RecoveryLaw, TheChoiceIsTheLeastLossOfTheFamily) {
  RecoveryLaw law(firefly(), {});
  const Vec3 w(-9.204, 11.176, -3.714);
  const RotorVec f = RotorVec::Constant(6, 2.5179);
  const RecoveryPrediction best = law.choose(case206(), w, 0.0, f);
  ASSERT_GE(best.law, 0);
  int levelled = 0;
  for (int l = 0; l < law.familySize(); ++l) {
    const RecoveryPrediction p = law.predict(l, case206(), w, 0.0, f);
    if (p.law < 0) continue;
    ++levelled;
    EXPECT_GE(p.loss_m, best.loss_m) << "law " << l;
  }
  EXPECT_GT(levelled, 1);
  // The case the law is for: its best recovery loses well under the 5 m it had.
  EXPECT_LT(best.loss_m, 4.5);
  // A spin no law levels within the rollout: none chosen.
  RecoveryLawSettings s;
  s.rollout_s = 0.05;
  RecoveryLaw short_law(firefly(), s);
  EXPECT_EQ(short_law.choose(case206(), w, 0.0, f).law, -1);
  EXPECT_EQ(short_law.predict(0, Mat3::Constant(NAN), w, 0.0, f).law, -1);
}

TEST(RecoveryLaw, BadSettingsAreNamed) {
  const auto msg = [](const RecoveryLawSettings& s) { return validate(s); };
  RecoveryLawSettings s;
  EXPECT_EQ(msg(s), "");
  s.max_predicted_loss_m = -1.0;
  EXPECT_NE(msg(s).find("recovery_law.max_predicted_loss_m"), std::string::npos);
  s = {};
  s.exit_tilt_rad = 2.0;
  EXPECT_NE(msg(s).find("recovery_law.exit_tilt_rad"), std::string::npos);
  s = {};
  s.rollout_s = NAN;
  EXPECT_NE(msg(s).find("recovery_law.rollout_s"), std::string::npos);
  s = {};
  s.rollout_step_s = 0.0;
  EXPECT_NE(msg(s).find("recovery_law.rollout_step_s"), std::string::npos);
  s = {};
  s.family = defaultRecoveryFamily();
  s.family[3].kd_per_s = 0.0;
  EXPECT_NE(msg(s).find("recovery_law.family[3].kd_per_s"), std::string::npos);
  s.family[3].kd_per_s = 15.0;
  s.family[5].rate_fraction = 1.5;
  EXPECT_NE(msg(s).find("recovery_law.family[5].rate_fraction"), std::string::npos);
  s.family[5].rate_fraction = 0.6;
  s.family[7].long_way_gain = -1.0;
  EXPECT_NE(msg(s).find("recovery_law.family[7].long_way_gain"), std::string::npos);
  s.family[7].long_way_gain = NAN;
  EXPECT_NE(msg(s).find("recovery_law.family[7].long_way_gain"), std::string::npos);
  s.family[7].long_way_gain = 0.5;  // would brake the turn with the thrust off
  EXPECT_NE(msg(s).find("recovery_law.family[7].long_way_gain"), std::string::npos);
  s.family[7].long_way_gain = 3.5;
  EXPECT_NE(msg(s).find("recovery_law.family[7].long_way_gain"), std::string::npos);
  EXPECT_THROW(RecoveryLaw(firefly(), s), std::invalid_argument);
  s.family[7].long_way_gain = 1.0;
  EXPECT_EQ(msg(s), "");
}

TEST(RecoveryLaw, CommandPredictAndChooseDoNotAllocate) {
  RecoveryLaw law(firefly(), {});
  const Vec3 w(-9.204, 11.176, -3.714);
  const RotorVec f = RotorVec::Constant(6, 2.5179);
  so3nmpc::testing::AllocationGuard guard;
  RotorVec c = firstCommand(law, 3, case206(), w, -1.0);
  const RecoveryPrediction p = law.choose(case206(), w, 0.0, f);
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_TRUE(inBounds(c));
  EXPECT_GE(p.law, 0);
}

}  // namespace
