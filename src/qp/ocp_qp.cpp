#include "so3nmpc/qp/ocp_qp.hpp"

#include <limits>
#include <stdexcept>
#include <string>

namespace so3nmpc::qp {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

int OcpQpDims::ngTotal() const {
  int total = 0;
  for (int n : ng) total += n;
  return total;
}

void OcpQpDims::validate() const {
  if (N < 1) throw std::invalid_argument("OcpQpDims.N must be >= 1, got " + std::to_string(N));
  if (nx < 1) throw std::invalid_argument("OcpQpDims.nx must be >= 1, got " + std::to_string(nx));
  if (nu < 1) throw std::invalid_argument("OcpQpDims.nu must be >= 1, got " + std::to_string(nu));
  if (static_cast<int>(ng.size()) != N + 1) {
    throw std::invalid_argument("OcpQpDims.ng must have N+1 = " + std::to_string(N + 1) +
                                " entries, got " + std::to_string(ng.size()));
  }
  for (int k = 0; k <= N; ++k) {
    if (ng[k] < 0) {
      throw std::invalid_argument("OcpQpDims.ng[" + std::to_string(k) + "] must be >= 0, got " +
                                  std::to_string(ng[k]));
    }
  }
}

bool operator==(const OcpQpDims& a, const OcpQpDims& b) {
  return a.N == b.N && a.nx == b.nx && a.nu == b.nu && a.ng == b.ng;
}

OcpQp::OcpQp(const OcpQpDims& d) : dims(d) {
  dims.validate();
  const int N = d.N, nx = d.nx, nu = d.nu;
  A.assign(N, Eigen::MatrixXd::Zero(nx, nx));
  B.assign(N, Eigen::MatrixXd::Zero(nx, nu));
  b.assign(N, Eigen::VectorXd::Zero(nx));
  Q.assign(N + 1, Eigen::MatrixXd::Zero(nx, nx));
  S.assign(N + 1, Eigen::MatrixXd::Zero(nu, nx));
  R.assign(N + 1, Eigen::MatrixXd::Zero(nu, nu));
  q.assign(N + 1, Eigen::VectorXd::Zero(nx));
  r.assign(N + 1, Eigen::VectorXd::Zero(nu));
  lbu.assign(N, Eigen::VectorXd::Constant(nu, -kInf));
  ubu.assign(N, Eigen::VectorXd::Constant(nu, kInf));
  C.resize(N + 1);
  D.resize(N + 1);
  lg.resize(N + 1);
  ug.resize(N + 1);
  l1.resize(N + 1);
  l2.resize(N + 1);
  for (int k = 0; k <= N; ++k) {
    const int m = d.ng[k];
    C[k] = Eigen::MatrixXd::Zero(m, nx);
    D[k] = Eigen::MatrixXd::Zero(m, nu);
    lg[k] = Eigen::VectorXd::Constant(m, -kInf);
    ug[k] = Eigen::VectorXd::Constant(m, kInf);
    l1[k] = Eigen::VectorXd::Zero(m);
    l2[k] = Eigen::VectorXd::Zero(m);
  }
}

OcpQpSolution::OcpQpSolution(const OcpQpDims& d) {
  d.validate();
  x.assign(d.N + 1, Eigen::VectorXd::Zero(d.nx));
  u.assign(d.N, Eigen::VectorXd::Zero(d.nu));
  pi.assign(d.N, Eigen::VectorXd::Zero(d.nx));
  lam_u.assign(d.N, Eigen::VectorXd::Zero(d.nu));
  slack.resize(d.N + 1);
  lam_g.resize(d.N + 1);
  for (int k = 0; k <= d.N; ++k) {
    slack[k] = Eigen::VectorXd::Zero(d.ng[k]);
    lam_g[k] = Eigen::VectorXd::Zero(d.ng[k]);
  }
}

}  // namespace so3nmpc::qp
