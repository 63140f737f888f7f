#pragma once
// Private to CondensingSolver: the condensing buffers and the routines that fill them.
#include <Eigen/Core>
#include <vector>

#include "ocp_qp_common.hpp"
#include "so3nmpc/qp/condensing_solver.hpp"

namespace so3nmpc::qp::detail {

/// Buffers of the condensing (all sized once) and the x0-independent build.
struct Condenser {
  explicit Condenser(const OcpQpDims& dims);

  /// Fills H, the constraint matrix, the input and slack bounds of `dense`, and g0, Gx, Cx, cg.
  void build(const OcpQp& qp, DenseQp* dense);
  /// Writes the x0-dependent gradient and row bounds into `dense`.
  void applyInitialState(const OcpQp& qp, const Eigen::Ref<const Eigen::VectorXd>& x0,
                         DenseQp* dense);

  OcpQpDims dims;
  int nU;                     ///< N nu inputs
  int ns;                     ///< one slack per general row
  std::vector<int> row0;      ///< first row of stage k among the ns rows
  Eigen::MatrixXd Gamma;      ///< (N nx) x nU; block (k-1, j) = d x_k / d u_j (zero for j >= k)
  Eigen::MatrixXd Phi;        ///< (N nx) x nx; block k-1 = d x_k / d x0
  Eigen::VectorXd c;          ///< (N nx); block k-1 = x_k at x0 = 0, u = 0
  Eigen::MatrixXd W, Wn;      ///< nx x nu: adjoint of one input column in the Hessian sweep
  Eigen::MatrixXd Hnu;        ///< nu x nu: one Hessian block (dynamic-size sweep only)
  Eigen::MatrixXd P, Pn;      ///< nx x nx: adjoint of x0 in the gradient sweep
  Eigen::VectorXd p, pn;      ///< nx: adjoint of the constant part
  Eigen::MatrixXd Gx;         ///< nU x nx: gradient in u is g0 + Gx x0
  Eigen::VectorXd g0;         ///< nU
  Eigen::MatrixXd Cx;         ///< ns x nx: row values shift by Cx x0 + cg
  Eigen::VectorXd cg;         ///< ns
  Eigen::VectorXd shift;      ///< ns, scratch for Cx x0 + cg
  Eigen::VectorXi soft;       ///< ns, 1 for soft rows (as of the last build)
};

}  // namespace so3nmpc::qp::detail
