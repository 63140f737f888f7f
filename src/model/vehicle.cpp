#include "so3nmpc/model/vehicle.hpp"

#include <Eigen/LU>
#include <stdexcept>

namespace so3nmpc {

Vehicle::Vehicle(const VehicleParams& p) : params_(p), n_(p.rotorCount()) {
  const std::string err = validate(p);
  if (!err.empty()) throw std::invalid_argument("vehicle '" + p.name + "': " + err);
  J_ = p.inertia_kgm2;
  J_inv_ = J_.inverse();
  A_.resize(4, n_);
  for (int i = 0; i < n_; ++i) {
    const RotorParams& r = p.rotors[static_cast<std::size_t>(i)];
    // Thrust f e3 at r gives moment r x (f e3) = f [r_y, -r_x, 0]; the drag torque is
    // -spin * k_m * f about b3 (a CCW rotor pushes the body clockwise).
    A_(0, i) = 1.0;
    A_(1, i) = r.position_B.y();
    A_(2, i) = -r.position_B.x();
    A_(3, i) = -static_cast<double>(static_cast<int>(r.spin)) * p.moment_constant_m;
  }
  for (int i = 0; i < n_; ++i) {
    const Vec3 mirror = -p.rotors[static_cast<std::size_t>(i)].position_B;
    int best = i;
    double best_d = 1e300;
    for (int j = 0; j < n_; ++j) {
      if (j == i) continue;
      const double d = (p.rotors[static_cast<std::size_t>(j)].position_B - mirror).norm();
      if (d < best_d) {
        best_d = d;
        best = j;
      }
    }
    opposite_[static_cast<std::size_t>(i)] = best;
  }
}

}  // namespace so3nmpc
