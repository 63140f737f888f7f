#pragma once
// Private to the OcpQp solvers: input checks and the solution post-processing both share, so
// both report slacks, relaxed rows and objectives by the same definition.
#include <Eigen/Core>

#include "so3nmpc/qp/ocp_qp.hpp"

namespace so3nmpc::qp::detail {

/// Outcome of the per-call data check.
enum class DataCheck {
  kOk,          ///< usable
  kInvalid,     ///< NaN/inf in matrices or gradients, NaN bounds, negative or non-finite weights
  kInfeasible,  ///< an input bound or a hard row has lower > upper
};

/// Throws std::invalid_argument naming the first member whose size does not match dims.
void checkLayout(const OcpQp& qp, const OcpQpDims& dims);

/// True when sol has the sizes of dims (a solver must not resize, i.e. allocate, it).
bool hasLayout(const OcpQpSolution& sol, const OcpQpDims& dims);

/// Scans the values of qp once; no allocation.
DataCheck checkData(const OcpQp& qp);

/// Scratch vectors for finishSolution, sized once.
struct FinishWork {
  explicit FinishWork(const OcpQpDims& dims);
  Eigen::VectorXd nx, nu, ng;
};

/// x_{k+1} = A x_k + B u_k + b_k from sol->x[0] and sol->u: the returned trajectory satisfies the
/// dynamics to rounding whatever the solver's own state iterates were.
void simulateStates(const OcpQp& qp, OcpQpSolution* sol);

/// From sol->x and sol->u: slack = row violation, max_slack, relaxed_rows (soft rows with
/// slack > slack_tolerance) and the full objective. No allocation.
void finishSolution(const OcpQp& qp, double slack_tolerance, FinishWork* work, OcpQpSolution* sol);

}  // namespace so3nmpc::qp::detail
