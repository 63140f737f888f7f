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
    // Product rule on K + K^2/2 + K^3/6 with G = dK/dphi_k = e_k^, simplified with
    // G K + K G = e_k phi^T + phi e_k^T - 2 phi_k I and K G K = -phi_k K:
    //   dE/dphi_k = (1 - t^2/6) G - (phi_k/3) K + (e_k phi^T + phi e_k^T)/2 - phi_k I.
    const double t2 = phi.squaredNorm();
    for (int k = 0; k < 3; ++k) {
      Mat3 D = (1.0 - t2 / 6.0) * so3::hat(Vec3::Unit(k)) - (phi(k) / 3.0) * K;
      D.row(k) += 0.5 * phi.transpose();
      D.col(k) += 0.5 * phi;
      D.diagonal().array() -= phi(k);
      (*dE)[static_cast<std::size_t>(k)] = D;
    }
  }
}

}  // namespace so3nmpc
