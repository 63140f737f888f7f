#include "so3nmpc/control/reference.hpp"

#include <cmath>

#include "so3nmpc/control/flatness.hpp"

namespace so3nmpc {

Vec3 desiredBodyRate(const Vec3& T_d, const Vec3& T_d_dot, double psi_d, double psi_dot,
                     double min_thrust) {
  if (!T_d.allFinite() || !T_d_dot.allFinite() || !std::isfinite(psi_d) ||
      !std::isfinite(psi_dot)) {
    return Vec3::Zero();
  }
  // One derivation of the flatness rate in the code base: control/flatness.hpp.
  return flatAttitude(T_d, T_d_dot, psi_d, psi_dot, min_thrust).omega_d;
}

}  // namespace so3nmpc
