#include "so3nmpc/io/nmpc_config.hpp"

#include <yaml-cpp/yaml.h>

#include <string>

#include "yaml_reader.hpp"

namespace so3nmpc {
namespace {

using detail::ifPresent;
using detail::kDeg;
using detail::Reader;

void readPenalty(const Reader& rd, const YAML::Node& n, const std::string& path,
                 ocp::SoftPenalty* p) {
  rd.checkMap(n, path, {"l1", "l2"});
  ifPresent(n, path, "l1", [&](auto& v, auto& f) { p->l1 = rd.number(v, f); });
  ifPresent(n, path, "l2", [&](auto& v, auto& f) { p->l2 = rd.number(v, f); });
}

void readOcp(const Reader& rd, const YAML::Node& n, ocp::OcpSettings* s) {
  const std::string path = "ocp";
  rd.checkMap(n, path,
              {"num_intervals", "horizon_s", "weights", "omega_max_deg_s", "rate_constraints",
               "rate_penalty", "terminal_cone", "cone_angle_deg", "cone_penalty", "integrator",
               "state_space"});
  ifPresent(n, path, "num_intervals",
            [&](auto& v, auto& f) { s->num_intervals = rd.integer(v, f); });
  ifPresent(n, path, "horizon_s", [&](auto& v, auto& f) { s->horizon_s = rd.number(v, f); });
  ifPresent(n, path, "weights", [&](const YAML::Node& w, const std::string& wp) {
    rd.checkMap(w, wp, {"Q_R", "Q_omega", "Q_T", "R_U", "Q_R_terminal", "Q_omega_terminal"});
    ocp::OcpWeights& o = s->weights;
    ifPresent(w, wp, "Q_R", [&](auto& v, auto& f) { o.Q_R = rd.vec3(v, f); });
    ifPresent(w, wp, "Q_omega", [&](auto& v, auto& f) { o.Q_omega = rd.vec3(v, f); });
    ifPresent(w, wp, "Q_T", [&](auto& v, auto& f) { o.Q_T = rd.number(v, f); });
    ifPresent(w, wp, "R_U", [&](auto& v, auto& f) { o.R_U = rd.number(v, f); });
    ifPresent(w, wp, "Q_R_terminal", [&](auto& v, auto& f) { o.Q_R_terminal = rd.vec3(v, f); });
    ifPresent(w, wp, "Q_omega_terminal",
              [&](auto& v, auto& f) { o.Q_omega_terminal = rd.vec3(v, f); });
  });
  ifPresent(n, path, "omega_max_deg_s",
            [&](auto& v, auto& f) { s->omega_max_rad_s = rd.vec3(v, f) * kDeg; });
  ifPresent(n, path, "rate_constraints",
            [&](auto& v, auto& f) { s->rate_constraints = rd.boolean(v, f); });
  ifPresent(n, path, "rate_penalty",
            [&](auto& v, auto& f) { readPenalty(rd, v, f, &s->rate_penalty); });
  ifPresent(n, path, "terminal_cone",
            [&](auto& v, auto& f) { s->terminal_cone = rd.boolean(v, f); });
  ifPresent(n, path, "cone_angle_deg",
            [&](auto& v, auto& f) { s->cone_angle_rad = rd.number(v, f) * kDeg; });
  ifPresent(n, path, "cone_penalty",
            [&](auto& v, auto& f) { readPenalty(rd, v, f, &s->cone_penalty); });
  ifPresent(n, path, "integrator", [&](const YAML::Node& i, const std::string& ip) {
    rd.checkMap(i, ip, {"type", "exp", "substeps"});
    ifPresent(i, ip, "type", [&](auto& v, auto& f) {
      s->integrator.type = rd.choice(v, f, {"crouch_grossman3", "rk4"}) == 0
                               ? IntegratorType::kCrouchGrossman3
                               : IntegratorType::kRk4;
    });
    ifPresent(i, ip, "exp", [&](auto& v, auto& f) {
      s->integrator.exp = rd.choice(v, f, {"rodrigues", "truncated_series"}) == 0
                              ? ExpMethod::kRodrigues
                              : ExpMethod::kTruncatedSeries;
    });
    ifPresent(i, ip, "substeps",
              [&](auto& v, auto& f) { s->integrator.substeps = rd.integer(v, f); });
  });
  ifPresent(n, path, "state_space", [&](auto& v, auto& f) {
    s->state_space = rd.choice(v, f, {"euclidean", "tangent"}) == 0
                         ? ocp::StateSpaceKind::kEuclidean
                         : ocp::StateSpaceKind::kTangent;
  });
}

void readRti(const Reader& rd, const YAML::Node& n, nmpc::RtiSettings* s) {
  const std::string path = "rti";
  rd.checkMap(n, path,
              {"iterations_per_step", "run_to_convergence", "max_iterations", "step_tolerance",
               "qp_solver", "feedback_budget_s", "orthonormality_tolerance", "projection_tolerance",
               "rate_sanity_factor", "relaxed_tolerance", "clip_tolerance"});
  ifPresent(n, path, "iterations_per_step",
            [&](auto& v, auto& f) { s->iterations_per_step = rd.integer(v, f); });
  ifPresent(n, path, "run_to_convergence",
            [&](auto& v, auto& f) { s->run_to_convergence = rd.boolean(v, f); });
  ifPresent(n, path, "max_iterations",
            [&](auto& v, auto& f) { s->max_iterations = rd.integer(v, f); });
  ifPresent(n, path, "step_tolerance",
            [&](auto& v, auto& f) { s->step_tolerance = rd.number(v, f); });
  ifPresent(n, path, "qp_solver", [&](auto& v, auto& f) {
    s->qp_solver = rd.choice(v, f, {"condensing", "riccati"}) == 0 ? "condensing" : "riccati";
  });
  ifPresent(n, path, "feedback_budget_s",
            [&](auto& v, auto& f) { s->feedback_budget_s = rd.number(v, f); });
  ifPresent(n, path, "orthonormality_tolerance",
            [&](auto& v, auto& f) { s->orthonormality_tolerance = rd.number(v, f); });
  ifPresent(n, path, "projection_tolerance",
            [&](auto& v, auto& f) { s->projection_tolerance = rd.number(v, f); });
  ifPresent(n, path, "rate_sanity_factor",
            [&](auto& v, auto& f) { s->rate_sanity_factor = rd.number(v, f); });
  ifPresent(n, path, "relaxed_tolerance",
            [&](auto& v, auto& f) { s->relaxed_tolerance = rd.number(v, f); });
  ifPresent(n, path, "clip_tolerance",
            [&](auto& v, auto& f) { s->clip_tolerance = rd.number(v, f); });
}

void readGovernor(const Reader& rd, const YAML::Node& n, nmpc::GovernorSettings* s) {
  const std::string path = "governor";
  rd.checkMap(n, path,
              {"enabled", "engage_angle_deg", "release_angle_deg", "release_rate_rad_s",
               "tilt_acceleration_fraction", "braking_lead_s",
               "tilt_deceleration_fraction", "yaw_acceleration_fraction",
               "yaw_deceleration_fraction", "heading_after_tilt_deg", "rate_fraction",
               "sticky_band_deg", "turning_thrust_fraction", "inverted_thrust_fraction",
               "cone_margin", "overshoot_cross_braking_fraction", "long_way",
               "yaw_free_while_tilting", "altitude_saving_collective",
                "saving_acceleration_fraction", "saving_deceleration_fraction",
                "saving_reversal_fraction", "saving_boost_fraction", "saving_boost_band_deg",
                "coast_start_angle_deg", "coast_end_angle_deg", "coast_rate_rad_s",
                "coast_repeat_rate_rad_s",
                "coast_thrust_fraction", "input_weight_factor", "half_turn", "spin", "sink"});
  ifPresent(n, path, "enabled", [&](auto& v, auto& f) { s->enabled = rd.boolean(v, f); });
  ifPresent(n, path, "engage_angle_deg",
            [&](auto& v, auto& f) { s->engage_angle_rad = rd.number(v, f) * kDeg; });
  ifPresent(n, path, "release_angle_deg",
            [&](auto& v, auto& f) { s->release_angle_rad = rd.number(v, f) * kDeg; });
  ifPresent(n, path, "release_rate_rad_s",
            [&](auto& v, auto& f) { s->release_rate_rad_s = rd.number(v, f); });
  ifPresent(n, path, "braking_lead_s",
            [&](auto& v, auto& f) { s->braking_lead_s = rd.number(v, f); });
  ifPresent(n, path, "tilt_acceleration_fraction",
            [&](auto& v, auto& f) { s->tilt_acceleration_fraction = rd.number(v, f); });
  ifPresent(n, path, "tilt_deceleration_fraction",
            [&](auto& v, auto& f) { s->tilt_deceleration_fraction = rd.number(v, f); });
  ifPresent(n, path, "yaw_acceleration_fraction",
            [&](auto& v, auto& f) { s->yaw_acceleration_fraction = rd.number(v, f); });
  ifPresent(n, path, "yaw_deceleration_fraction",
            [&](auto& v, auto& f) { s->yaw_deceleration_fraction = rd.number(v, f); });
  ifPresent(n, path, "heading_after_tilt_deg",
            [&](auto& v, auto& f) { s->heading_after_tilt_rad = rd.number(v, f) * kDeg; });
  ifPresent(n, path, "rate_fraction",
            [&](auto& v, auto& f) { s->rate_fraction = rd.number(v, f); });
  ifPresent(n, path, "sticky_band_deg",
            [&](auto& v, auto& f) { s->sticky_band_rad = rd.number(v, f) * kDeg; });
  ifPresent(n, path, "turning_thrust_fraction",
            [&](auto& v, auto& f) { s->turning_thrust_fraction = rd.number(v, f); });
  ifPresent(n, path, "inverted_thrust_fraction",
            [&](auto& v, auto& f) { s->inverted_thrust_fraction = rd.number(v, f); });
  ifPresent(n, path, "altitude_saving_collective",
            [&](auto& v, auto& f) { s->altitude_saving_collective = rd.boolean(v, f); });
  ifPresent(n, path, "saving_acceleration_fraction",
            [&](auto& v, auto& f) { s->saving_acceleration_fraction = rd.number(v, f); });
  ifPresent(n, path, "saving_deceleration_fraction",
            [&](auto& v, auto& f) { s->saving_deceleration_fraction = rd.number(v, f); });
  ifPresent(n, path, "saving_reversal_fraction",
            [&](auto& v, auto& f) { s->saving_reversal_fraction = rd.number(v, f); });
  ifPresent(n, path, "saving_boost_fraction",
            [&](auto& v, auto& f) { s->saving_boost_fraction = rd.number(v, f); });
  ifPresent(n, path, "saving_boost_band_deg",
            [&](auto& v, auto& f) { s->saving_boost_band_rad = rd.number(v, f) * kDeg; });
  ifPresent(n, path, "yaw_free_while_tilting",
            [&](auto& v, auto& f) { s->yaw_free_while_tilting = rd.boolean(v, f); });
  ifPresent(n, path, "cone_margin", [&](auto& v, auto& f) { s->cone_margin = rd.number(v, f); });
  ifPresent(n, path, "overshoot_cross_braking_fraction",
            [&](auto& v, auto& f) { s->overshoot_cross_braking_fraction = rd.number(v, f); });
  ifPresent(n, path, "long_way", [&](auto& v, auto& f) { s->long_way = rd.boolean(v, f); });
  ifPresent(n, path, "coast_start_angle_deg",
            [&](auto& v, auto& f) { s->coast_start_angle_rad = rd.number(v, f) * kDeg; });
  ifPresent(n, path, "coast_end_angle_deg",
            [&](auto& v, auto& f) { s->coast_end_angle_rad = rd.number(v, f) * kDeg; });
  ifPresent(n, path, "coast_rate_rad_s",
            [&](auto& v, auto& f) { s->coast_rate_rad_s = rd.number(v, f); });
  ifPresent(n, path, "coast_repeat_rate_rad_s",
            [&](auto& v, auto& f) { s->coast_repeat_rate_rad_s = rd.number(v, f); });
  ifPresent(n, path, "coast_thrust_fraction",
            [&](auto& v, auto& f) { s->coast_thrust_fraction = rd.number(v, f); });
  ifPresent(n, path, "input_weight_factor",
            [&](auto& v, auto& f) { s->input_weight_factor = rd.number(v, f); });
  ifPresent(n, path, "half_turn", [&](const YAML::Node& h, const std::string& hp) {
    rd.checkMap(h, hp,
                {"enabled", "tilt_band_deg", "max_rate_rad_s", "axis_band_deg",
                 "acceleration_fraction", "deceleration_fraction", "boost_fraction",
                 "boost_band_deg", "braking_lead_s", "collective_lead_s", "input_weight_factor"});
    nmpc::HalfTurnSchedule& t = s->half_turn;
    ifPresent(h, hp, "enabled", [&](auto& v, auto& f) { t.enabled = rd.boolean(v, f); });
    ifPresent(h, hp, "tilt_band_deg",
              [&](auto& v, auto& f) { t.tilt_band_rad = rd.number(v, f) * kDeg; });
    ifPresent(h, hp, "max_rate_rad_s",
              [&](auto& v, auto& f) { t.max_rate_rad_s = rd.number(v, f); });
    ifPresent(h, hp, "axis_band_deg",
              [&](auto& v, auto& f) { t.axis_band_rad = rd.number(v, f) * kDeg; });
    ifPresent(h, hp, "acceleration_fraction",
              [&](auto& v, auto& f) { t.acceleration_fraction = rd.number(v, f); });
    ifPresent(h, hp, "deceleration_fraction",
              [&](auto& v, auto& f) { t.deceleration_fraction = rd.number(v, f); });
    ifPresent(h, hp, "boost_fraction",
              [&](auto& v, auto& f) { t.boost_fraction = rd.number(v, f); });
    ifPresent(h, hp, "boost_band_deg",
              [&](auto& v, auto& f) { t.boost_band_rad = rd.number(v, f) * kDeg; });
    ifPresent(h, hp, "braking_lead_s",
              [&](auto& v, auto& f) { t.braking_lead_s = rd.number(v, f); });
    ifPresent(h, hp, "collective_lead_s",
              [&](auto& v, auto& f) { t.collective_lead_s = rd.number(v, f); });
    ifPresent(h, hp, "input_weight_factor",
              [&](auto& v, auto& f) { t.input_weight_factor = rd.number(v, f); });
  });
  ifPresent(n, path, "spin", [&](const YAML::Node& h, const std::string& hp) {
    rd.checkMap(h, hp, {"enabled", "min_rate_rad_s", "exit_angle_deg", "step_deg"});
    nmpc::SpinTarget& t = s->spin;
    ifPresent(h, hp, "enabled", [&](auto& v, auto& f) { t.enabled = rd.boolean(v, f); });
    ifPresent(h, hp, "min_rate_rad_s",
              [&](auto& v, auto& f) { t.min_rate_rad_s = rd.number(v, f); });
    ifPresent(h, hp, "exit_angle_deg",
              [&](auto& v, auto& f) { t.exit_angle_rad = rd.number(v, f) * kDeg; });
    ifPresent(h, hp, "step_deg", [&](auto& v, auto& f) { t.step_rad = rd.number(v, f) * kDeg; });
  });
  ifPresent(n, path, "sink", [&](const YAML::Node& h, const std::string& hp) {
    rd.checkMap(h, hp,
                {"max_tilt_deg", "min_spin_rad_s", "max_cross_rate_rad_s",
                 "spin_target_max_tilt_deg", "spin_target_max_cone_deg", "cone_max_spin_rad_s",
                 "max_cone_deg"});
    nmpc::SinkCollective& t = s->sink;
    ifPresent(h, hp, "max_tilt_deg",
              [&](auto& v, auto& f) { t.max_tilt_rad = rd.number(v, f) * kDeg; });
    ifPresent(h, hp, "min_spin_rad_s",
              [&](auto& v, auto& f) { t.min_spin_rad_s = rd.number(v, f); });
    ifPresent(h, hp, "max_cross_rate_rad_s",
              [&](auto& v, auto& f) { t.max_cross_rate_rad_s = rd.number(v, f); });
    ifPresent(h, hp, "spin_target_max_tilt_deg",
              [&](auto& v, auto& f) { t.spin_target_max_tilt_rad = rd.number(v, f) * kDeg; });
    ifPresent(h, hp, "spin_target_max_cone_deg",
              [&](auto& v, auto& f) { t.spin_target_max_cone_rad = rd.number(v, f) * kDeg; });
    ifPresent(h, hp, "cone_max_spin_rad_s",
              [&](auto& v, auto& f) { t.cone_max_spin_rad_s = rd.numberOrInfinity(v, f); });
    ifPresent(h, hp, "max_cone_deg",
              [&](auto& v, auto& f) { t.max_cone_rad = rd.number(v, f) * kDeg; });
  });
}

void readRecoveryLaw(const Reader& rd, const YAML::Node& n, nmpc::RecoveryLawSettings* s) {
  const std::string path = "recovery_law";
  rd.checkMap(n, path,
              {"enabled", "max_predicted_loss_m", "max_spin_rad_s", "min_tilt_deg", "exit_tilt_deg",
               "rollout_s", "rollout_step_s", "laws_per_step"});
  ifPresent(n, path, "enabled", [&](auto& v, auto& f) { s->enabled = rd.boolean(v, f); });
  ifPresent(n, path, "max_predicted_loss_m",
            [&](auto& v, auto& f) { s->max_predicted_loss_m = rd.number(v, f); });
  ifPresent(n, path, "max_spin_rad_s",
            [&](auto& v, auto& f) { s->max_spin_rad_s = rd.number(v, f); });
  ifPresent(n, path, "min_tilt_deg",
            [&](auto& v, auto& f) { s->min_tilt_rad = rd.number(v, f) * kDeg; });
  ifPresent(n, path, "exit_tilt_deg",
            [&](auto& v, auto& f) { s->exit_tilt_rad = rd.number(v, f) * kDeg; });
  ifPresent(n, path, "rollout_s", [&](auto& v, auto& f) { s->rollout_s = rd.number(v, f); });
  ifPresent(n, path, "laws_per_step",
            [&](auto& v, auto& f) { s->laws_per_step = rd.integer(v, f); });
  ifPresent(n, path, "rollout_step_s",
            [&](auto& v, auto& f) { s->rollout_step_s = rd.number(v, f); });
}

}  // namespace

nmpc::NmpcControllerSettings parseNmpcConfig(const std::string& yaml_text,
                                             const std::string& source_name) {
  const Reader rd(source_name);
  const YAML::Node root = detail::loadYaml(yaml_text, source_name);
  nmpc::NmpcControllerSettings s;
  if (root.IsNull()) return s;  // an empty document: all defaults
  rd.checkMap(root, "",
              {"ocp", "rti", "governor", "recovery_law", "control_period_s", "replan_angle_deg"});
  ifPresent(root, "", "ocp", [&](auto& v, auto&) { readOcp(rd, v, &s.ocp); });
  ifPresent(root, "", "rti", [&](auto& v, auto&) { readRti(rd, v, &s.rti); });
  ifPresent(root, "", "governor", [&](auto& v, auto&) { readGovernor(rd, v, &s.governor); });
  ifPresent(root, "", "recovery_law",
            [&](auto& v, auto&) { readRecoveryLaw(rd, v, &s.recovery_law); });
  ifPresent(root, "", "control_period_s",
            [&](auto& v, auto& f) { s.control_period_s = rd.number(v, f); });
  ifPresent(root, "", "replan_angle_deg",
            [&](auto& v, auto& f) { s.replan_angle_rad = rd.number(v, f) * kDeg; });
  const std::string err = nmpc::validate(s);
  if (!err.empty()) {
    // The file gives these in degrees; validate() names the SI field.
    detail::failValidation(rd, root, err,
                           {{"omega_max_rad_s", "omega_max_deg_s"},
                            {"cone_angle_rad", "cone_angle_deg"},
                            {"engage_angle_rad", "engage_angle_deg"},
                            {"release_angle_rad", "release_angle_deg"},
                            {"heading_after_tilt_rad", "heading_after_tilt_deg"},
                            {"sticky_band_rad", "sticky_band_deg"},
                            {"saving_boost_band_rad", "saving_boost_band_deg"},
                            {"half_turn.tilt_band_rad", "half_turn.tilt_band_deg"},
                            {"half_turn.axis_band_rad", "half_turn.axis_band_deg"},
                            {"half_turn.boost_band_rad", "half_turn.boost_band_deg"},
                            {"spin.exit_angle_rad", "spin.exit_angle_deg"},
                            {"spin.step_rad", "spin.step_deg"},
                            {"sink.max_tilt_rad", "sink.max_tilt_deg"},
                            {"sink.spin_target_max_tilt_rad", "sink.spin_target_max_tilt_deg"},
                            {"sink.spin_target_max_cone_rad", "sink.spin_target_max_cone_deg"},
                            {"sink.max_cone_rad", "sink.max_cone_deg"},
                            {"coast_start_angle_rad", "coast_start_angle_deg"},
                            {"coast_end_angle_rad", "coast_end_angle_deg"},
                            {"recovery_law.exit_tilt_rad", "recovery_law.exit_tilt_deg"},
                            {"recovery_law.min_tilt_rad", "recovery_law.min_tilt_deg"},
                            {"replan_angle_rad", "replan_angle_deg"}});
  }
  return s;
}

nmpc::NmpcControllerSettings loadNmpcConfig(const std::string& path) {
  return parseNmpcConfig(detail::readConfigFile(path), path);
}

}  // namespace so3nmpc
