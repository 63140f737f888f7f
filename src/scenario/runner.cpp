#include "so3nmpc/scenario/runner.hpp"

#include <Eigen/Geometry>
#include <time.h>

#include <chrono>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "so3nmpc/sim/plant.hpp"

namespace so3nmpc {

bool commandValid(const RotorCommand& cmd, const Vehicle& vehicle) {
  const RotorVec& f = cmd.thrust_N;
  if (f.size() != vehicle.rotorCount() || !f.allFinite()) return false;
  const double slack = 1e-9;
  return (f.array() >= vehicle.params().f_min_N - slack).all() &&
         (f.array() <= vehicle.params().f_max_N + slack).all();
}

namespace {

bool crashedState(const PlantState& s) {
  return !(s.p_W.allFinite() && s.v_W.allFinite() && s.R_WB.allFinite() &&
           s.omega_B.allFinite()) ||
         s.p_W.z() < 0.0;
}

Vec4 quaternionWxyz(const Mat3& R) {
  if (!R.allFinite()) return Vec4::Constant(std::nan(""));
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  return Vec4(q.w(), q.x(), q.y(), q.z());
}

/// CPU time of the calling thread [us]: unlike the wall clock it does not count the time the
/// scheduler gives to other processes, so p99 and max measure the controller, not the machine.
double threadCpuMicros() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}

}  // namespace

RunResult runScenario(const Scenario& scenario, const Vehicle& model, Controller& controller,
                      const RunOptions& options) {
  const std::string err = validate(scenario);
  if (!err.empty()) throw std::invalid_argument(err);
  const VehicleParams truth = scenario.plant_vehicle.value_or(model.params());
  if (truth.rotorCount() != model.rotorCount()) {
    throw std::invalid_argument("scenario '" + scenario.name + "': plant vehicle has " +
                                std::to_string(truth.rotorCount()) + " rotors, controller model " +
                                std::to_string(model.rotorCount()));
  }
  Plant plant(truth, scenario.plant, scenario.events);
  plant.reset(scenario.initial_state);
  std::unique_ptr<ReferenceSource> reference = scenario.make_reference();
  if (!reference) throw std::invalid_argument("scenario '" + scenario.name + "': no reference");
  reference->reset();
  controller.reset();
  std::optional<RotorFailureDetector> detector;
  if (scenario.failure_detection) detector.emplace(model, *scenario.failure_detection);

  const int steps_per_update =
      static_cast<int>(std::lround(1.0 / (scenario.controller_rate_hz * scenario.plant.dt_s)));
  const int updates = static_cast<int>(std::lround(scenario.duration_s * scenario.controller_rate_hz));

  RunResult result;
  result.scenario = scenario.name;
  result.controller = controller.name();
  result.vehicle = truth.name;
  result.f_min_N = model.params().f_min_N;
  result.f_max_N = model.params().f_max_N;
  result.log.rotor_count = model.rotorCount();
  std::vector<LogRow>& rows = result.log.rows;
  rows.reserve(static_cast<std::size_t>(updates) + 1);

  using Clock = std::chrono::steady_clock;
  const Clock::time_point wall_start = Clock::now();
  double next_progress = 0.0;
  // Update k runs at t = k / rate; the last one (k = updates) logs the final state.
  for (int k = 0; k <= updates; ++k) {
    const double t = plant.time();
    const StateEstimate x = plant.measure();
    const FlatReference ref = reference->sample(t, x);
    const double t0_us = threadCpuMicros();
    const RotorCommand cmd = controller.update(x, ref);
    const double compute_us = threadCpuMicros() - t0_us;
    const bool valid = commandValid(cmd, model);
    // A bad command never reaches the rotors as is: wrong size keeps the previous command,
    // non-finite entries keep theirs, the rest is clamped by the plant.
    if (cmd.thrust_N.size() == model.rotorCount()) plant.setCommand(cmd.thrust_N);
    // The detector sees what the controller saw and the command the rotors now hold; the
    // controller learns of a failure from its next update on.
    if (detector && !detector->detected() && detector->update(x, plant.command()) >= 0) {
      result.detected_rotor = detector->failedRotor();
      result.detection_time_s = detector->detectionTime();
      controller.notifyRotorFailure(result.detected_rotor);
    }

    const PlantState& s = plant.state();
    LogRow& row = rows.emplace_back();
    row.t_s = t;
    row.p_W = s.p_W;
    row.v_W = s.v_W;
    row.R_WB = s.R_WB;
    row.q_WB = quaternionWxyz(s.R_WB);
    row.omega_B = s.omega_B;
    row.p_ref_W = ref.p_W;
    row.v_ref_W = ref.v_W;
    row.yaw_ref_rad = ref.yaw_rad;
    row.R_d = cmd.target.R_d;
    row.omega_d = cmd.target.omega_d;
    row.thrust_d_N = cmd.target.thrust_N;
    row.thrust_cmd_N = cmd.thrust_N;
    row.thrust_N = s.rotor_thrust_N;
    row.status = cmd.status;
    row.command_valid = valid;
    row.compute_time_us = compute_us;
    row.qp_iterations = cmd.qp_iterations;
    row.objective = cmd.objective;
    row.max_slack = cmd.max_slack;
    row.governed = cmd.governed;
    row.spin_target = cmd.spin_target;
    row.recovery_law = cmd.recovery_law;

    if (crashedState(s) && (options.stop_on_crash || !s.p_W.allFinite())) {
      result.stopped_early = k < updates;
      break;
    }
    if (k == updates) break;
    for (int j = 0; j < steps_per_update; ++j) plant.step();
    if (options.progress && plant.time() >= next_progress) {
      options.progress(plant.time(), scenario.duration_s);
      next_progress = plant.time() + options.progress_period_s;
    }
  }
  result.wall_time_s = std::chrono::duration<double>(Clock::now() - wall_start).count();
  result.plant_steps = plant.stepCount();
  result.metrics = computeMetrics(result.log, scenario.metrics, result.f_min_N, result.f_max_N);
  return result;
}

}  // namespace so3nmpc
