#include "so3nmpc/ocp/state_space.hpp"

#include "so3nmpc/lie/so3.hpp"
#include "so3nmpc/model/attitude_dynamics.hpp"

namespace so3nmpc::ocp {

const char* toString(StateSpaceKind k) {
  switch (k) {
    case StateSpaceKind::kEuclidean: return "euclidean";
    case StateSpaceKind::kTangent: return "tangent";
  }
  return "unknown";
}

Eigen::Matrix<double, 3, 9> bodyTangentOfChange(const Mat3& R) {
  // (R^T dR)_ij = b_i . db_j; vee picks (M21 - M12, M02 - M20, M10 - M01) / 2.
  Eigen::Matrix<double, 3, 9> E = Eigen::Matrix<double, 3, 9>::Zero();
  const Vec3 b1 = R.col(0), b2 = R.col(1), b3 = R.col(2);
  E.block<1, 3>(0, 3) = 0.5 * b3.transpose();
  E.block<1, 3>(0, 6) = -0.5 * b2.transpose();
  E.block<1, 3>(1, 6) = 0.5 * b1.transpose();
  E.block<1, 3>(1, 0) = -0.5 * b3.transpose();
  E.block<1, 3>(2, 0) = 0.5 * b2.transpose();
  E.block<1, 3>(2, 3) = -0.5 * b1.transpose();
  return E;
}

// ---------------------------------------------------------------------------------------------
void EuclideanStateSpace::integrate(const Vec12& x, const TangentVec& dx, Vec12* out) const {
  *out = x + dx;
}

void EuclideanStateSpace::diff(const Vec12& x0, const Vec12& x1, TangentVec* dx) const {
  *dx = x1 - x0;
}

void EuclideanStateSpace::jacobianIntegrate(const Vec12& /*x*/, const TangentVec& /*dx*/,
                                            IntegrateJacobian* J_dx) const {
  J_dx->setIdentity(kNx, kNx);
}

void EuclideanStateSpace::jacobianDiff(const Vec12& /*x0*/, const Vec12& /*x1*/, DiffJacobian* J_x0,
                                       DiffJacobian* J_x1) const {
  if (J_x0) *J_x0 = -Mat12::Identity();
  if (J_x1) J_x1->setIdentity(kNx, kNx);
}

// ---------------------------------------------------------------------------------------------
void TangentStateSpace::integrate(const Vec12& x, const TangentVec& dx, Vec12* out) const {
  const Mat3 R = attitudeOf(x) * so3::exp(dx.head<3>());
  const Vec3 w = rateOf(x) + dx.tail<3>();
  *out = packAttitude(R, w);
}

void TangentStateSpace::diff(const Vec12& x0, const Vec12& x1, TangentVec* dx) const {
  dx->resize(6);
  dx->head<3>() = so3::log(attitudeOf(x0).transpose() * attitudeOf(x1));
  dx->tail<3>() = rateOf(x1) - rateOf(x0);
}

void TangentStateSpace::jacobianIntegrate(const Vec12& x, const TangentVec& dx,
                                          IntegrateJacobian* J_dx) const {
  // R' = R exp(delta^): a change d delta moves R' by R' (Jr(delta) d delta)^.
  const Vec3 delta = dx.head<3>();
  const Mat3 Rp = attitudeOf(x) * so3::exp(delta);
  const Mat3 Jr = so3::rightJacobian(delta);
  J_dx->setZero(kNx, 6);
  for (int j = 0; j < 3; ++j) {
    const Mat3 dR = Rp * so3::hat(Jr.col(j));
    J_dx->block<9, 1>(0, j) = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(dR.data());
  }
  J_dx->block<3, 3>(9, 3).setIdentity();
}

void TangentStateSpace::jacobianDiff(const Vec12& x0, const Vec12& x1, DiffJacobian* J_x0,
                                     DiffJacobian* J_x1) const {
  const Mat3 R0 = attitudeOf(x0), R1 = attitudeOf(x1);
  const Mat3 M = R0.transpose() * R1;
  const Mat3 JrInv = so3::rightJacobianInverse(so3::log(M));
  if (J_x1) {
    // R1 <- R1 exp(eps^): log(M exp(eps^)) = phi + JrInv eps, eps = vee(R1^T dR1).
    J_x1->setZero(6, kNx);
    J_x1->block<3, 9>(0, 0) = JrInv * bodyTangentOfChange(R1);
    J_x1->block<3, 3>(3, 9).setIdentity();
  }
  if (J_x0) {
    // R0 <- R0 exp(eps^): exp(-eps^) M = M exp(-(M^T eps)^), so d phi = -JrInv M^T eps.
    J_x0->setZero(6, kNx);
    J_x0->block<3, 9>(0, 0) = -JrInv * M.transpose() * bodyTangentOfChange(R0);
    J_x0->block<3, 3>(3, 9) = -Mat3::Identity();
  }
}

std::unique_ptr<StateSpace> makeStateSpace(StateSpaceKind kind) {
  if (kind == StateSpaceKind::kTangent) return std::make_unique<TangentStateSpace>();
  return std::make_unique<EuclideanStateSpace>();
}

}  // namespace so3nmpc::ocp
