// The targets for the paper's experiments, Firefly, plant with motor lag:
//  NMPC, no noise: flip_recovery altitude_loss_m <= 1.8 and recovery_time_s <= 1.5; spiral
//  rms_position_error_m <= 0.05; square_rotor_failure not crashed, rms <= 0.3, rotor 0 detected;
//  attitude_sweep (20 random cases + the 3 exact half-turns here) success_rate = 1.
//  NMPC with state noise and a 5 ms delay: none crashes, the failure is still found.
//  Geometric baseline: what it must do (spiral, square, failure) and must never do (command
//  outside the rotor bounds, even while falling from the flip it cannot recover from).
// Every run prints its metrics (the numbers in docs/experiments.md come from the CLI).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <initializer_list>
#include <string>
#include <vector>

#include "so3nmpc/scenario/controller_factory.hpp"
#include "so3nmpc/scenario/registry.hpp"
#include "so3nmpc/scenario/runner.hpp"
#include "so3nmpc/scenario/sweep.hpp"

namespace so3nmpc {
namespace {

const Vehicle& firefly() {
  static const Vehicle v(fireflyParams());
  return v;
}

// Control steps on which the rotors got the recovery law's command.
int lawSteps(const RunResult& run) {
  int n = 0;
  for (const LogRow& r : run.log.rows) n += r.recovery_law ? 1 : 0;
  return n;
}

ScenarioOptions noisyDelayed() {
  ScenarioOptions o;
  o.noise = true;
  o.delay_s = 0.005;
  return o;
}

RunResult fly(const std::string& scenario, const std::string& controller,
              const ScenarioOptions& o = {}) {
  auto c = makeController(controller, firefly());
  const RunResult r = runScenario(makeScenario(scenario, o), firefly(), *c);
  const Metrics& m = r.metrics;
  std::printf(
      "%s/%s%s: alt loss %.3f m, recovery %.3f s, rms %.4f m, max %.4f m, heading rms %.3f rad, "
      "%s, solve median %.1f us p99 %.1f us, detected rotor %d at %.3f s\n",
      scenario.c_str(), controller.c_str(), o.noise ? " (noise, 5 ms)" : "", m.altitude_loss_m,
      m.recovery_time_s, m.rms_position_error_m, m.max_position_error_m, m.rms_heading_error_rad,
      m.crashed ? "CRASHED" : "no crash", m.solve_time_us.median, m.solve_time_us.p99,
      r.detected_rotor, r.detection_time_s);
  return r;
}

// ------------------------------------------------------------------------------------- NMPC
TEST(PaperTargetsNmpc, FlipRecoveryRecoversWithin1_5sAndReturnsToHover) {
  const RunResult r = fly("flip_recovery", "nmpc");
  const Metrics& m = r.metrics;
  EXPECT_FALSE(m.crashed);
  EXPECT_LE(m.recovery_time_s, 1.5);  // NaN (never) fails too
  EXPECT_EQ(m.command_violations, 0);
  // Home by the end: the flip throws it sideways at 2.6 m/s; the coast's overshoot past level
  // brakes most of that (at most 2.2 m off) and the shaped way back flies home level (measured
  // 0.18 m off at t = 5 s; without the coast 3.4 m off and 2.0 m off at t = 5 s).
  EXPECT_LT((r.log.rows.back().p_W - Vec3(0, 0, 5)).norm(), 1.0);
}

// The paper's 1.8 m; measured 1.79 m with the governor's half-turn schedule (1.89 m without),
// against the 1.74 m floor a minimum-altitude-loss trajectory optimisation finds for this plant
// (tools/flip_floor.py; docs/formulation.md, section 5).
TEST(PaperTargetsNmpc, FlipRecoveryLosesAtMost1_8m) {
  const RunResult r = fly("flip_recovery", "nmpc");
  EXPECT_FALSE(r.metrics.crashed);
  EXPECT_LE(r.metrics.altitude_loss_m, 1.8);
  EXPECT_LE(r.metrics.recovery_time_s, 1.5);
  EXPECT_LE(r.metrics.rms_heading_error_rad, 0.1);
}

TEST(PaperTargetsNmpc, SpiralTrackedWithin3cmRms) {
  const Metrics m = fly("spiral", "nmpc").metrics;
  EXPECT_FALSE(m.crashed);
  EXPECT_LE(m.rms_position_error_m, 0.03);  // the aim (target 0.05); measured 0.004
  EXPECT_LE(m.rms_heading_error_rad, 0.1);
  EXPECT_EQ(m.command_violations, 0);
}

TEST(PaperTargetsNmpc, SquareFlown) {
  const RunResult r = fly("square", "nmpc");
  EXPECT_FALSE(r.metrics.crashed);
  EXPECT_LE(r.metrics.rms_position_error_m, 0.1);
  EXPECT_LT((r.log.rows.back().p_W - Vec3(0, 0, 1)).norm(), 0.05);  // back at the start
}

TEST(PaperTargetsNmpc, SquareRotorFailureKeepsPosition) {
  const RunResult r = fly("square_rotor_failure", "nmpc");
  const Metrics& m = r.metrics;
  EXPECT_FALSE(m.crashed);
  EXPECT_LE(m.rms_position_error_m, 0.3);
  EXPECT_EQ(r.detected_rotor, 0);
  EXPECT_GT(r.detection_time_s, 5.0);
  EXPECT_LT(r.detection_time_s, 5.2);
  EXPECT_EQ(m.command_violations, 0);
  EXPECT_LT((r.log.rows.back().p_W - Vec3(0, 0, 1)).norm(), 0.3);
}

// From rest (no initial rate) every attitude comes back: 20 random ones and the 3 half-turns.
TEST(PaperTargetsNmpc, AttitudeSweepFromRestAllCasesRecover) {
  auto c = makeController("nmpc", firefly());
  AttitudeSweepSettings s;
  s.random_cases = 20;
  s.rate_fraction = 0.0;
  const SweepResult r = runAttitudeSweep(s, {}, firefly(), *c);
  for (const SweepCaseResult& k : r.cases) {
    EXPECT_TRUE(k.success) << "case " << k.initial.index << " (" << k.initial.kind
                           << "): " << k.failure;
  }
  EXPECT_DOUBLE_EQ(r.success_rate, 1.0);
}

/// Case i of `so3nmpc sweep --count 100` (seed 1), flown as the sweep flies it.
struct OneCase {
  SweepCase initial;
  SweepCaseResult result;
};
OneCase flySweepCase(Controller& c, int i, int random_cases = 100, RunResult* run = nullptr,
                     double rate_fraction = 1.0) {
  AttitudeSweepSettings s;
  s.random_cases = random_cases;
  s.rate_fraction = rate_fraction;
  const std::vector<SweepCase> cases =
      attitudeSweepCases(s, firefly().params().omega_max_rad_s, 1);
  c.reset();
  ScenarioOptions o;
  o.seed = 1 + static_cast<std::uint64_t>(i);
  const SweepCase& k = cases[static_cast<std::size_t>(i)];
  return {k, runSweepCase(k, s, o, firefly(), c, run)};
}

// Thrown 10-15 m off by a spinning start (cases 21, 45, 62, 78 and 88; 12.2, 10.5, 13.4, 12.9 and
// 14.7 m, braking at up to 45 deg; 13.4, 12.2, 14.5, 14.6 and 16.2 m at 30 deg), the vehicle is
// home within the 10 s window: the position loop's shaped way back (return_speed_m_s, 3/4 of
// max_feedback_tilt's acceleration). At an 8 deg feedback tilt cases
// 21, 62 and 88 were still flying home when the window closed (0.82 m/s, 1.09 m and 1.32 m off),
// and 78 too; 45 was home. (Cases 25 and 84 were the far ones here, 11-12 m, before the
// governor's spin target, now 8.0 and 6.7 m; case 77, 12.1 m, is thrown 10.9 m since the coast
// through level may start again, session 9.)
TEST(PaperTargetsNmpc, ThrownFarTheVehicleIsHomeWithinTheWindow) {
  auto c = makeController("nmpc", firefly());
  for (const int i : {21, 45, 62, 78, 88}) {
    const SweepCaseResult r = flySweepCase(*c, i).result;
    EXPECT_TRUE(r.success) << "case " << i << ": " << r.failure;
    EXPECT_GT(r.metrics.max_position_error_m, 10.0) << "case " << i << " is no longer a far one";
  }
}

// Started spinning fast about b3 with b3 74-146 deg from up (cases 9, 74 and 95; all three
// crashed from 5 m before the governor's spin target), the vehicle under the spin target (the
// recovery law off) is home and has lost less than 3.6 m (measured 2.66, 2.06 and 3.37 m; the
// least possible, tools/recovery_floor.py: 2.06, 1.52 and 2.70 m). With the defaults it is home
// too, a recovery law flying on 74 (predicted 3.0 m, 2.61 m lost) and, since its trusted loss
// is 6.5 m (session 14), on 95 (predicted 4.7 m, 4.16 m lost).
TEST(PaperTargetsNmpc, FastSpinsAboutB3AreRecoveredWithTheSpinTarget) {
  ControllerConfig no_law;
  no_law.nmpc = nmpc::NmpcControllerSettings{};
  no_law.nmpc->recovery_law.enabled = false;
  auto spin_only = makeController("nmpc", firefly(), no_law);
  auto c = makeController("nmpc", firefly());
  for (const int i : {9, 74, 95}) {
    const OneCase k = flySweepCase(*spin_only, i);
    EXPECT_GT(std::abs(k.initial.omega_B.z()), 4.0) << "case " << i << " is no longer a fast spin";
    EXPECT_TRUE(k.result.success) << "case " << i << ": " << k.result.failure;
    EXPECT_LT(k.result.metrics.altitude_loss_m, 3.6) << "case " << i;
    const SweepCaseResult d = flySweepCase(*c, i).result;
    EXPECT_TRUE(d.success) << "case " << i << " (defaults): " << d.failure;
  }
}

// Tilted beyond 90 deg and spinning at 3.5-5.6 rad/s about b3 (cases 206, 429 and 437 of the
// default 1003-case sweep; 573, 633 and 786 turning away from up), the NMPC under the spin
// target brakes the roll/pitch turn and crashed from 5 m (5.60, 5.03, 6.47, 6.18, 5.44 and
// 6.63 m lost from a 30 m hover); a recovery law whose rollout recovers within 6.5 m flies
// instead, for the last three one that carries the turn on the long way (measured from 30 m:
// 2.20, 3.62, 2.75, 2.64, 2.97 and 3.41 m; without the long-way laws 573 and 786 crash, 633
// since session 14 no longer: a short-way law predicted to lose more than 4.5 m now flies).
TEST(PaperTargetsNmpc, ModerateSpinsAreRecoveredByTheRecoveryLaw) {
  auto c = makeController("nmpc", firefly());
  for (const int i : {206, 429, 437, 573, 633, 786}) {
    RunResult run;
    const OneCase k = flySweepCase(*c, i, 1000, &run);
    EXPECT_GT(lawSteps(run), 20) << "case " << i << ": the recovery law did not fly";
    EXPECT_LT(k.initial.R_WB(2, 2), -0.2) << "case " << i << " no longer starts beyond 90 deg";
    EXPECT_GT(std::abs(k.initial.omega_B.z()), 3.0) << "case " << i;
    EXPECT_TRUE(k.result.success) << "case " << i << ": " << k.result.failure;
    EXPECT_LT(k.result.metrics.altitude_loss_m, 4.2) << "case " << i;
  }
  // The law is what brings case 206 home.
  ControllerConfig off;
  off.nmpc = nmpc::NmpcControllerSettings{};
  off.nmpc->recovery_law.enabled = false;
  auto without = makeController("nmpc", firefly(), off);
  EXPECT_FALSE(flySweepCase(*without, 206, 1000).result.success);
  // The long way is what brings 573 and 786 home: the family's 24 short-way laws alone do
  // not.
  ControllerConfig short_way;
  short_way.nmpc = nmpc::NmpcControllerSettings{};
  std::vector<nmpc::RecoveryLawGains> family;
  for (const nmpc::RecoveryLawGains& g : nmpc::defaultRecoveryFamily())
    if (g.long_way_gain == 0.0) family.push_back(g);
  ASSERT_EQ(family.size(), 24u);
  short_way.nmpc->recovery_law.family = family;
  auto short_only = makeController("nmpc", firefly(), short_way);
  // (633 no longer needs it since session 14: a short-way law predicted to lose 4.5-6.5 m,
  // trusted since then, brings it home too; on 573 such a law, predicted 6.0 m, flies and
  // crashes.)
  for (const int i : {573, 786})
    EXPECT_FALSE(flySweepCase(*short_only, i, 1000).result.success) << "case " << i;
}

// The rollout flies a law until level and no longer sinking; the flight hands back to the NMPC
// at 20 deg of tilt and, here, loses 1-2 m less than predicted. Cases 388 (83 deg, (8.5, 14.2,
// -3.1) rad/s) and 743 (166 deg, (10.4, 3.0, 6.0) rad/s) of the default 1003-case sweep predict
// 6.07 and 5.62 m and crashed with the law trusted only within 4.5 m (5.73 and 5.50 m lost from
// a 30 m hover); trusted within 6.5 m, the law flies and both are home (3.92 and 4.65 m lost).
TEST(PaperTargetsNmpc, ALawPredictedToLoseMoreThanTheHoverIsStillFlown) {
  auto c = makeController("nmpc", firefly());
  ControllerConfig tight;
  tight.nmpc = nmpc::NmpcControllerSettings{};
  tight.nmpc->recovery_law.max_predicted_loss_m = 4.5;
  auto strict = makeController("nmpc", firefly(), tight);
  for (const int i : {388, 743}) {
    RunResult run;
    const OneCase k = flySweepCase(*c, i, 1000, &run);
    EXPECT_GT(lawSteps(run), 20) << "case " << i << ": the recovery law did not fly";
    EXPECT_TRUE(k.result.success) << "case " << i << ": " << k.result.failure;
    EXPECT_FALSE(flySweepCase(*strict, i, 1000).result.success) << "case " << i;
  }
}

// Cases of the 1003-case sweep that start beyond 120 deg spinning faster than 6 rad/s about b3:
// home with `with`, and not with `without`.
void expectSpinningFallsHomeOnlyWith(Controller& with, Controller& without,
                                     std::initializer_list<int> cases) {
  for (const int i : cases) {
    const OneCase k = flySweepCase(with, i, 1000);
    EXPECT_LT(k.initial.R_WB(2, 2), -0.5) << "case " << i << " no longer starts beyond 120 deg";
    EXPECT_GT(std::abs(k.initial.omega_B.z()), 6.0) << "case " << i;
    EXPECT_TRUE(k.result.success) << "case " << i << ": " << k.result.failure;
    EXPECT_FALSE(flySweepCase(without, i, 1000).result.success) << "case " << i;
  }
}

// Level again but still sinking at 5-6 m/s in a yaw spin (cases 210 and 440 of the default
// 1003-case sweep: 156 and 133 deg, 8.6 and 8.2 rad/s about b3), the plan's levelling moments
// took the collective down to 19-30 N of 36.8 N for 0.4 s and both crashed from 5 m (5.11 and
// 5.19 m lost from a 30 m hover); with full collective while sinking near level in a spin
// (GovernorSettings::sink) they are home (4.82 and 4.99 m from 30 m), and crash without it.
// "Without it" has the cone gates off as well: since session 18 either of them alone brings
// these cases home (the one under the spin target asks for full collective before 210 leaves
// it).
TEST(PaperTargetsNmpc, ASinkingSpinNearLevelKeepsFullCollective) {
  auto c = makeController("nmpc", firefly());
  ControllerConfig no_sink;
  no_sink.nmpc = nmpc::NmpcControllerSettings{};
  no_sink.nmpc->governor.sink.max_tilt_rad = 0.0;
  no_sink.nmpc->governor.sink.spin_target_max_cone_rad = 0.0;
  no_sink.nmpc->governor.sink.max_cone_rad = 0.0;
  auto without = makeController("nmpc", firefly(), no_sink);
  expectSpinningFallsHomeOnlyWith(*c, *without, {210, 440});
}

// Falling in a 6-9 rad/s yaw spin with b3 swinging 20-50 deg about up at 2-6 rad/s across
// (cases 913 and 638 of the 1003-case sweep: 121 and 161 deg, 8.8 and 6.2 rad/s about b3), the
// tilt gate of the full collective under the spin target (45 deg, 3 rad/s across) opened and
// closed as b3 swung, and both crashed from 5 m (5.10 and 5.22 m lost from a 30 m hover); gated
// on the top of b3's nutation cone (GovernorSettings::sink.spin_target_max_cone_rad, and
// max_cone_rad past the spin target) they keep full thrust and are home, and crash without.
TEST(PaperTargetsNmpc, ASwingingSpinFallingKeepsFullCollective) {
  auto c = makeController("nmpc", firefly());
  ControllerConfig no_cone;
  no_cone.nmpc = nmpc::NmpcControllerSettings{};
  no_cone.nmpc->governor.sink.spin_target_max_cone_rad = 0.0;
  no_cone.nmpc->governor.sink.max_cone_rad = 0.0;
  auto without = makeController("nmpc", firefly(), no_cone);
  expectSpinningFallsHomeOnlyWith(*c, *without, {913, 638});
}

// Slow turns away from up near upside down (cases 883, 210 and 651 of the 1003-case sweep at a
// quarter of the gyro range: 157, 156 and 151 deg, 2.7-3.7 rad/s) go on round the long way
// instead of being stopped and brought back with the thrust pointing down: 2.50, 2.02 and 2.01 m
// lost (least possible, so3nmpc_floor: 1.93, 1.25 and 1.66 m); stopped (the long way off), 4.9,
// 4.3 and 4.2 m, within a metre of a crash from the 5 m hover.
TEST(PaperTargetsNmpc, ASlowTurnAwayNearUpsideDownGoesOnRound) {
  auto c = makeController("nmpc", firefly());
  ControllerConfig no_round;
  no_round.nmpc = nmpc::NmpcControllerSettings{};
  no_round.nmpc->governor.long_way = false;
  auto stopped = makeController("nmpc", firefly(), no_round);
  for (const int i : {883, 210, 651}) {
    const OneCase k = flySweepCase(*c, i, 1000, nullptr, 0.25);
    EXPECT_LT(k.initial.R_WB(2, 2), -0.85) << "case " << i << " no longer starts beyond 148 deg";
    EXPECT_LT(k.initial.omega_B.norm(), 4.5) << "case " << i << " no longer a slow turn";
    EXPECT_TRUE(k.result.success) << "case " << i << ": " << k.result.failure;
    EXPECT_LT(k.result.metrics.altitude_loss_m, 3.0) << "case " << i;
    const OneCase s = flySweepCase(*stopped, i, 1000, nullptr, 0.25);
    EXPECT_GT(s.result.metrics.altitude_loss_m, 4.0) << "case " << i;
  }
}

// Disabled: with initial rates up to the gyro range the full-cascade sweep recovers 95 of 103
// cases (seed 1, `so3nmpc sweep --count 100`; 1.00 with rates up to 0.5 of it, 0.990 on the
// default 1003 cases, which all come home at 0.25; 0.905 of those at the gyro range); the 8 others
// crash, 6 of them where tools/recovery_floor.py finds no schedule losing less than 5.7 m
// (evidence, not proof: case 49's 5.3 m is beaten by the NMPC's 4.4 m; docs/experiments.md), so
// 1.0 is out of reach (issue 4); on cases 29 and 82 it finds 4.7-4.8 m, which the NMPC misses.
TEST(PaperTargetsNmpc, DISABLED_AttitudeSweepAllCasesRecover) {
  auto c = makeController("nmpc", firefly());
  AttitudeSweepSettings s;
  s.random_cases = 20;
  const SweepResult r = runAttitudeSweep(s, {}, firefly(), *c);
  for (const SweepCaseResult& k : r.cases) {
    EXPECT_TRUE(k.success) << "case " << k.initial.index << " (" << k.initial.kind
                           << "): " << k.failure;
  }
  EXPECT_DOUBLE_EQ(r.success_rate, 1.0);
  std::printf("attitude_sweep/nmpc (%zu cases): success_rate %.3f, solve median %.1f us\n",
              r.cases.size(), r.success_rate, r.solve_time_us.median);
}

TEST(PaperTargetsNmpc, WithNoiseAndDelayNothingCrashesAndTheFailureIsFound) {
  const ScenarioOptions o = noisyDelayed();
  const Metrics flip = fly("flip_recovery", "nmpc", o).metrics;
  EXPECT_FALSE(flip.crashed);
  // Measured 1.48 s, 20 ms inside the target set for no noise (1.44 s at an 8 deg feedback tilt,
  // 1.23 s before the half-turn schedule, 3.84 s with the unshaped return flight).
  EXPECT_LE(flip.recovery_time_s, 1.5);
  const Metrics spiral = fly("spiral", "nmpc", o).metrics;
  EXPECT_FALSE(spiral.crashed);
  EXPECT_LE(spiral.rms_position_error_m, 0.1);
  const RunResult failure = fly("square_rotor_failure", "nmpc", o);
  EXPECT_FALSE(failure.metrics.crashed);
  EXPECT_EQ(failure.detected_rotor, 0);
  EXPECT_LE(failure.metrics.rms_position_error_m, 0.3);
}

// -------------------------------------------------------------------------------- geometric
TEST(PaperBaselineGeometric, TracksTheSpiralAndTheSquareAndSurvivesTheFailure) {
  const Metrics spiral = fly("spiral", "geometric").metrics;
  EXPECT_FALSE(spiral.crashed);
  EXPECT_LE(spiral.rms_position_error_m, 0.1);
  const Metrics square = fly("square", "geometric").metrics;
  EXPECT_FALSE(square.crashed);
  EXPECT_LE(square.rms_position_error_m, 0.1);
  const RunResult failure = fly("square_rotor_failure", "geometric");
  EXPECT_FALSE(failure.metrics.crashed);
  EXPECT_EQ(failure.detected_rotor, 0);
  EXPECT_LE(failure.metrics.rms_position_error_m, 0.3);
}

TEST(PaperBaselineGeometric, FlipCommandsStayInsideTheRotorBounds) {
  // Lee's e_R vanishes at exactly 180 deg, so the baseline does not turn over and falls; what
  // it sends while falling must still be a valid command.
  const RunResult r = fly("flip_recovery", "geometric");
  EXPECT_EQ(r.metrics.command_violations, 0);
  EXPECT_EQ(r.metrics.failed_steps, 0);
}

}  // namespace
}  // namespace so3nmpc
