#include "so3nmpc/model/vehicle_params.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>
#include <sstream>

namespace so3nmpc {

std::vector<RotorParams> circularRotors(double arm_m, const std::vector<double>& angles_rad,
                                        const std::vector<Spin>& spins) {
  std::vector<RotorParams> r;
  for (std::size_t i = 0; i < angles_rad.size(); ++i) {
    RotorParams p;
    p.position_B = Vec3(arm_m * std::cos(angles_rad[i]), arm_m * std::sin(angles_rad[i]), 0.0);
    p.spin = i < spins.size() ? spins[i] : Spin::kCcw;
    r.push_back(p);
  }
  return r;
}

VehicleParams fireflyParams() {
  VehicleParams p;
  p.name = "asctec_firefly";
  p.mass_kg = 1.54;
  p.inertia_kgm2 = Vec3(0.0348, 0.0459, 0.0978).asDiagonal();
  const double d = M_PI / 180.0;
  // Rotor 1 front-left at +30 deg, numbered counter-clockwise, spins alternating (RotorS order).
  p.rotors = circularRotors(0.215, {30 * d, 90 * d, 150 * d, -150 * d, -90 * d, -30 * d},
                            {Spin::kCcw, Spin::kCw, Spin::kCcw, Spin::kCw, Spin::kCcw, Spin::kCw});
  p.thrust_constant = 6.7e-6;
  p.moment_constant_m = 0.0365;
  p.f_min_N = 0.0;
  p.f_max_N = 6.13;
  // ADIS16448 gyro range, +-1000 deg/s (RotorS Firefly IMU).
  p.omega_max_rad_s = Vec3::Constant(1000.0 * d);
  p.motor_tau_up_s = 0.0125;
  p.motor_tau_down_s = 0.025;
  p.rotor_drag_coefficient = 8.06428e-5;
  return p;
}

namespace {
bool finitePositive(double v) { return std::isfinite(v) && v > 0.0; }
bool finiteNonNegative(double v) { return std::isfinite(v) && v >= 0.0; }

// Rank of the thrust/moment map [1; y_i; x_i; spin_i k_m] (Vehicle's allocation up to row
// signs, which do not change the rank). Rows are scaled to unit max first so the small yaw row
// (k_m ~ 0.02 m) is not mistaken for round-off.
int allocationRank(const VehicleParams& p) {
  const int n = p.rotorCount();
  Eigen::Matrix<double, 4, Eigen::Dynamic, 0, 4, kMaxRotors> A(4, n);
  for (int i = 0; i < n; ++i) {
    const RotorParams& r = p.rotors[static_cast<std::size_t>(i)];
    A(0, i) = 1.0;
    A(1, i) = r.position_B.y();
    A(2, i) = r.position_B.x();
    A(3, i) = static_cast<double>(static_cast<int>(r.spin)) * p.moment_constant_m;
  }
  for (int k = 0; k < 4; ++k) {
    const double m = A.row(k).cwiseAbs().maxCoeff();
    if (m > 0.0) A.row(k) /= m;
  }
  const Eigen::JacobiSVD<Eigen::Matrix<double, 4, Eigen::Dynamic, 0, 4, kMaxRotors>> svd(A);
  const auto& sv = svd.singularValues();
  int rank = 0;
  for (Eigen::Index k = 0; k < sv.size(); ++k) rank += sv(k) > 1e-9 * sv(0) ? 1 : 0;
  return rank;
}
}  // namespace

std::string validate(const VehicleParams& p) {
  std::ostringstream e;
  if (!finitePositive(p.mass_kg)) {
    e << "mass_kg must be a positive number, got " << p.mass_kg;
    return e.str();
  }
  if (!p.inertia_kgm2.allFinite()) return "inertia_kgm2 has a non-finite entry";
  if ((p.inertia_kgm2 - p.inertia_kgm2.transpose()).cwiseAbs().maxCoeff() >
      1e-9 * p.inertia_kgm2.cwiseAbs().maxCoeff()) {
    return "inertia_kgm2 must be symmetric";
  }
  {
    Eigen::SelfAdjointEigenSolver<Mat3> es(p.inertia_kgm2);
    const double lmin = es.eigenvalues().minCoeff();
    if (!(lmin > 0.0)) {
      e << "inertia_kgm2 must be positive definite, smallest eigenvalue is " << lmin;
      return e.str();
    }
  }
  const int n = p.rotorCount();
  if (n < 4 || n > kMaxRotors) {
    e << "rotors: need 4 to " << kMaxRotors << " rotors, got " << n;
    return e.str();
  }
  for (int i = 0; i < n; ++i) {
    if (!p.rotors[static_cast<std::size_t>(i)].position_B.allFinite()) {
      e << "rotors[" << i << "].position_B is not finite";
      return e.str();
    }
  }
  if (!finitePositive(p.thrust_constant)) {
    e << "thrust_constant must be positive, got " << p.thrust_constant;
    return e.str();
  }
  if (!finiteNonNegative(p.moment_constant_m)) {
    e << "moment_constant_m must be >= 0, got " << p.moment_constant_m;
    return e.str();
  }
  if (!finiteNonNegative(p.f_min_N)) {
    e << "f_min_N must be >= 0, got " << p.f_min_N;
    return e.str();
  }
  if (!std::isfinite(p.f_max_N) || !(p.f_max_N > p.f_min_N)) {
    e << "f_max_N must be greater than f_min_N (" << p.f_min_N << "), got " << p.f_max_N;
    return e.str();
  }
  if (!(p.omega_max_rad_s.allFinite() && (p.omega_max_rad_s.array() > 0.0).all())) {
    e << "omega_max_rad_s must be three positive numbers, got [" << p.omega_max_rad_s.transpose()
      << "]";
    return e.str();
  }
  if (!finiteNonNegative(p.motor_tau_up_s)) {
    e << "motor_tau_up_s must be >= 0, got " << p.motor_tau_up_s;
    return e.str();
  }
  if (!finiteNonNegative(p.motor_tau_down_s)) {
    e << "motor_tau_down_s must be >= 0, got " << p.motor_tau_down_s;
    return e.str();
  }
  if (!finiteNonNegative(p.rotor_drag_coefficient)) {
    e << "rotor_drag_coefficient must be >= 0, got " << p.rotor_drag_coefficient;
    return e.str();
  }
  if (const int r = allocationRank(p); r < 4) {
    e << "rotors: the allocation matrix [T; M] has rank " << r
      << " < 4: these rotor positions and spins (with moment_constant_m = "
      << p.moment_constant_m << ") cannot command thrust, roll, pitch and yaw independently";
    return e.str();
  }
  if (n * p.f_max_N < p.mass_kg * kGravity) {
    e << "f_max_N: " << n << " rotors x " << p.f_max_N << " N cannot lift " << p.mass_kg << " kg";
    return e.str();
  }
  return {};
}

}  // namespace so3nmpc
