#include "so3nmpc/qp/ocp_qp_solver.hpp"

#include <stdexcept>

#include "so3nmpc/qp/condensing_solver.hpp"
#include "so3nmpc/qp/riccati_solver.hpp"

namespace so3nmpc::qp {

std::unique_ptr<OcpQpSolver> makeOcpQpSolver(const std::string& name, const OcpQpDims& dims) {
  if (name == "condensing") return std::make_unique<CondensingSolver>(dims);
  if (name == "riccati") return std::make_unique<RiccatiSolver>(dims);
  throw std::invalid_argument("unknown OcpQp solver '" + name +
                              "' (expected \"condensing\" or \"riccati\")");
}

}  // namespace so3nmpc::qp
