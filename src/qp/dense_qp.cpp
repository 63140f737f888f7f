#include "so3nmpc/qp/dense_qp.hpp"

#include <limits>
#include <stdexcept>
#include <string>

namespace so3nmpc::qp {

namespace {
int checkedSize(int n, int min, const char* name) {
  if (n < min) {
    throw std::invalid_argument(std::string("DenseQp: ") + name + " = " + std::to_string(n) +
                                " must be >= " + std::to_string(min));
  }
  return n;
}
}  // namespace

DenseQp::DenseQp(int nv, int nc)
    : H(Eigen::MatrixXd::Zero(checkedSize(nv, 1, "nv"), nv)),
      g(Eigen::VectorXd::Zero(nv)),
      A(Eigen::MatrixXd::Zero(checkedSize(nc, 0, "nc"), nv)),
      lb(Eigen::VectorXd::Constant(nv, -std::numeric_limits<double>::infinity())),
      ub(Eigen::VectorXd::Constant(nv, std::numeric_limits<double>::infinity())),
      lbA(Eigen::VectorXd::Constant(nc, -std::numeric_limits<double>::infinity())),
      ubA(Eigen::VectorXd::Constant(nc, std::numeric_limits<double>::infinity())),
      nv_(nv),
      nc_(nc) {}

const char* toString(QpStatus s) {
  switch (s) {
    case QpStatus::kSolved: return "solved";
    case QpStatus::kInfeasible: return "infeasible";
    case QpStatus::kIterationLimit: return "iteration_limit";
    case QpStatus::kInvalidInput: return "invalid_input";
  }
  return "unknown";
}

}  // namespace so3nmpc::qp
