// Crouch-Grossman order 3 on X = [vec(R); omega].
//
// The omega equation does not involve R, so the omega stages are a plain explicit RK with the
// CG3 tableau, and the rotation update is R+ = R E1 E2 E3 with E_j = exp(h b_j omega_j^). The
// intermediate stage rotations R exp(h a_21 omega_1^) ... of the general method are not formed:
// the rotation vector field R omega^ is evaluated through omega_j alone.
//
// Sensitivities. R+ = R P is linear in R's entries: column j of R+ is sum_i P(i,j) b_i. With
// L_j = E1..E_{j-1} and U_j = E_{j+1}..E3,
//   dR+ = R sum_j L_j dE_j U_j,   dE_j = sum_k (dE_j/dphi_k) dphi_j(k),   phi_j = h b_j omega_j,
// and d omega_j follows the RK stage recursion d k_j = G(omega_j) d omega_j + J^-1 M_f df.
#include <Eigen/Geometry>  // Vector3::cross
#include <array>

#include "so3nmpc/integrator/attitude_integrator.hpp"
#include "so3nmpc/integrator/crouch_grossman3.hpp"
#include "so3nmpc/integrator/exp_map.hpp"
#include "so3nmpc/model/attitude_dynamics.hpp"

namespace so3nmpc {

namespace {
using Mat9 = Eigen::Matrix<double, 9, 9>;
using Mat9x3 = Eigen::Matrix<double, 9, 3>;
using Mat9xU = Eigen::Matrix<double, 9, Eigen::Dynamic, 0, 9, kMaxRotors>;
constexpr std::array<double, 3> kB = {cg3::kB1, cg3::kB2, cg3::kB3};
}  // namespace

void AttitudeIntegrator::crouchGrossman3(const Vec12& x, const Vec3& u, double h, Vec12* x_next,
                                         Mat12* A, Mat12xU* B) const {
  const Vehicle& v = *vehicle_;
  const Mat3& J = v.inertia();
  const Mat3& J_inv = v.inertiaInverse();
  const auto accel = [&](const Vec3& w) -> Vec3 { return u - J_inv * w.cross(J * w); };

  const Mat3 R0 = attitudeOf(x);
  const Vec3 w0 = rateOf(x);
  std::array<Vec3, 3> w, k;
  w[0] = w0;
  k[0] = accel(w[0]);
  w[1] = w0 + (h * cg3::kA21) * k[0];
  k[1] = accel(w[1]);
  w[2] = w0 + h * (cg3::kA31 * k[0] + cg3::kA32 * k[1]);
  k[2] = accel(w[2]);

  const bool sens = A != nullptr || B != nullptr;
  std::array<Mat3, 3> E;
  std::array<std::array<Mat3, 3>, 3> dE;
  for (std::size_t j = 0; j < 3; ++j) {
    expMap((h * kB[j]) * w[j], settings_.exp, &E[j], sens ? &dE[j] : nullptr);
  }
  const Mat3 E23 = E[1] * E[2];
  const Mat3 P = E[0] * E23;
  const Mat3 R1 = R0 * P;
  x_next->head<9>() = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(R1.data());
  x_next->tail<3>() = w0 + h * (kB[0] * k[0] + kB[1] * k[1] + kB[2] * k[2]);
  if (!sens) return;

  // Rate stages: S_j = d omega_j / d omega0, F_j = d omega_j / d f; Dw/Df the same for k_j.
  const int n = v.rotorCount();
  const Mat3xU& Mf = rate_input_;
  std::array<Mat3, 3> S, Dw;
  std::array<Mat3xU, 3> F, Df;
  S[0].setIdentity();
  F[0].setZero(3, n);
  Dw[0] = angularAccelerationRateJacobian(v, w[0]);
  Df[0] = Mf;
  S[1] = Mat3::Identity() + (h * cg3::kA21) * Dw[0];
  F[1] = (h * cg3::kA21) * Df[0];
  const Mat3 G1 = angularAccelerationRateJacobian(v, w[1]);
  Dw[1] = G1 * S[1];
  Df[1] = G1 * F[1] + Mf;
  S[2] = Mat3::Identity() + h * (cg3::kA31 * Dw[0] + cg3::kA32 * Dw[1]);
  F[2] = h * (cg3::kA31 * Df[0] + cg3::kA32 * Df[1]);
  const Mat3 G2 = angularAccelerationRateJacobian(v, w[2]);
  Dw[2] = G2 * S[2];
  Df[2] = G2 * F[2] + Mf;

  // T(:, 3j+k) = vec(R0 L_j dE_j/dphi_k U_j); V stacks d phi_j = h b_j (S_j, F_j).
  const std::array<Mat3, 3> left = {R0, R0 * E[0], R0 * E[0] * E[1]};
  const std::array<Mat3, 3> right = {E23, E[2], Mat3::Identity()};
  Mat9 T;
  Mat9x3 Vw;
  Mat9xU Vf(9, n);
  for (std::size_t j = 0; j < 3; ++j) {
    for (std::size_t c = 0; c < 3; ++c) {
      const Mat3 Tjk = left[j] * dE[j][c] * right[j];
      T.col(static_cast<Eigen::Index>(3 * j + c)) =
          Eigen::Map<const Eigen::Matrix<double, 9, 1>>(Tjk.data());
    }
    const auto row = static_cast<Eigen::Index>(3 * j);
    Vw.middleRows<3>(row) = (h * kB[j]) * S[j];
    Vf.middleRows<3>(row) = (h * kB[j]) * F[j];
  }

  if (A) {
    A->setZero();
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i) A->block<3, 3>(3 * j, 3 * i).diagonal().setConstant(P(i, j));
    A->block<9, 3>(0, 9) = T * Vw;
    A->block<3, 3>(9, 9) = Mat3::Identity() + h * (kB[0] * Dw[0] + kB[1] * Dw[1] + kB[2] * Dw[2]);
  }
  if (B) {
    B->resize(12, n);
    B->topRows<9>() = T * Vf;
    B->bottomRows<3>() = h * (kB[0] * Df[0] + kB[1] * Df[1] + kB[2] * Df[2]);
  }
}

}  // namespace so3nmpc
