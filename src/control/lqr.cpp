#include "so3nmpc/control/lqr.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <complex>
#include <sstream>
#include <stdexcept>
#include <string>

namespace so3nmpc {
namespace {

using Eigen::MatrixXd;
using CMatrix = Eigen::MatrixXcd;

enum class Time { kContinuous, kDiscrete };

std::string shape(const MatrixXd& M) {
  std::ostringstream s;
  s << M.rows() << "x" << M.cols();
  return s.str();
}

double scaleOf(const MatrixXd& M) { return M.size() == 0 ? 0.0 : M.cwiseAbs().maxCoeff(); }

/// Is the eigenvalue one that the closed loop must move (or that the cost must see)?
/// The margin is generous because a defective eigenvalue (a chain of integrators) is computed
/// only to about eps^(1/k); checking a few extra, barely-stable modes is harmless.
bool needsControl(std::complex<double> lambda, Time time, double a_scale) {
  if (time == Time::kContinuous) return lambda.real() >= -1e-4 * std::max(1.0, a_scale);
  return std::abs(lambda) >= 1.0 - 1e-4;
}

/// Smallest singular value of M, relative to its largest entry.
double relativeRankGap(const CMatrix& M) {
  Eigen::JacobiSVD<CMatrix> svd(M);
  const double big = M.cwiseAbs().maxCoeff();
  const auto& s = svd.singularValues();
  return big > 0.0 ? s(s.size() - 1) / big : 0.0;
}

void validate(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R,
              Time time) {
  const Eigen::Index n = A.rows();
  const Eigen::Index m = B.cols();
  if (n == 0 || A.cols() != n)
    throw std::invalid_argument("LQR: A must be square and non-empty, got " + shape(A));
  if (B.rows() != n || m == 0)
    throw std::invalid_argument("LQR: B must have " + std::to_string(n) +
                                " rows and at least one column, got " + shape(B));
  if (Q.rows() != n || Q.cols() != n)
    throw std::invalid_argument("LQR: Q must be " + std::to_string(n) + "x" + std::to_string(n) +
                                ", got " + shape(Q));
  if (R.rows() != m || R.cols() != m)
    throw std::invalid_argument("LQR: R must be " + std::to_string(m) + "x" + std::to_string(m) +
                                ", got " + shape(R));
  if (!A.allFinite() || !B.allFinite() || !Q.allFinite() || !R.allFinite())
    throw std::invalid_argument("LQR: A, B, Q and R must be finite");
  const double tol_sym = 1e-12;
  if ((Q - Q.transpose()).cwiseAbs().maxCoeff() > tol_sym * std::max(1.0, scaleOf(Q)))
    throw std::invalid_argument("LQR: Q must be symmetric");
  if ((R - R.transpose()).cwiseAbs().maxCoeff() > tol_sym * std::max(1.0, scaleOf(R)))
    throw std::invalid_argument("LQR: R must be symmetric");
  {
    Eigen::SelfAdjointEigenSolver<MatrixXd> es(R);
    const double lmin = es.eigenvalues().minCoeff();
    if (!(lmin > 1e-14 * std::max(1.0, scaleOf(R)))) {
      std::ostringstream e;
      e << "LQR: R must be positive definite, its smallest eigenvalue is " << lmin;
      throw std::invalid_argument(e.str());
    }
  }
  {
    Eigen::SelfAdjointEigenSolver<MatrixXd> es(Q);
    const double lmin = es.eigenvalues().minCoeff();
    if (lmin < -1e-12 * std::max(1.0, scaleOf(Q))) {
      std::ostringstream e;
      e << "LQR: Q must be positive semi-definite, its smallest eigenvalue is " << lmin;
      throw std::invalid_argument(e.str());
    }
  }
  // Popov-Belevitch-Hautus tests on every mode that is not safely stable.
  Eigen::EigenSolver<MatrixXd> eig(A, false);
  const Eigen::VectorXcd lambdas = eig.eigenvalues();
  const double a_scale = scaleOf(A);
  const double rank_tol = 1e-9;
  for (Eigen::Index k = 0; k < n; ++k) {
    const std::complex<double> l = lambdas(k);
    if (!needsControl(l, time, a_scale)) continue;
    const CMatrix AmL = A.cast<std::complex<double>>() - l * CMatrix::Identity(n, n);
    CMatrix ctrb(n, n + m);
    ctrb << AmL, B.cast<std::complex<double>>();
    if (relativeRankGap(ctrb) < rank_tol) {
      std::ostringstream e;
      e << "LQR: (A, B) is not stabilisable: the mode with eigenvalue " << l.real()
        << (l.imag() >= 0 ? "+" : "") << l.imag() << "i cannot be moved by B";
      throw std::invalid_argument(e.str());
    }
    CMatrix obsv(2 * n, n);
    obsv << AmL, Q.cast<std::complex<double>>();
    if (relativeRankGap(obsv) < rank_tol) {
      std::ostringstream e;
      e << "LQR: (Q, A) is not detectable: the mode with eigenvalue " << l.real()
        << (l.imag() >= 0 ? "+" : "") << l.imag()
        << "i is not penalised by Q, so no stabilising optimum exists (raise its weight)";
      throw std::invalid_argument(e.str());
    }
  }
}

/// Doubling on X = A^T X (I + G X)^-1 A + H; returns H_k -> X and the step count.
MatrixXd doubling(MatrixXd Ak, MatrixXd Gk, MatrixXd Hk, int* iterations) {
  const Eigen::Index n = Ak.rows();
  const MatrixXd I = MatrixXd::Identity(n, n);
  constexpr int kMaxIterations = 100;
  for (int k = 1; k <= kMaxIterations; ++k) {
    const Eigen::PartialPivLU<MatrixXd> W(I + Gk * Hk);
    const MatrixXd WiA = W.solve(Ak);                 // (I + G H)^-1 A
    const MatrixXd WiG = W.solve(Gk);                 // (I + G H)^-1 G
    const MatrixXd Hn = Hk + Ak.transpose() * Hk * WiA;
    const MatrixXd Gn = Gk + Ak * WiG * Ak.transpose();
    const MatrixXd An = Ak * WiA;
    if (!Hn.allFinite()) throw std::runtime_error("LQR: doubling iteration diverged");
    const double change = (Hn - Hk).cwiseAbs().maxCoeff();
    Hk = 0.5 * (Hn + Hn.transpose());
    Gk = 0.5 * (Gn + Gn.transpose());
    Ak = An;
    if (change <= 1e-14 * std::max(1.0, scaleOf(Hk))) {
      *iterations = k;
      return Hk;
    }
  }
  throw std::runtime_error("LQR: doubling iteration did not converge in 100 steps");
}

void checkClosedLoop(const MatrixXd& Acl, Time time) {
  Eigen::EigenSolver<MatrixXd> eig(Acl, false);
  for (Eigen::Index k = 0; k < Acl.rows(); ++k) {
    const std::complex<double> l = eig.eigenvalues()(k);
    const bool stable = time == Time::kContinuous ? l.real() < 0.0 : std::abs(l) < 1.0;
    if (!stable) {
      std::ostringstream e;
      e << "LQR: solution does not stabilise the loop (closed-loop eigenvalue " << l.real()
        << (l.imag() >= 0 ? "+" : "") << l.imag() << "i)";
      throw std::runtime_error(e.str());
    }
  }
}

}  // namespace

LqrSolution solveDiscreteLqr(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q,
                             const MatrixXd& R) {
  validate(A, B, Q, R, Time::kDiscrete);
  LqrSolution s;
  const MatrixXd G = B * R.llt().solve(B.transpose());
  s.X = doubling(A, G, Q, &s.iterations);
  s.K = (R + B.transpose() * s.X * B).llt().solve(B.transpose() * s.X * A);
  const double res = discreteRiccatiResidual(A, B, Q, R, s.X);
  if (!(res <= 1e-8 * std::max(1.0, scaleOf(s.X))))
    throw std::runtime_error("LQR: DARE residual " + std::to_string(res) + " too large");
  checkClosedLoop(A - B * s.K, Time::kDiscrete);
  return s;
}

LqrSolution solveContinuousLqr(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q,
                               const MatrixXd& R) {
  validate(A, B, Q, R, Time::kContinuous);
  const Eigen::Index n = A.rows();
  const MatrixXd I = MatrixXd::Identity(n, n);
  const MatrixXd G = B * R.llt().solve(B.transpose());
  // Cayley transform (H - g I)^-1 (H + g I) of the Hamiltonian maps its stable half-plane into
  // the unit disc; written in the doubling algorithm's symplectic form it reads
  //   A_g = A - g I,  W = A_g^T + Q A_g^-1 G,  V = A_g + G A_g^-T Q,
  //   A0 = I + 2g V^-1,  G0 = 2g A_g^-1 G W^-1,  H0 = 2g W^-1 Q A_g^-1.
  // g only has to keep A_g and W invertible; a value near the size of the Hamiltonian's
  // eigenvalues converges fastest, and it is nudged if it lands on an eigenvalue of A.
  double g = std::max({1.0, scaleOf(A), std::sqrt(scaleOf(G) * scaleOf(Q))});
  for (int attempt = 0; attempt < 8; ++attempt, g *= 1.618) {
    const MatrixXd Ag = A - g * I;
    const Eigen::PartialPivLU<MatrixXd> Ag_lu(Ag);
    if (!(std::abs(Ag.determinant()) > 1e-12 * std::pow(g, static_cast<double>(n)))) continue;
    const MatrixXd AgInvG = Ag_lu.solve(G);
    const MatrixXd AgInvT_Q = Ag_lu.transpose().solve(Q);
    const MatrixXd W = Ag.transpose() + Q * AgInvG;
    const MatrixXd V = Ag + G * AgInvT_Q;
    const Eigen::PartialPivLU<MatrixXd> W_lu(W), V_lu(V);
    if (!(std::abs(W.determinant()) > 1e-12 * std::pow(g, static_cast<double>(n)))) continue;
    const MatrixXd A0 = I + 2.0 * g * V_lu.inverse();
    const MatrixXd G0 = 2.0 * g * AgInvG * W_lu.inverse();
    const MatrixXd H0 = 2.0 * g * W_lu.solve(Q * Ag_lu.inverse());
    LqrSolution s;
    s.X = doubling(A0, 0.5 * (G0 + G0.transpose()), 0.5 * (H0 + H0.transpose()), &s.iterations);
    s.K = R.llt().solve(B.transpose() * s.X);
    const double res = continuousRiccatiResidual(A, B, Q, R, s.X);
    const double scale = std::max({1.0, scaleOf(Q), scaleOf(s.X) * scaleOf(A)});
    if (!(res <= 1e-8 * scale))
      throw std::runtime_error("LQR: CARE residual " + std::to_string(res) + " too large");
    checkClosedLoop(A - B * s.K, Time::kContinuous);
    return s;
  }
  throw std::runtime_error("LQR: no usable Cayley shift found for the CARE");
}

double continuousRiccatiResidual(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q,
                                 const MatrixXd& R, const MatrixXd& X) {
  const MatrixXd XB = X * B;
  const MatrixXd res =
      A.transpose() * X + X * A - XB * R.llt().solve(XB.transpose()) + Q;
  return res.cwiseAbs().maxCoeff();
}

double discreteRiccatiResidual(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q,
                               const MatrixXd& R, const MatrixXd& X) {
  const MatrixXd BtXA = B.transpose() * X * A;
  const MatrixXd S = R + B.transpose() * X * B;
  const MatrixXd res =
      A.transpose() * X * A - BtXA.transpose() * S.llt().solve(BtXA) + Q - X;
  return res.cwiseAbs().maxCoeff();
}

}  // namespace so3nmpc
