// configs/controllers/nmpc.yaml and its reader: the shipped file is exactly the defaults, every
// key reaches its setting (angles converted from degrees), and bad input is reported with the
// field, the value and the line.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "so3nmpc/io/nmpc_config.hpp"

using namespace so3nmpc;
using nmpc::NmpcControllerSettings;

namespace {

void expectSame(const NmpcControllerSettings& a, const NmpcControllerSettings& b) {
  const auto near = [](double x, double y) { return std::abs(x - y) <= 1e-12 * (1 + std::abs(y)); };
  const auto near3 = [&](const Vec3& x, const Vec3& y) {
    return near(x.x(), y.x()) && near(x.y(), y.y()) && near(x.z(), y.z());
  };
  const ocp::OcpSettings &o = a.ocp, &p = b.ocp;
  EXPECT_EQ(o.num_intervals, p.num_intervals);
  EXPECT_TRUE(near(o.horizon_s, p.horizon_s));
  EXPECT_TRUE(near3(o.weights.Q_R, p.weights.Q_R));
  EXPECT_TRUE(near3(o.weights.Q_omega, p.weights.Q_omega));
  EXPECT_TRUE(near(o.weights.Q_T, p.weights.Q_T));
  EXPECT_TRUE(near(o.weights.R_U, p.weights.R_U));
  EXPECT_TRUE(near3(o.weights.Q_R_terminal, p.weights.Q_R_terminal));
  EXPECT_TRUE(near3(o.weights.Q_omega_terminal, p.weights.Q_omega_terminal));
  EXPECT_TRUE(near3(o.omega_max_rad_s, p.omega_max_rad_s));
  EXPECT_EQ(o.rate_constraints, p.rate_constraints);
  EXPECT_TRUE(near(o.rate_penalty.l1, p.rate_penalty.l1) &&
              near(o.rate_penalty.l2, p.rate_penalty.l2));
  EXPECT_EQ(o.terminal_cone, p.terminal_cone);
  EXPECT_TRUE(near(o.cone_angle_rad, p.cone_angle_rad));
  EXPECT_TRUE(near(o.cone_penalty.l1, p.cone_penalty.l1) &&
              near(o.cone_penalty.l2, p.cone_penalty.l2));
  EXPECT_EQ(o.integrator.type, p.integrator.type);
  EXPECT_EQ(o.integrator.exp, p.integrator.exp);
  EXPECT_EQ(o.integrator.substeps, p.integrator.substeps);
  EXPECT_EQ(o.state_space, p.state_space);
  const nmpc::RtiSettings &r = a.rti, &q = b.rti;
  EXPECT_EQ(r.iterations_per_step, q.iterations_per_step);
  EXPECT_EQ(r.run_to_convergence, q.run_to_convergence);
  EXPECT_EQ(r.max_iterations, q.max_iterations);
  EXPECT_TRUE(near(r.step_tolerance, q.step_tolerance));
  EXPECT_EQ(r.qp_solver, q.qp_solver);
  EXPECT_TRUE(near(r.feedback_budget_s, q.feedback_budget_s));
  EXPECT_TRUE(near(r.orthonormality_tolerance, q.orthonormality_tolerance));
  EXPECT_TRUE(near(r.projection_tolerance, q.projection_tolerance));
  EXPECT_TRUE(near(r.rate_sanity_factor, q.rate_sanity_factor));
  EXPECT_TRUE(near(r.relaxed_tolerance, q.relaxed_tolerance));
  EXPECT_TRUE(near(r.clip_tolerance, q.clip_tolerance));
  const nmpc::GovernorSettings &g = a.governor, &h = b.governor;
  EXPECT_EQ(g.enabled, h.enabled);
  EXPECT_TRUE(near(g.engage_angle_rad, h.engage_angle_rad));
  EXPECT_TRUE(near(g.release_angle_rad, h.release_angle_rad));
  EXPECT_TRUE(near(g.tilt_acceleration_fraction, h.tilt_acceleration_fraction));
  EXPECT_TRUE(near(g.tilt_deceleration_fraction, h.tilt_deceleration_fraction));
  EXPECT_TRUE(near(g.yaw_acceleration_fraction, h.yaw_acceleration_fraction));
  EXPECT_TRUE(near(g.yaw_deceleration_fraction, h.yaw_deceleration_fraction));
  EXPECT_TRUE(near(g.heading_after_tilt_rad, h.heading_after_tilt_rad));
  EXPECT_TRUE(near(g.rate_fraction, h.rate_fraction));
  EXPECT_TRUE(near(g.sticky_band_rad, h.sticky_band_rad));
  EXPECT_TRUE(near(g.turning_thrust_fraction, h.turning_thrust_fraction));
  EXPECT_TRUE(near(g.cone_margin, h.cone_margin));
  EXPECT_TRUE(near(g.overshoot_cross_braking_fraction, h.overshoot_cross_braking_fraction));
  EXPECT_EQ(g.long_way, h.long_way);
  EXPECT_TRUE(near(g.coast_repeat_rate_rad_s, h.coast_repeat_rate_rad_s));
  EXPECT_TRUE(near(g.release_rate_rad_s, h.release_rate_rad_s));
  EXPECT_TRUE(near(g.braking_lead_s, h.braking_lead_s));
  EXPECT_TRUE(near(g.inverted_thrust_fraction, h.inverted_thrust_fraction));
  EXPECT_EQ(g.yaw_free_while_tilting, h.yaw_free_while_tilting);
  EXPECT_EQ(g.altitude_saving_collective, h.altitude_saving_collective);
  EXPECT_TRUE(near(g.saving_acceleration_fraction, h.saving_acceleration_fraction));
  EXPECT_TRUE(near(g.saving_deceleration_fraction, h.saving_deceleration_fraction));
  EXPECT_TRUE(near(g.saving_reversal_fraction, h.saving_reversal_fraction));
  EXPECT_TRUE(near(g.saving_boost_fraction, h.saving_boost_fraction));
  EXPECT_TRUE(near(g.saving_boost_band_rad, h.saving_boost_band_rad));
  EXPECT_TRUE(near(g.coast_start_angle_rad, h.coast_start_angle_rad));
  EXPECT_TRUE(near(g.coast_end_angle_rad, h.coast_end_angle_rad));
  EXPECT_TRUE(near(g.coast_rate_rad_s, h.coast_rate_rad_s));
  EXPECT_TRUE(near(g.coast_thrust_fraction, h.coast_thrust_fraction));
  EXPECT_TRUE(near(g.input_weight_factor, h.input_weight_factor));
  const nmpc::HalfTurnSchedule &x = g.half_turn, &y = h.half_turn;
  EXPECT_EQ(x.enabled, y.enabled);
  EXPECT_TRUE(near(x.tilt_band_rad, y.tilt_band_rad));
  EXPECT_TRUE(near(x.max_rate_rad_s, y.max_rate_rad_s));
  EXPECT_TRUE(near(x.axis_band_rad, y.axis_band_rad));
  EXPECT_TRUE(near(x.acceleration_fraction, y.acceleration_fraction));
  EXPECT_TRUE(near(x.deceleration_fraction, y.deceleration_fraction));
  EXPECT_TRUE(near(x.boost_fraction, y.boost_fraction));
  EXPECT_TRUE(near(x.boost_band_rad, y.boost_band_rad));
  EXPECT_TRUE(near(x.braking_lead_s, y.braking_lead_s));
  EXPECT_TRUE(near(x.collective_lead_s, y.collective_lead_s));
  EXPECT_TRUE(near(x.input_weight_factor, y.input_weight_factor));
  const nmpc::SpinTarget &u = g.spin, &v = h.spin;
  EXPECT_EQ(u.enabled, v.enabled);
  EXPECT_TRUE(near(u.min_rate_rad_s, v.min_rate_rad_s));
  EXPECT_TRUE(near(u.exit_angle_rad, v.exit_angle_rad));
  EXPECT_TRUE(near(u.step_rad, v.step_rad));
  const nmpc::SinkCollective &sa = g.sink, &sb = h.sink;
  EXPECT_TRUE(near(sa.max_tilt_rad, sb.max_tilt_rad));
  EXPECT_TRUE(near(sa.min_spin_rad_s, sb.min_spin_rad_s));
  EXPECT_TRUE(near(sa.max_cross_rate_rad_s, sb.max_cross_rate_rad_s));
  EXPECT_TRUE(near(sa.spin_target_max_tilt_rad, sb.spin_target_max_tilt_rad));
  EXPECT_TRUE(near(sa.spin_target_max_cone_rad, sb.spin_target_max_cone_rad));
  EXPECT_TRUE(near(sa.cone_max_spin_rad_s, sb.cone_max_spin_rad_s));
  EXPECT_TRUE(near(sa.max_cone_rad, sb.max_cone_rad));
  const nmpc::RecoveryLawSettings &rl = a.recovery_law, &rm = b.recovery_law;
  EXPECT_EQ(rl.enabled, rm.enabled);
  EXPECT_TRUE(near(rl.max_predicted_loss_m, rm.max_predicted_loss_m));
  EXPECT_TRUE(near(rl.max_spin_rad_s, rm.max_spin_rad_s));
  EXPECT_TRUE(near(rl.min_tilt_rad, rm.min_tilt_rad));
  EXPECT_TRUE(near(rl.exit_tilt_rad, rm.exit_tilt_rad));
  EXPECT_TRUE(near(rl.rollout_s, rm.rollout_s));
  EXPECT_TRUE(near(rl.rollout_step_s, rm.rollout_step_s));
  EXPECT_EQ(rl.laws_per_step, rm.laws_per_step);
  EXPECT_TRUE(near(a.control_period_s, b.control_period_s));
  EXPECT_TRUE(near(a.replan_angle_rad, b.replan_angle_rad));
}

std::string errorOf(const std::string& yaml) {
  try {
    parseNmpcConfig(yaml, "test.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(NmpcConfig, ShippedFileIsTheDefaults) {
  const NmpcControllerSettings s =
      loadNmpcConfig(std::string(SO3NMPC_CONFIG_DIR) + "/controllers/nmpc.yaml");
  expectSame(s, NmpcControllerSettings{});
  expectSame(parseNmpcConfig("", "empty"), NmpcControllerSettings{});
}

TEST(NmpcConfig, EveryKeyReachesItsSetting) {
  const NmpcControllerSettings s = parseNmpcConfig(R"(
ocp:
  num_intervals: 20
  horizon_s: 0.1
  weights: {Q_R: [1, 2, 3], Q_T: 5, R_U: 0.5}
  omega_max_deg_s: [500, 500, 200]
  cone_angle_deg: 45
  cone_penalty: {l1: 7}
  integrator: {type: rk4, exp: truncated_series, substeps: 2}
  state_space: tangent
rti: {qp_solver: riccati, run_to_convergence: true, feedback_budget_s: 0.002}
governor: {enabled: false, engage_angle_deg: 40, release_angle_deg: 5, release_rate_rad_s: 2,
           braking_lead_s: 0.01, inverted_thrust_fraction: 0.5, yaw_free_while_tilting: false,
           coast_start_angle_deg: 12, coast_end_angle_deg: 40, coast_rate_rad_s: 5,
           coast_repeat_rate_rad_s: 0.75,
           coast_thrust_fraction: 0.8, input_weight_factor: 4,
           overshoot_cross_braking_fraction: 0.25, long_way: false,
           half_turn: {enabled: false, tilt_band_deg: 20, max_rate_rad_s: 1, axis_band_deg: 5,
                       acceleration_fraction: 0.7,
                       deceleration_fraction: 0.6, boost_fraction: 1.1, boost_band_deg: 9,
                       braking_lead_s: 0.02, collective_lead_s: 0.03, input_weight_factor: 6},
           spin: {enabled: false, min_rate_rad_s: 5, exit_angle_deg: 25, step_deg: 45},
           sink: {max_tilt_deg: 20, min_spin_rad_s: 1.5, max_cross_rate_rad_s: 4,
                  spin_target_max_tilt_deg: 40, spin_target_max_cone_deg: 50,
                  cone_max_spin_rad_s: 9, max_cone_deg: 48}}
recovery_law: {enabled: false, max_predicted_loss_m: 3, max_spin_rad_s: 8, min_tilt_deg: 100,
               exit_tilt_deg: 30,
               rollout_s: 1.5,
               rollout_step_s: 0.01, laws_per_step: 3}
control_period_s: 0.01
replan_angle_deg: 45
)",
                                                   "inline");
  EXPECT_EQ(s.ocp.num_intervals, 20);
  EXPECT_EQ(s.ocp.weights.Q_R, Vec3(1, 2, 3));
  EXPECT_EQ(s.ocp.weights.Q_omega, ocp::OcpWeights{}.Q_omega);  // untouched default
  EXPECT_NEAR(s.ocp.omega_max_rad_s.z(), 200 * M_PI / 180, 1e-12);
  EXPECT_NEAR(s.ocp.cone_angle_rad, M_PI / 4, 1e-12);
  EXPECT_EQ(s.ocp.cone_penalty.l1, 7.0);
  EXPECT_EQ(s.ocp.integrator.type, IntegratorType::kRk4);
  EXPECT_EQ(s.ocp.integrator.exp, ExpMethod::kTruncatedSeries);
  EXPECT_EQ(s.ocp.state_space, ocp::StateSpaceKind::kTangent);
  EXPECT_EQ(s.rti.qp_solver, "riccati");
  EXPECT_TRUE(s.rti.run_to_convergence);
  EXPECT_FALSE(s.governor.enabled);
  EXPECT_NEAR(s.governor.release_angle_rad, 5 * M_PI / 180, 1e-12);
  EXPECT_EQ(s.governor.release_rate_rad_s, 2.0);
  EXPECT_EQ(s.governor.braking_lead_s, 0.01);
  EXPECT_EQ(s.governor.inverted_thrust_fraction, 0.5);
  EXPECT_EQ(s.governor.overshoot_cross_braking_fraction, 0.25);
  EXPECT_FALSE(s.governor.long_way);
  EXPECT_FALSE(s.governor.yaw_free_while_tilting);
  EXPECT_NEAR(s.governor.coast_start_angle_rad, 12 * M_PI / 180, 1e-12);
  EXPECT_NEAR(s.governor.coast_end_angle_rad, 40 * M_PI / 180, 1e-12);
  EXPECT_EQ(s.governor.coast_rate_rad_s, 5.0);
  EXPECT_EQ(s.governor.coast_repeat_rate_rad_s, 0.75);
  EXPECT_EQ(s.governor.coast_thrust_fraction, 0.8);
  EXPECT_EQ(s.governor.input_weight_factor, 4.0);
  const nmpc::HalfTurnSchedule& h = s.governor.half_turn;
  EXPECT_FALSE(h.enabled);
  EXPECT_NEAR(h.tilt_band_rad, 20 * M_PI / 180, 1e-12);
  EXPECT_EQ(h.max_rate_rad_s, 1.0);
  EXPECT_NEAR(h.axis_band_rad, 5 * M_PI / 180, 1e-12);
  EXPECT_EQ(h.acceleration_fraction, 0.7);
  EXPECT_EQ(h.deceleration_fraction, 0.6);
  EXPECT_EQ(h.boost_fraction, 1.1);
  EXPECT_NEAR(h.boost_band_rad, 9 * M_PI / 180, 1e-12);
  EXPECT_EQ(h.braking_lead_s, 0.02);
  EXPECT_EQ(h.collective_lead_s, 0.03);
  EXPECT_EQ(h.input_weight_factor, 6.0);
  const nmpc::SpinTarget& sp = s.governor.spin;
  EXPECT_FALSE(sp.enabled);
  EXPECT_EQ(sp.min_rate_rad_s, 5.0);
  EXPECT_NEAR(sp.exit_angle_rad, 25 * M_PI / 180, 1e-12);
  EXPECT_NEAR(sp.step_rad, 45 * M_PI / 180, 1e-12);
  const nmpc::SinkCollective& sk = s.governor.sink;
  EXPECT_NEAR(sk.max_tilt_rad, 20 * M_PI / 180, 1e-12);
  EXPECT_EQ(sk.min_spin_rad_s, 1.5);
  EXPECT_EQ(sk.max_cross_rate_rad_s, 4.0);
  EXPECT_NEAR(sk.spin_target_max_tilt_rad, 40.0 * M_PI / 180.0, 1e-12);
  EXPECT_NEAR(sk.spin_target_max_cone_rad, 50.0 * M_PI / 180.0, 1e-12);
  EXPECT_EQ(sk.cone_max_spin_rad_s, 9.0);
  EXPECT_NEAR(sk.max_cone_rad, 48.0 * M_PI / 180.0, 1e-12);
  EXPECT_FALSE(s.recovery_law.enabled);
  EXPECT_EQ(s.recovery_law.max_predicted_loss_m, 3.0);
  EXPECT_EQ(s.recovery_law.max_spin_rad_s, 8.0);
  EXPECT_NEAR(s.recovery_law.min_tilt_rad, 100 * M_PI / 180, 1e-12);
  EXPECT_NEAR(s.recovery_law.exit_tilt_rad, 30 * M_PI / 180, 1e-12);
  EXPECT_EQ(s.recovery_law.rollout_s, 1.5);
  EXPECT_EQ(s.recovery_law.rollout_step_s, 0.01);
  EXPECT_EQ(s.recovery_law.laws_per_step, 3);
  EXPECT_EQ(s.control_period_s, 0.01);
  EXPECT_NEAR(s.replan_angle_rad, M_PI / 4, 1e-12);
}

TEST(NmpcConfig, BadInputNamesFieldValueAndLine) {
  std::string e = errorOf("ocp:\n  weights:\n    Q_RR: [1, 2, 3]\n");
  EXPECT_NE(e.find("test.yaml:3: ocp.weights.Q_RR: unknown key"), std::string::npos) << e;
  e = errorOf("ocp:\n  num_intervals: ten\n");
  EXPECT_NE(e.find("ocp.num_intervals: expected a number, got 'ten'"), std::string::npos) << e;
  e = errorOf("ocp:\n  num_intervals: 2.5\n");
  EXPECT_NE(e.find("expected a whole number"), std::string::npos) << e;
  e = errorOf("ocp:\n  horizon_s: \"0.05\"\n");
  EXPECT_NE(e.find("the string '0.05'"), std::string::npos) << e;
  e = errorOf("ocp:\n  weights: {Q_R: [1, 2]}\n");
  EXPECT_NE(e.find("ocp.weights.Q_R: expected a list of three numbers"), std::string::npos) << e;
  e = errorOf("rti:\n  qp_solver: simplex\n");
  EXPECT_NE(e.find("rti.qp_solver: expected condensing or riccati, got 'simplex'"),
            std::string::npos)
      << e;
  e = errorOf("governor:\n  enabled: yes\n");
  EXPECT_NE(e.find("governor.enabled: expected true or false"), std::string::npos) << e;
  e = errorOf("governor:\n  long_way: 1\n");
  EXPECT_NE(e.find("governor.long_way: expected true or false"), std::string::npos) << e;
  // Range checks come from validate(), located in the file.
  e = errorOf("ocp:\n  weights:\n    R_U: 0\n");
  EXPECT_NE(e.find("test.yaml:3: ocp.weights.R_U: must be > 0"), std::string::npos) << e;
  e = errorOf("governor:\n  braking_lead_s: -1\n");
  EXPECT_NE(e.find("test.yaml:2: governor.braking_lead_s: must be >= 0"), std::string::npos) << e;
  e = errorOf("governor:\n  release_angle_deg: 50\n");
  EXPECT_NE(e.find("governor.release_angle_deg"), std::string::npos) << e;
  e = errorOf("governor:\n  half_turn:\n    tilt_band_deg: 100\n");
  EXPECT_NE(e.find("test.yaml:3: governor.half_turn.tilt_band_deg: must be in [0, pi/2)"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("the file says 100"), std::string::npos) << e;
  e = errorOf("governor:\n  half_turn: {boost_fraction: 0}\n");
  EXPECT_NE(e.find("governor.half_turn.boost_fraction"), std::string::npos) << e;
  e = errorOf("governor:\n  half_turn: {typo: 1}\n");
  EXPECT_NE(e.find("typo"), std::string::npos) << e;
  // Past 90 deg the target's e_R would pull the wrong way; the file's degrees are named.
  e = errorOf("governor:\n  spin:\n    step_deg: 100\n");
  EXPECT_NE(e.find("test.yaml:3: governor.spin.step_deg: must be in (0, pi/2)"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("the file says 100"), std::string::npos) << e;
  e = errorOf("governor:\n  spin: {min_rate_rad_s: 0}\n");
  EXPECT_NE(e.find("governor.spin.min_rate_rad_s: must be positive"), std::string::npos) << e;
  e = errorOf("governor:\n  spin: {exit_angle_deg: -1}\n");
  EXPECT_NE(e.find("governor.spin.exit_angle_deg"), std::string::npos) << e;
  e = errorOf("governor:\n  sink:\n    max_tilt_deg: 90\n");
  EXPECT_NE(e.find("test.yaml:3: governor.sink.max_tilt_deg: must be in [0, pi/2)"),
            std::string::npos)
      << e;
  e = errorOf("governor:\n  sink: {min_spin_rad_s: -1}\n");
  EXPECT_NE(e.find("governor.sink.min_spin_rad_s: must be >= 0"), std::string::npos) << e;
  e = errorOf("governor:\n  sink: {max_cross_rate_rad_s: .nan}\n");
  EXPECT_NE(e.find("max_cross_rate_rad_s"), std::string::npos) << e;
  e = errorOf("governor:\n  sink:\n    spin_target_max_tilt_deg: -5\n");
  EXPECT_NE(e.find("test.yaml:3: governor.sink.spin_target_max_tilt_deg: must be in [0, pi/2)"),
            std::string::npos) << e;
  e = errorOf("governor:\n  sink:\n    spin_target_max_cone_deg: 95\n");
  EXPECT_NE(e.find("test.yaml:3: governor.sink.spin_target_max_cone_deg: must be in [0, pi/2)"),
            std::string::npos) << e;
  EXPECT_TRUE(std::isinf(parseNmpcConfig("governor:\n  sink: {cone_max_spin_rad_s: .inf}\n",
                                         "inline")
                             .governor.sink.cone_max_spin_rad_s));
  e = errorOf("governor:\n  sink: {max_cone_deg: -1}\n");
  EXPECT_NE(e.find("governor.sink.max_cone_deg: must be in [0, pi/2)"), std::string::npos) << e;
  e = errorOf("governor:\n  sink: {cone_max_spin_rad_s: -2}\n");
  EXPECT_NE(e.find("governor.sink.cone_max_spin_rad_s: must be >= 0"), std::string::npos) << e;
  e = errorOf("governor:\n  sink: {max_tilt: 10}\n");
  EXPECT_NE(e.find("max_tilt"), std::string::npos) << e;
  e = errorOf("recovery_law:\n  exit_tilt_deg: 95\n");
  EXPECT_NE(e.find("test.yaml:2: recovery_law.exit_tilt_deg: must be in (0, pi/2)"),
            std::string::npos) << e;
  e = errorOf("recovery_law: {max_predicted_loss_m: -2}\n");
  EXPECT_NE(e.find("recovery_law.max_predicted_loss_m: must be >= 0, got -2"), std::string::npos)
      << e;
  e = errorOf("recovery_law:\n  min_tilt_deg: 10\n");
  EXPECT_NE(e.find("test.yaml:2: recovery_law.min_tilt_deg: must be above exit_tilt_rad"),
            std::string::npos) << e;
  e = errorOf("recovery_law: {rollout: 2}\n");
  EXPECT_NE(e.find("recovery_law.rollout: unknown key"), std::string::npos) << e;
  e = errorOf("governor:\n  spin: [1, 2]\n");
  EXPECT_NE(e.find("expected a map of keys"), std::string::npos) << e;
  e = errorOf("governor:\n  saving_boost_band_deg: 200\n");
  EXPECT_NE(e.find("test.yaml:2: governor.saving_boost_band_deg"), std::string::npos) << e;
  e = errorOf("governor:\n  saving_reversal_fraction: 0\n");
  EXPECT_NE(e.find("test.yaml:2: governor.saving_reversal_fraction: must be in (0, 2]"),
            std::string::npos)
      << e;
  e = errorOf("governor:\n  coast_start_angle_deg: 20\n  coast_end_angle_deg: 10\n");
  EXPECT_NE(e.find("governor.coast_end_angle_deg"), std::string::npos) << e;
  e = errorOf("replan_angle_deg: -5\n");
  EXPECT_NE(e.find("test.yaml:1: replan_angle_deg: must be >= 0"), std::string::npos) << e;
  e = errorOf("ocp:\n  integrator: {substeps: 0}\n");
  EXPECT_NE(e.find("ocp.integrator"), std::string::npos) << e;
  EXPECT_NE(e.find("substeps"), std::string::npos) << e;
  e = errorOf("ocp: [1, 2\n");
  EXPECT_NE(e.find("not valid YAML"), std::string::npos) << e;
  EXPECT_THROW(loadNmpcConfig("/nonexistent/nmpc.yaml"), ConfigError);
}

}  // namespace
