#pragma once
// Algebraic Riccati equations and the LQR gains they give, for the small systems of the outer
// loop (a few states per axis). Setup-time code: dynamic Eigen matrices, exceptions on bad input.
//
// Continuous (CARE):  A^T X + X A - X B R^-1 B^T X + Q = 0,          K = R^-1 B^T X,
// Discrete   (DARE):  X = A^T X A - A^T X B (R + B^T X B)^-1 B^T X A + Q,
//                                                                    K = (R + B^T X B)^-1 B^T X A.
// Both are solved by the structure-preserving doubling algorithm (SDA, Chu, Fan & Lin 2005): the
// DARE directly, the CARE after a Cayley transform of its Hamiltonian into the same symplectic form.
// It needs no stabilising initial gain (unlike Newton-Kleinman) and converges quadratically.
// The control law is u = -K x; the closed loop A - B K (or A - B K discrete) is stable.
#include <Eigen/Core>

namespace so3nmpc {

/// Stabilising solution X (symmetric, positive semi-definite) and the optimal gain K.
struct LqrSolution {
  Eigen::MatrixXd X;  ///< n x n Riccati solution
  Eigen::MatrixXd K;  ///< m x n gain of u = -K x
  int iterations = 0; ///< doubling steps taken
};

/// Solves the CARE for (A, B, Q, R).
///
/// Throws std::invalid_argument naming the problem when: dimensions disagree; Q is not symmetric
/// positive semi-definite; R is not symmetric positive definite; (A, B) is not stabilisable; or
/// (Q, A) is not detectable (a mode that costs nothing and does not decay has no stabilising
/// optimum). Throws std::runtime_error if the iteration does not converge.
LqrSolution solveContinuousLqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                               const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R);

/// Solves the DARE for (A, B, Q, R); same checks as solveContinuousLqr with "stable" meaning
/// inside the unit circle.
LqrSolution solveDiscreteLqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                             const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R);

/// Largest absolute entry of A^T X + X A - X B R^-1 B^T X + Q.
double continuousRiccatiResidual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                 const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                                 const Eigen::MatrixXd& X);

/// Largest absolute entry of A^T X A - A^T X B (R + B^T X B)^-1 B^T X A + Q - X.
double discreteRiccatiResidual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                               const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                               const Eigen::MatrixXd& X);

}  // namespace so3nmpc
