#include "so3nmpc/nmpc/nmpc_attitude_controller.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "so3nmpc/lie/so3.hpp"
#include "so3nmpc/model/attitude_dynamics.hpp"

namespace so3nmpc::nmpc {

namespace {

const NmpcControllerSettings& checked(const NmpcControllerSettings& s) {
  const std::string err = validate(s);
  if (!err.empty()) throw std::invalid_argument("NmpcControllerSettings: " + err);
  return s;
}

int shiftIntervals(const NmpcControllerSettings& s) {
  const double dt = s.ocp.horizon_s / s.ocp.num_intervals;
  if (s.control_period_s <= 0.0) return 1;
  return std::max(1, static_cast<int>(std::lround(s.control_period_s / dt)));
}

RtiSettings withShift(const NmpcControllerSettings& s) {
  RtiSettings r = s.rti;
  r.shift_intervals = shiftIntervals(s);
  return r;
}

double seconds(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

/// The attitude with R_d's thrust axis and the heading closest to R's: the smallest rotation
/// taking b3 onto b3_d, applied to R. Used when the heading is free: replacing only the weight
/// would not do, because e_R's tilt part fades as the heading difference grows (it vanishes
/// at 180 deg of heading difference).
Mat3 withHeadingOf(const Mat3& R_d, const Mat3& R, int roll_axis) {
  const Vec3 b3 = R.col(2), b3d = R_d.col(2);
  const Vec3 c = b3.cross(b3d);
  const double angle = std::atan2(c.norm(), b3.dot(b3d));
  if (c.norm() > 1e-9) return so3::exp(angle * c.normalized()) * R;
  if (b3.dot(b3d) > 0.0) return R;
  return so3::exp(M_PI * Vec3(R.col(roll_axis))) * R;  // antiparallel: roll over
}

}  // namespace

std::string validate(const NmpcControllerSettings& s) {
  std::string e = ocp::validate(s.ocp);
  if (!e.empty()) return "ocp." + e;
  e = validate(s.rti);
  if (!e.empty()) return "rti." + e;
  e = validate(s.governor);
  if (!e.empty()) return "governor." + e;
  e = validate(s.recovery_law);
  if (!e.empty()) return e;
  if (!(std::isfinite(s.control_period_s) && s.control_period_s >= 0.0)) {
    std::ostringstream o;
    o << "control_period_s must be >= 0 (0 = one shooting interval), got " << s.control_period_s;
    return o.str();
  }
  if (!(std::isfinite(s.replan_angle_rad) && s.replan_angle_rad >= 0.0)) {
    std::ostringstream o;
    o << "replan_angle_rad must be >= 0 (0 = never), got " << s.replan_angle_rad;
    return o.str();
  }
  return {};
}

NmpcAttitudeController::NmpcAttitudeController(const Vehicle& vehicle,
                                               const NmpcControllerSettings& s)
    : vehicle_(&vehicle),
      settings_(checked(s)),
      ocp_(vehicle, s.ocp),
      solver_(ocp_, withShift(s)),
      governor_(vehicle, s.governor, ocp_.omegaMax(), ocp_.dt(), ocp_.N()),
      shift_(shiftIntervals(s)),
      measure_period_(s.control_period_s <= 0.0),
      f_min_(vehicle.fMin()),
      f_max_(vehicle.fMax()),
      u_(RotorVec::Zero(vehicle.rotorCount())),
      allocator_(vehicle),
      recovery_(vehicle, s.recovery_law),
      last_command_(RotorVec::Constant(vehicle.rotorCount(), vehicle.hoverThrustPerRotor())) {
  last_target_.thrust_N = vehicle.mass() * kGravity;
  roll_axis_ = vehicle.inertia()(0, 0) <= vehicle.inertia()(1, 1) ? 0 : 1;
  updateBounds();
}

bool NmpcAttitudeController::rotorFailed(int rotor) const {
  return rotor >= 0 && rotor < vehicle_->rotorCount() && failed_[static_cast<std::size_t>(rotor)];
}

bool NmpcAttitudeController::usableTarget(const AttitudeTarget& t) const {
  return so3::isRotation(t.R_d, 1e-6) && t.omega_d.allFinite() && std::isfinite(t.thrust_N) &&
         t.thrust_N >= 0.0;
}

void NmpcAttitudeController::updateBounds() {
  const int n = vehicle_->rotorCount();
  f_min_ = vehicle_->fMin();
  f_max_ = vehicle_->fMax();
  allocator_.resetBounds();
  for (int i = 0; i < n; ++i) {
    if (failed_[static_cast<std::size_t>(i)]) {
      f_min_(i) = f_max_(i) = 0.0;
      allocator_.setRotorBounds(i, 0.0, 0.0);
      allocator_.setRotorBounds(vehicle_->oppositeRotor(i), 0.0, 0.0);
    }
  }
}

void NmpcAttitudeController::feedForwardThrusts(int k, double thrust_N, RotorVec* u_ss) {
  const std::size_t kk = static_cast<std::size_t>(k);
  const Mat3& J = vehicle_->inertia();
  const Vec3& w = plan_.omega_ref[kk];
  Vec4 wrench;
  wrench << thrust_N, J * plan_.alpha_ref[kk] + w.cross(J * w);
  *u_ss = allocator_.allocate(wrench);
  for (int i = 0; i < u_ss->size(); ++i) (*u_ss)(i) = std::clamp((*u_ss)(i), f_min_(i), f_max_(i));
}

void NmpcAttitudeController::setReferences(const AttitudeTarget& t, double tau,
                                           const Mat3& R_anchor, const Vec3& omega) {
  // The anchor comes from the iterate, whose attitude the Euclidean embedding keeps on SO(3)
  // only to second order in the steps: project it, or references built from it would miss the
  // rotation check of setNodeParams.
  const Mat3 R = so3::project(R_anchor);
  const int n = vehicle_->rotorCount();
  bool any_failed = false;
  for (int i = 0; i < n; ++i) any_failed = any_failed || failed_[static_cast<std::size_t>(i)];
  ocp::NodeParams p = ocp_.hoverParams(t.thrust_N);
  p.f_min = f_min_;
  p.f_max = f_max_;
  p.free_heading = t.free_heading || any_failed;
  if (any_failed) {
    // Share |T_d| over the rotors that are neither failed nor opposite a failed one.
    std::array<bool, kMaxRotors> off{};
    for (int i = 0; i < n; ++i) {
      if (failed_[static_cast<std::size_t>(i)]) {
        off[static_cast<std::size_t>(i)] = true;
        off[static_cast<std::size_t>(vehicle_->oppositeRotor(i))] = true;
      }
    }
    int on = 0;
    for (int i = 0; i < n; ++i) on += off[static_cast<std::size_t>(i)] ? 0 : 1;
    for (int i = 0; i < n; ++i) {
      p.u_ss(i) = (off[static_cast<std::size_t>(i)] || on == 0) ? 0.0 : t.thrust_N / on;
    }
  }
  AttitudeTarget planned = t;
  planned.free_heading = p.free_heading;
  const bool governed = governor_.plan(R, omega, planned, f_min_, f_max_, &plan_);
  const bool base_free_heading = p.free_heading;
  info_.governor_engaged = governed;
  info_.spin_target = governed && plan_.spin_target;
  const double cone = p.cone_cos_min;
  const double governed_input_scale = std::sqrt(governor_.inputWeightFactor());
  const double dt = ocp_.dt();
  for (int k = 0; k <= ocp_.N(); ++k) {
    const std::size_t kk = static_cast<std::size_t>(k);
    if (governed) {
      p.R_d = plan_.R_ref[kk];
      p.omega_d = plan_.omega_ref[kk];
      p.thrust_N = plan_.thrust[kk];
      // Heading is left alone while the tilt is being done: the yaw moment of the fastest tilt
      // (rotors on one side at full thrust) changes sign between speeding up and braking, so
      // the heading it costs is small, and holding it would cost a quarter of the tilt authority.
      // The whole horizon, as long as the plan is a tilt (it plans the heading only after).
      const bool tilting = settings_.governor.yaw_free_while_tilting &&
                           plan_.theta_tilt > settings_.governor.heading_after_tilt_rad;
      p.free_heading = base_free_heading;
      p.free_yaw_rate = tilting;
      if (plan_.full_collective) {
        // Sinking near level in a spin: no feed-forward of the plan's moments; the NMPC trades
        // full thrust for attitude itself, at the ordinary input weight (the plan's heavier one
        // is for flying its rotor pattern).
        p.u_ss = f_max_;
        p.thrust_N = f_max_.sum();
        p.input_weight_scale = 1.0;
      } else {
        feedForwardThrusts(k, p.thrust_N, &p.u_ss);
        p.input_weight_scale = governed_input_scale;
        // The saving schedule's collective is a request the moments come before: ask the thrust
        // cost for what the allocation delivers, or it pulls against U_ss.
        if (settings_.governor.altitude_saving_collective) p.thrust_N = p.u_ss.sum();
      }
      if (plan_.spin_target) {
        // That collective, without the path's moments (see SpinTarget).
        p.R_d = plan_.R_spin;
        p.omega_d = plan_.omega_spin;
        p.free_heading = true;
        p.free_yaw_rate = true;
        p.input_weight_scale = 1.0;
        p.u_ss = allocator_.allocate(Vec4(p.u_ss.sum(), 0.0, 0.0, 0.0));
        p.thrust_N = p.u_ss.sum();
      }
    } else {
      p.R_d = t.R_d * so3::exp((tau + k * dt) * t.omega_d);
      p.omega_d = t.omega_d;
      if (p.free_heading) {
        const Mat3 R_free = withHeadingOf(p.R_d, R, roll_axis_);
        p.omega_d = R_free.transpose() * (p.R_d * p.omega_d);  // same rate, new frame
        p.R_d = R_free;
      }
    }
    if (!governed) {
      p.free_yaw_rate = false;
      p.input_weight_scale = 1.0;
    }
    p.cone_cos_min = cone;
    if (governed && k == ocp_.N()) {
      // Relax the cone to what the planned path reaches, so it guards instead of fighting.
      // With the spin target it is relaxed to the target's b3 instead, which the horizon does
      // not reach: the cone then pulls b3 up, measured to help (100-case sweep, seeds 1 / 2 /
      // 3: 89 / 86 / 89 of 103 home, 87 / 86 / 88 with the path's terminal b3).
      p.cone_cos_min =
          std::clamp(std::min(cone, p.R_d(2, 2) - settings_.governor.cone_margin), -1.0, 1.0);
    }
    if (!solver_.setNodeParams(k, p)) info_.references_rejected = true;
  }
}

RotorCommand NmpcAttitudeController::update(const StateEstimate& est,
                                            const AttitudeTarget& target) {
  const Vec12 x = packAttitude(est.R_WB, est.omega_B);
  if (measure_period_ && std::isfinite(est.t_s)) {
    if (have_last_t_ && est.t_s > last_t_s_) {
      const double periods = (est.t_s - last_t_s_) / ocp_.dt();
      shift_ = std::clamp(static_cast<int>(std::lround(periods)), 1, ocp_.N());
      solver_.setShiftIntervals(shift_);
    }
    last_t_s_ = est.t_s;
    have_last_t_ = true;
  }
  info_.target_rejected = false;
  info_.references_rejected = false;
  if (usableTarget(target)) {
    last_target_ = target;
    last_target_.R_d = so3::project(target.R_d);  // usable means within 1e-6; make it exact
    have_target_ = true;
  } else {
    info_.target_rejected = true;
    if (!have_target_) {
      // Nothing usable yet: level at the current heading (if the estimate has one), hover thrust.
      const double psi = est.R_WB.allFinite() ? so3::heading(est.R_WB) : 0.0;
      last_target_.R_d = so3::desiredAttitude(Vec3::UnitZ(), std::isfinite(psi) ? psi : 0.0);
      last_target_.omega_d.setZero();
      last_target_.thrust_N = vehicle_->mass() * kGravity;
      last_target_.free_heading = false;
    }
  }
  const AttitudeTarget& tgt = last_target_;

  if (!solver_.initialized() && solver_.initialize(x)) {
    setReferences(tgt, 0.0, est.R_WB, est.omega_B);
    solver_.prepare();
  }
  info_.replanned = false;
  if (settings_.replan_angle_rad > 0.0 && solver_.initialized() && x.allFinite()) {
    const Mat3 R_pred = attitudeOf(solver_.states().front());
    // initialize() refuses a measurement off SO(3); the feedback then deals with it.
    if (so3::angle(R_pred.transpose() * so3::project(est.R_WB)) > settings_.replan_angle_rad &&
        solver_.initialize(x, u_)) {
      setReferences(tgt, 0.0, est.R_WB, est.omega_B);
      solver_.prepare();
      info_.replanned = true;
    }
  }
  info_.rti = solver_.feedback(x, &u_);
  // The references this feedback solved with were set (governed or not) by the last call.
  const bool flew_governed = info_.governor_engaged;
  const bool flew_spin_target = info_.spin_target;
  info_.feedback_time_s = info_.rti.feedback_time_s;

  const auto t1 = std::chrono::steady_clock::now();
  if (solver_.initialized()) {
    const Vec12& anchor = solver_.states()[static_cast<std::size_t>(std::min(shift_, ocp_.N()))];
    setReferences(tgt, shift_ * ocp_.dt(), attitudeOf(anchor), rateOf(anchor));
    solver_.prepare();
  }
  info_.prepare_time_s = seconds(std::chrono::steady_clock::now() - t1);

  RotorCommand cmd;
  cmd.thrust_N = u_;
  flyRecoveryLaw(est, flew_governed, flew_spin_target, &cmd);
  last_command_ = cmd.thrust_N;
  cmd.status = info_.target_rejected || info_.references_rejected ? ControlStatus::kInvalidInput
                                                                  : info_.rti.status;
  cmd.qp_iterations = info_.rti.qp_iterations;
  cmd.objective = info_.rti.objective;
  cmd.max_slack = info_.rti.max_slack;
  cmd.governed = flew_governed;
  cmd.spin_target = flew_spin_target;
  cmd.target = tgt;
  return cmd;
}

void NmpcAttitudeController::flyRecoveryLaw(const StateEstimate& est, bool governed,
                                            bool spin_target, RotorCommand* cmd) {
  const RecoveryLawSettings& rs = settings_.recovery_law;
  const bool usable = est.R_WB.allFinite() && est.omega_B.allFinite() && est.v_W.allFinite() &&
                      est.p_W.allFinite() && so3::isRotation(est.R_WB, 1e-3);
  bool all_work = true;
  for (int i = 0; i < vehicle_->rotorCount(); ++i) all_work &= !failed_[static_cast<std::size_t>(i)];
  if (!governed) {
    recovery_phase_ = RecoveryPhase::kIdle;
  } else if (recovery_phase_ == RecoveryPhase::kIdle && rs.enabled && spin_target && usable &&
             all_work && std::abs(est.omega_B.z()) <= rs.max_spin_rad_s &&
             est.R_WB(2, 2) < std::cos(rs.min_tilt_rad)) {
    // Once per engagement, when the spin target applies to a spin the NMPC is weak at: a law is
    // worth flying only if its rollout recovers within the trusted loss; meanwhile, and
    // otherwise, the NMPC flies.
    recovery_phase_ = RecoveryPhase::kChoosing;
    recovery_next_ = 0;
    recovery_long_way_ = true;
    recovery_z0_ = est.p_W.z();
    recovery_prediction_ = RecoveryPrediction{};
    info_.recovery_prediction = recovery_prediction_;
  }
  if (recovery_phase_ == RecoveryPhase::kChoosing) {
    if (!usable || !all_work) {
      recovery_phase_ = RecoveryPhase::kDone;
    } else {
      // The rollouts spread over steps (laws_per_step each), so no step takes the whole family's
      // time, and the best so far flies meanwhile: each step rolls it out again from this step's
      // state, then the next laws, each bounded by the trusted loss and the best so far; losses
      // count from where the choice began.
      const double lost = std::max(0.0, recovery_z0_ - est.p_W.z());
      RecoveryPrediction best;
      // The law flying carries its long-way latch into its rollout; the others start afresh.
      const int flying_law = recovery_prediction_.law;
      const auto consider = [&](int law) {
        return recovery_.consider(law, est.R_WB, est.omega_B, est.v_W.z(), last_command_, lost,
                                  rs.max_predicted_loss_m, &best,
                                  law == flying_law ? recovery_long_way_ : true);
      };
      bool more = flying_law < 0 || consider(flying_law);
      const int end = std::min(recovery_.familySize(), recovery_next_ + rs.laws_per_step);
      for (; more && recovery_next_ < end; ++recovery_next_) {
        if (recovery_next_ != flying_law) more = consider(recovery_next_);
      }
      if (best.law != flying_law) recovery_long_way_ = true;
      recovery_prediction_ = best;
      recovery_flown_s_ = 0.0;
      if (!more || recovery_next_ >= recovery_.familySize())
        recovery_phase_ = best.law >= 0 ? RecoveryPhase::kFlying : RecoveryPhase::kDone;
    }
  }
  if (recovery_phase_ == RecoveryPhase::kFlying ||
      (recovery_phase_ == RecoveryPhase::kChoosing && recovery_prediction_.law >= 0)) {
    // Near level the NMPC and its governor go on. So they do if the flight leaves its
    // prediction (the rollout has no drag, delay or noise): lost kLawAbortLoss_m more than the
    // trusted loss, or not level kLawAbortTime_s after the predicted time.
    const bool off_prediction =
        recovery_z0_ - est.p_W.z() > rs.max_predicted_loss_m + kLawAbortLoss_m ||
        recovery_flown_s_ > recovery_prediction_.time_s + kLawAbortTime_s;
    if (!usable || !all_work || off_prediction || est.R_WB(2, 2) >= std::cos(rs.exit_tilt_rad))
      recovery_phase_ = RecoveryPhase::kDone;
    recovery_flown_s_ += shift_ * ocp_.dt();
  }
  const bool flying = recovery_phase_ == RecoveryPhase::kFlying ||
                      (recovery_phase_ == RecoveryPhase::kChoosing && recovery_prediction_.law >= 0);
  info_.recovery_law = flying ? recovery_prediction_.law : -1;
  if (recovery_phase_ != RecoveryPhase::kIdle) info_.recovery_prediction = recovery_prediction_;
  if (!flying) return;
  cmd->thrust_N = recovery_.command(recovery_prediction_.law, est.R_WB, est.omega_B, est.v_W.z(),
                                    &recovery_long_way_);
  cmd->recovery_law = true;
}

void NmpcAttitudeController::notifyRotorFailure(int rotor) {
  if (rotor < 0 || rotor >= vehicle_->rotorCount()) return;
  failed_[static_cast<std::size_t>(rotor)] = true;
  if (recovery_phase_ != RecoveryPhase::kIdle) recovery_phase_ = RecoveryPhase::kDone;
  updateBounds();
  if (solver_.initialized()) {
    // Re-prepare at once so the very next command already respects the new bounds.
    const Vec12& x0 = solver_.states().front();
    setReferences(last_target_, shift_ * ocp_.dt(), attitudeOf(x0), rateOf(x0));
    solver_.prepare();
  }
}

void NmpcAttitudeController::reset() {
  failed_.fill(false);
  updateBounds();
  governor_.reset();
  solver_.reset();
  recovery_phase_ = RecoveryPhase::kIdle;
  recovery_prediction_ = RecoveryPrediction{};
  recovery_long_way_ = true;
  last_command_ = RotorVec::Constant(vehicle_->rotorCount(), vehicle_->hoverThrustPerRotor());
  have_target_ = false;
  have_last_t_ = false;
  info_ = NmpcStepInfo{};
}

std::unique_ptr<AttitudeController> makeNmpcAttitudeController(const Vehicle& vehicle,
                                                               const NmpcControllerSettings& s) {
  return std::make_unique<NmpcAttitudeController>(vehicle, s);
}

}  // namespace so3nmpc::nmpc
