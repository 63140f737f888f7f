#pragma once
// The interface every structured-QP solver offers the NMPC, split like an RTI step:
// prepare() does all work that does not depend on the measured state x0 (condensing,
// factorisations), solve() is the cheap feedback phase once x0 is known.
#include <Eigen/Core>
#include <memory>
#include <string>

#include "so3nmpc/qp/ocp_qp.hpp"

namespace so3nmpc::qp {

/// Solves OcpQp instances of one fixed layout with x_0 fixed to a given value.
class OcpQpSolver {
 public:
  virtual ~OcpQpSolver() = default;

  /// Takes in the problem data (the solver keeps a reference: qp must outlive the next solve()).
  /// Throws std::invalid_argument when qp's layout differs from the solver's dims (a programming
  /// error); non-finite data, negative weights or crossing bounds are reported by solve().
  /// Never allocates.
  virtual void prepare(const OcpQp& qp) = 0;

  /// Solves the prepared QP for initial state x0 and writes the result (sol must have the
  /// solver's dims). Returns sol->status: kInvalidInput for non-finite x0/data, a wrong x0 or
  /// solution size, or no prior prepare(); kInfeasible for crossing hard bounds (both found
  /// before solving: only status and iterations are written) or an infeasible hard row set;
  /// kIterationLimit when the budget ran out. In the last two cases sol holds the solver's last
  /// iterate with inputs clamped into their bounds and states simulated from x0.
  /// Never allocates.
  virtual QpStatus solve(const Eigen::Ref<const Eigen::VectorXd>& x0, OcpQpSolution* sol) = 0;

  /// Forgets the previous solution so the next solve() starts cold.
  virtual void resetWarmStart() = 0;

  /// "condensing" or "riccati".
  virtual const char* name() const = 0;
};

/// Creates a solver by name ("condensing" | "riccati") with default settings.
/// Throws std::invalid_argument naming the bad name, or for unusable dims.
std::unique_ptr<OcpQpSolver> makeOcpQpSolver(const std::string& name, const OcpQpDims& dims);

}  // namespace so3nmpc::qp
