#include "so3nmpc/integrator/exp_map.hpp"

#include "so3nmpc/lie/so3.hpp"

namespace so3nmpc {

void expMap(const Vec3& phi, ExpMethod method, Mat3* E, std::array<Mat3, 3>* dE) {
  if (method == ExpMethod::kRodrigues) {
    *E = so3::exp(phi);
    if (dE) {
      // exp(phi + d) = exp(phi) exp((Jr(phi) d)^) + O(d^2).
      const Mat3 Jr = so3::rightJacobian(phi);
      for (int k = 0; k < 3; ++k) (*dE)[static_cast<std::size_t>(k)] = *E * so3::hat(Jr.col(k));
    }
    return;
  }
  const Mat3 K = so3::hat(phi);
  const Mat3 K2 = K * K;
  *E = Mat3::Identity() + K + 0.5 * K2 + (1.0 / 6.0) * (K * K2);
  if (dE) {
    // Product rule on each power of K; G = dK/dphi_k = e_k^.
    for (int k = 0; k < 3; ++k) {
      const Mat3 G = so3::hat(Vec3::Unit(k));
      const Mat3 GK = G * K;
      const Mat3 KG = K * G;
      (*dE)[static_cast<std::size_t>(k)] =
          G + 0.5 * (GK + KG) + (1.0 / 6.0) * (GK * K + K * GK + K * KG);
    }
  }
}

}  // namespace so3nmpc
