// OcpQp data layout, the solver factory, and the independent residual/objective yardstick.
#include <gtest/gtest.h>

#include <functional>
#include <random>
#include <stdexcept>
#include <string>

#include "so3nmpc/qp/ocp_qp.hpp"
#include "so3nmpc/qp/ocp_qp_residuals.hpp"
#include "so3nmpc/qp/ocp_qp_solver.hpp"
#include "test_ocp_support.hpp"

namespace so3nmpc::qp {
namespace {

using testing::makeDims;
using testing::randn;
using testing::randomOcpQp;
using testing::solveKktDirect;

std::string messageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no exception";
}

TEST(OcpQpDims, ValidateNamesTheBadField) {
  OcpQpDims d = makeDims(4, 3, 2, 1, 1);
  EXPECT_NO_THROW(d.validate());
  EXPECT_EQ(d.ngTotal(), 4);  // ng = {0, 1, 1, 1, 1}
  d.N = 0;
  EXPECT_NE(messageOf([&] { d.validate(); }).find("OcpQpDims.N"), std::string::npos);
  d = makeDims(4, 3, 2, 1, 1);
  d.ng.pop_back();
  EXPECT_NE(messageOf([&] { d.validate(); }).find("OcpQpDims.ng"), std::string::npos);
  d = makeDims(4, 3, 2, 1, 1);
  d.ng[2] = -1;
  EXPECT_NE(messageOf([&] { d.validate(); }).find("ng[2]"), std::string::npos);
  d = makeDims(4, 0, 2, 1, 1);
  EXPECT_NE(messageOf([&] { OcpQp qp(d); }).find("OcpQpDims.nx"), std::string::npos);
}

TEST(OcpQp, ConstructorSizesEverythingWithUnboundedDefaults) {
  const OcpQpDims d = makeDims(3, 4, 2, 2, 1, 1);
  const OcpQp qp(d);
  ASSERT_EQ(qp.A.size(), 3u);
  ASSERT_EQ(qp.Q.size(), 4u);
  EXPECT_EQ(qp.B[2].rows(), 4);
  EXPECT_EQ(qp.B[2].cols(), 2);
  EXPECT_EQ(qp.C[3].rows(), 1);
  EXPECT_EQ(qp.C[0].rows(), 1);
  EXPECT_EQ(qp.D[1].cols(), 2);
  EXPECT_TRUE(std::isinf(qp.lbu[0](1)) && qp.lbu[0](1) < 0);
  EXPECT_TRUE(std::isinf(qp.ug[1](0)) && qp.ug[1](0) > 0);
  EXPECT_EQ(qp.l1[1](1), 0.0);  // hard by default
  const OcpQpSolution sol(d);
  EXPECT_EQ(sol.x.size(), 4u);
  EXPECT_EQ(sol.u.size(), 3u);
  EXPECT_EQ(sol.slack[3].size(), 1);
  EXPECT_EQ(sol.pi.size(), 3u);
}

TEST(OcpQpSolverFactory, MakesBothAndRejectsUnknownNames) {
  const OcpQpDims d = makeDims(3, 2, 1, 0, 0);
  EXPECT_STREQ(makeOcpQpSolver("condensing", d)->name(), "condensing");
  EXPECT_STREQ(makeOcpQpSolver("riccati", d)->name(), "riccati");
  const std::string msg = messageOf([&] { makeOcpQpSolver("qpoases", d); });
  EXPECT_NE(msg.find("qpoases"), std::string::npos) << msg;
}

TEST(OcpQpSolverFactory, PrepareRejectsAForeignLayoutByName) {
  const OcpQpDims d = makeDims(3, 2, 1, 1, 1);
  for (const char* name : {"condensing", "riccati"}) {
    auto solver = makeOcpQpSolver(name, d);
    OcpQp other(makeDims(4, 2, 1, 1, 1));
    EXPECT_NE(messageOf([&] { solver->prepare(other); }).find("dims"), std::string::npos) << name;
    OcpQp resized(d);
    resized.B[1].resize(2, 3);
    EXPECT_NE(messageOf([&] { solver->prepare(resized); }).find("OcpQp.B[1]"), std::string::npos)
        << name;
    OcpQp shortened(d);
    shortened.lg.pop_back();
    EXPECT_NE(messageOf([&] { solver->prepare(shortened); }).find("OcpQp.lg"), std::string::npos)
        << name;
  }
}

TEST(OcpQpResiduals, ZeroAtTheKktSolutionAndCatchWrongSigns) {
  std::mt19937 rng(3);
  const OcpQp qp = randomOcpQp(makeDims(6, 4, 2, 0, 0), rng);
  const Eigen::VectorXd x0 = randn(4, 1, rng);
  OcpQpSolution sol = solveKktDirect(qp, x0);
  EXPECT_LT(computeResiduals(qp, x0, sol).max(), 1e-9);

  OcpQpSolution flipped = sol;  // a sign error in the dynamics multipliers
  for (auto& p : flipped.pi) p = -p;
  EXPECT_GT(computeResiduals(qp, x0, flipped).stationarity, 1e-3);

  OcpQpSolution moved = sol;  // the last state off its trajectory: only one defect changes
  moved.x[6](1) += 1e-3;
  EXPECT_NEAR(computeResiduals(qp, x0, moved).dynamics, 1e-3, 1e-12);
}

TEST(OcpQpResiduals, FlagBoundViolationsAndMisSignedMultipliers) {
  OcpQp qp(makeDims(1, 1, 1, 0, 1));
  qp.A[0].setIdentity();
  qp.B[0].setIdentity();
  qp.R[0].setIdentity();
  qp.lbu[0].setConstant(-1.0);
  qp.ubu[0].setConstant(1.0);
  qp.C[1].setIdentity();
  qp.lg[1].setConstant(0.5);
  qp.l1[1].setConstant(2.0);  // soft
  const Eigen::VectorXd x0 = Eigen::VectorXd::Zero(1);
  OcpQpSolution sol(qp.dims);
  sol.u[0](0) = 1.5;  // above ubu
  sol.x[1](0) = 1.5;
  sol.lam_u[0](0) = 0.3;  // claims the lower bound is active while u sits far above it
  sol.lam_g[1](0) = 3.0;  // above the cap l1 = 2 of the soft row
  const OcpQpResiduals res = computeResiduals(qp, x0, sol);
  EXPECT_NEAR(res.input_bounds, 0.5, 1e-15);
  EXPECT_NEAR(res.complementarity, 3.0 * 1.0, 1e-12);  // lam_g 3 times distance 1 to lg
  EXPECT_NEAR(res.dual_feasibility, 1.0, 1e-12);       // |lam_g| - l1
}

TEST(OcpQpResiduals, ObjectiveCountsSlackPenaltiesOfSoftRowsOnly) {
  OcpQp qp(makeDims(1, 1, 1, 0, 2));
  qp.Q[1].setConstant(2.0);
  qp.R[0].setConstant(4.0);
  qp.l1[1] << 3.0, 0.0;
  qp.l2[1] << 10.0, 10.0;
  OcpQpSolution sol(qp.dims);
  sol.x[1](0) = 1.0;
  sol.u[0](0) = 0.5;
  sol.slack[1] << 0.1, 0.7;  // the second row is hard: its slack carries no penalty
  EXPECT_NEAR(objectiveValue(qp, sol), 0.5 * 2.0 + 0.5 * 4.0 * 0.25 + 3.0 * 0.1 + 5.0 * 0.01,
              1e-14);
}

}  // namespace
}  // namespace so3nmpc::qp
