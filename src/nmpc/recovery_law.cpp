#include "so3nmpc/nmpc/recovery_law.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace so3nmpc::nmpc {

namespace {

bool positiveFinite(double v) { return std::isfinite(v) && v > 0.0; }

constexpr double kLevelSinkRate = 0.05;  // [m/s]

// Raw-residual weights (w_T, 20, 20, w_y) in the allocator's terms: it weighs residuals
// normalised by the largest magnitude s_k of each axis, so its weight is (w_k s_k)^2.
AllocationWeights rawWeights(const Vehicle& v, double thrust_w, double yaw_w) {
  const Vec4 s = axisRanges(v);
  // One weight for roll and pitch: 20 on the axis with the larger range, a little more on the
  // other (on the Firefly 20 on roll, 23.1 on pitch).
  const double rp = 20.0 * std::max(s(1), s(2));
  AllocationWeights w;
  w.thrust = std::pow(thrust_w * s(0), 2);
  w.roll_pitch = rp * rp;
  w.yaw = std::pow(yaw_w * s(3), 2);
  // Relative to the smallest weight, as the allocator's default (1e-6 against yaw's 1).
  w.regularization = 1e-6 * std::min({w.thrust, w.roll_pitch, w.yaw});
  return w;
}

}  // namespace

std::vector<RecoveryLawGains> defaultRecoveryFamily() {
  const auto gains = [](double kp, double c, double wy, bool gyro, double long_way_gain) {
    RecoveryLawGains g;
    g.kp_per_s = kp;
    g.rate_fraction = c;
    g.yaw_weight = wy;
    g.cancel_gyroscopic = gyro;
    g.long_way_gain = long_way_gain;
    return g;
  };
  std::vector<RecoveryLawGains> short_way, long_way;
  for (double kp : {4.0, 8.0})
    for (double c : {0.6, 0.3}) {
      for (double wy : {1.0, 6.0, 30.0})
        for (bool gyro : {true, false}) short_way.push_back(gains(kp, c, wy, gyro, 0.0));
      // The long way (see RecoveryLawGains::long_way_gain), at w_y = 1.
      for (bool gyro : {true, false}) long_way.push_back(gains(kp, c, 1.0, gyro, 1.15));
    }
  // The order is the choice's (laws_per_step at a time, the best so far flying meanwhile):
  // first the short-way law that won most often on the 1003-case sweep before the long way
  // (k_p 4, c 0.6, w_y 1, cancelled), so the bound on the rollouts is tight early, then its
  // long-way twin without the cancellation, so a turn away is carried on from the first step
  // (after last: 1003-case sweep 892, 320 crashing, 573 / 633 / 437 from 30 m 2.81 / 3.48 /
  // 3.05 m; second: 893, 320 home, 2.64 / 2.97 / 2.75 m), then the rest in order.
  std::vector<RecoveryLawGains> f = {short_way[0], long_way[1]};
  f.insert(f.end(), short_way.begin() + 1, short_way.end());
  f.push_back(long_way[0]);
  f.insert(f.end(), long_way.begin() + 2, long_way.end());
  return f;
}

std::string validate(const RecoveryLawSettings& s) {
  std::ostringstream e;
  const auto bad = [&](const char* field, double v, const char* want) {
    e << "recovery_law." << field << " must be " << want << ", got " << v;
    return e.str();
  };
  if (!(std::isfinite(s.max_predicted_loss_m) && s.max_predicted_loss_m >= 0.0))
    return bad("max_predicted_loss_m", s.max_predicted_loss_m, ">= 0");
  if (!(std::isfinite(s.max_spin_rad_s) && s.max_spin_rad_s >= 0.0))
    return bad("max_spin_rad_s", s.max_spin_rad_s, ">= 0");
  if (!(std::isfinite(s.min_tilt_rad) && s.min_tilt_rad >= 0.0 && s.min_tilt_rad <= M_PI))
    return bad("min_tilt_rad", s.min_tilt_rad, "in [0, pi]");
  if (!(std::isfinite(s.exit_tilt_rad) && s.exit_tilt_rad > 0.0 && s.exit_tilt_rad < M_PI / 2))
    return bad("exit_tilt_rad", s.exit_tilt_rad, "in (0, pi/2)");
  if (!(s.exit_tilt_rad < s.min_tilt_rad))
    return bad("min_tilt_rad", s.min_tilt_rad, "above exit_tilt_rad (the law would end at once)");
  if (!(positiveFinite(s.rollout_s) && s.rollout_s <= 10.0))
    return bad("rollout_s", s.rollout_s, "in (0, 10]");
  if (!(positiveFinite(s.rollout_step_s) && s.rollout_step_s <= 0.05 &&
        s.rollout_step_s <= s.rollout_s))
    return bad("rollout_step_s", s.rollout_step_s, "in (0, min(0.05, rollout_s)]");
  if (s.laws_per_step < 1) {
    e << "recovery_law.laws_per_step must be >= 1, got " << s.laws_per_step;
    return e.str();
  }
  for (std::size_t i = 0; i < s.family.size(); ++i) {
    const RecoveryLawGains& g = s.family[i];
    const std::pair<const char*, double> fields[] = {{"kp_per_s", g.kp_per_s},
                                                     {"rate_fraction", g.rate_fraction},
                                                     {"kd_per_s", g.kd_per_s},
                                                     {"kv_per_s", g.kv_per_s},
                                                     {"yaw_weight", g.yaw_weight}};
    for (const auto& [name, v] : fields) {
      if (!positiveFinite(v)) {
        e << "recovery_law.family[" << i << "]." << name << " must be > 0, got " << v;
        return e.str();
      }
    }
    if (!(g.long_way_gain == 0.0 || (g.long_way_gain >= 1.0 && g.long_way_gain <= 3.0))) {
      e << "recovery_law.family[" << i << "].long_way_gain must be 0 or in [1, 3], got "
        << g.long_way_gain;
      return e.str();
    }
    if (g.rate_fraction > 1.0) {
      e << "recovery_law.family[" << i << "].rate_fraction must be <= 1, got "
        << g.rate_fraction;
      return e.str();
    }
  }
  return {};
}

RecoveryLaw::RecoveryLaw(const Vehicle& vehicle, const RecoveryLawSettings& s)
    : vehicle_(&vehicle), settings_(s) {
  const std::string err = validate(s);
  if (!err.empty()) throw std::invalid_argument(err);
  family_ = s.family.empty() ? defaultRecoveryFamily() : s.family;
  thrusting_.reserve(family_.size());
  coasting_.reserve(family_.size());
  for (const RecoveryLawGains& g : family_) {
    thrusting_.emplace_back(vehicle, AllocationMethod::kPrioritized,
                            rawWeights(vehicle, 1.0, g.yaw_weight));
    coasting_.emplace_back(vehicle, AllocationMethod::kPrioritized,
                           rawWeights(vehicle, 0.05, g.yaw_weight));
  }
  const AllocationMatrix& A = vehicle.allocation();
  const double f_max = vehicle.params().f_max_N;
  for (int j = 0; j < 3; ++j) {
    double pos = 0.0;
    for (int i = 0; i < vehicle.rotorCount(); ++i) pos += std::max(0.0, A(j + 1, i));
    M_max_(j) = pos * f_max;
  }
  const Mat3& J = vehicle.inertia();
  alpha_max_ = std::min(std::min(M_max_(0), M_max_(1)) / std::max(J(0, 0), J(1, 1)), 200.0);
}

RotorVec RecoveryLaw::commandFromUp(int law, const Vec3& u, const Vec3& w, double v_z,
                                     bool* long_way) {
  const std::size_t l = static_cast<std::size_t>(law);
  const RecoveryLawGains& g = family_[l];
  const Vec3 e(-u.y(), u.x(), 0.0);  // e3 x u: turning about it brings b3 to u
  const double en = e.norm();
  const double theta = std::atan2(en, u.z());
  // Exactly upside down any horizontal axis will do: roll (smallest inertia on the Firefly).
  const Vec3 axis = en > 1e-9 ? Vec3(e / en) : Vec3::UnitX();
  double rate = std::min(g.kp_per_s * theta, std::sqrt(2.0 * g.rate_fraction * alpha_max_ * theta));
  if (g.cancel_gyroscopic)
    rate = std::min(rate, g.rate_fraction * alpha_max_ / std::max(std::abs(w.z()), 1e-3));
  Vec3 w_des = rate * axis;
  // The long way: below the horizon and turning away from up, carry the turn on past its
  // lowest point; once that ends, never again in this flight of the law.
  if (g.long_way_gain > 0.0 && *long_way) {
    if (u.z() < 0.0 && w.dot(axis) < 0.0)
      w_des = g.long_way_gain * Vec3(w.x(), w.y(), 0.0);
    else
      *long_way = false;
  }
  const Mat3& J = vehicle_->inertia();
  Vec3 M = g.cancel_gyroscopic
               ? Vec3(J * (g.kd_per_s * (w_des - w) - w.cross(w_des)) + w.cross(J * w))
               : Vec3(g.kd_per_s * (J * (w_des - w)));
  M = M.cwiseMax(-M_max_).cwiseMin(M_max_);
  const int n = vehicle_->rotorCount();
  const double f_max = vehicle_->params().f_max_N;
  const double T =
      u.z() > 0.2
          ? std::clamp(vehicle_->mass() * (kGravity - g.kv_per_s * v_z) / u.z(), 0.0, n * f_max)
          : 0.0;
  return (T > 0.0 ? thrusting_[l] : coasting_[l]).allocate(Vec4(T, M.x(), M.y(), M.z()));
}

RotorVec RecoveryLaw::command(int law, const Mat3& R, const Vec3& omega_B, double v_z,
                              bool* long_way) {
  if (law < 0 || law >= familySize() || !R.allFinite() || !omega_B.allFinite() ||
      !std::isfinite(v_z)) {
    // Never expected (the caller checks); the bounded, moment-free hover share.
    return vehicle_->fMin().cwiseMax(
        RotorVec::Constant(vehicle_->rotorCount(), vehicle_->hoverThrustPerRotor())
            .cwiseMin(vehicle_->fMax()));
  }
  bool unused = false;  // a null latch: the short way
  return commandFromUp(law, R.transpose() * Vec3::UnitZ(), omega_B, v_z,
                       long_way != nullptr ? long_way : &unused);
}

RecoveryPrediction RecoveryLaw::predict(int law, const Mat3& R, const Vec3& omega_B, double v_z,
                                        const RotorVec& f_now, double give_up_loss_m,
                                        bool long_way) {
  RecoveryPrediction out;
  if (law < 0 || law >= familySize() || !R.allFinite() || !omega_B.allFinite() ||
      !std::isfinite(v_z) || !f_now.allFinite() || f_now.size() != vehicle_->rotorCount())
    return out;
  const VehicleParams& p = vehicle_->params();
  const double dt = settings_.rollout_step_s;
  const int sub = std::max(1, static_cast<int>(std::ceil(dt / 0.001 - 1e-9)));
  const double h = dt / sub;
  const double eu = p.motor_tau_up_s > 0.0 ? std::exp(-h / p.motor_tau_up_s) : 0.0;
  const double ed = p.motor_tau_down_s > 0.0 ? std::exp(-h / p.motor_tau_down_s) : 0.0;
  const Mat3& J = vehicle_->inertia();
  const Mat3& J_inv = vehicle_->inertiaInverse();
  const Mat3xU Am = vehicle_->momentAllocation();
  const double m = vehicle_->mass();
  const double cos_exit = std::cos(settings_.exit_tilt_rad);
  Vec3 u = R.transpose() * Vec3::UnitZ();
  Vec3 w = omega_B;
  RotorVec f = f_now;
  double z = 0.0, vz = v_z, z_low = 0.0;
  const int steps = static_cast<int>(std::ceil(settings_.rollout_s / dt - 1e-9));
  for (int k = 0; k < steps; ++k) {
    const RotorVec cmd = commandFromUp(law, u, w, vz, &long_way);
    for (int s = 0; s < sub; ++s) {
      for (int i = 0; i < f.size(); ++i) f(i) = cmd(i) + (f(i) - cmd(i)) * (cmd(i) > f(i) ? eu : ed);
      w += h * (J_inv * (Am * f - w.cross(J * w)));
      // R <- R exp(h w^)  =>  u = R^T e3 <- exp(-h w^) u (Rodrigues).
      const Vec3 phi = h * w;
      const double th = phi.norm();
      if (th > 1e-12) {
        const Vec3 k_axis = phi / th;
        u = u * std::cos(th) - std::sin(th) * k_axis.cross(u) +
            (1.0 - std::cos(th)) * k_axis.dot(u) * k_axis;
      }
      vz += h * (f.sum() * u.z() / m - kGravity);
      z += h * vz;
      z_low = std::min(z_low, z);
    }
    if (!(u.allFinite() && w.allFinite() && std::isfinite(z)) || -z_low > give_up_loss_m)
      return out;
    // Level and (as good as) no longer sinking: the vertical loop is overdamped, so v_z creeps
    // up to zero from below; what is left to sink at kLevelSinkRate is under a millimetre.
    if (u.z() >= cos_exit && vz >= -kLevelSinkRate) {
      out.law = law;
      out.loss_m = -z_low;
      out.time_s = (k + 1) * dt;
      return out;
    }
  }
  return out;
}

bool RecoveryLaw::consider(int law, const Mat3& R, const Vec3& omega_B, double v_z,
                           const RotorVec& f_now, double lost_m, double give_up_loss_m,
                           RecoveryPrediction* best, bool long_way) {
  // A rollout that has lost more than the best so far cannot win: stopped there.
  const double bound =
      (best->law >= 0 ? std::min(give_up_loss_m, best->loss_m) : give_up_loss_m) - lost_m;
  if (!(bound > 0.0)) return false;
  RecoveryPrediction p = predict(law, R, omega_B, v_z, f_now, bound, long_way);
  if (p.law >= 0) {
    p.loss_m += lost_m;
    if (best->law < 0 || p.loss_m < best->loss_m) *best = p;
  }
  return true;
}

RecoveryPrediction RecoveryLaw::choose(const Mat3& R, const Vec3& omega_B, double v_z,
                                       const RotorVec& f_now, double give_up_loss_m) {
  RecoveryPrediction best;
  for (int l = 0; l < familySize(); ++l) {
    if (!consider(l, R, omega_B, v_z, f_now, 0.0, give_up_loss_m, &best)) break;
  }
  return best;
}

}  // namespace so3nmpc::nmpc
