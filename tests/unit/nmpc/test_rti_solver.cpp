// The Gauss-Newton RTI solver: equilibrium, convergence to a KKT point of the discretised OCP
// (the same point for both state spaces and both QP solvers), closed-loop regulation with one
// iteration per step, the safety rules of feedback() (bad states, QP failure, clipping, failed
// rotors, time budget) and the absence of heap allocation in prepare() and feedback().
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <tuple>

#include "so3nmpc/lie/so3.hpp"
#include "so3nmpc/model/attitude_dynamics.hpp"
#include "so3nmpc/nmpc/rti_solver.hpp"
#include "testing/alloc_counter.hpp"

using namespace so3nmpc;
using namespace so3nmpc::nmpc;
using ocp::AttitudeOcp;
using ocp::OcpSettings;
using ocp::StateSpaceKind;

namespace {

const Vehicle& firefly() {
  static const Vehicle v(fireflyParams());
  return v;
}

double hoverThrust() { return firefly().mass() * kGravity; }

Vec12 tilted(const Vec3& rotvec, const Vec3& omega = Vec3::Zero()) {
  return packAttitude(so3::exp(rotvec), omega);
}

bool insideBounds(const RotorVec& u, const ocp::NodeParams& p) {
  for (int i = 0; i < u.size(); ++i) {
    if (!std::isfinite(u(i)) || u(i) < p.f_min(i) - 1e-12 || u(i) > p.f_max(i) + 1e-12) {
      return false;
    }
  }
  return true;
}

/// Sets every node to the hover target R_d = I, |T_d| = m g.
void hoverTargets(RtiSolver* s) {
  const ocp::NodeParams p = s->ocp().hoverParams(hoverThrust());
  for (int k = 0; k <= s->N(); ++k) ASSERT_TRUE(s->setNodeParams(k, p));
}

using Case = std::tuple<StateSpaceKind, const char*>;

std::string caseName(const ::testing::TestParamInfo<Case>& c) {
  return std::string(ocp::toString(std::get<0>(c.param))) + "_" + std::get<1>(c.param);
}

OcpSettings ocpSettings(StateSpaceKind kind) {
  OcpSettings s;
  s.state_space = kind;
  return s;
}

TEST(RtiSolver, RejectsBadSettingsByName) {
  AttitudeOcp ocp(firefly(), OcpSettings{});
  RtiSettings s;
  s.qp_solver = "simplex";
  try {
    RtiSolver r(ocp, s);
    FAIL() << "accepted an unknown QP solver";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("qp_solver"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("simplex"), std::string::npos) << e.what();
  }
  s = RtiSettings{};
  s.iterations_per_step = 0;
  EXPECT_THROW(RtiSolver(ocp, s), std::invalid_argument);
  s = RtiSettings{};
  s.projection_tolerance = 1e-12;
  EXPECT_NE(validate(s).find("projection_tolerance"), std::string::npos);
  EXPECT_EQ(validate(RtiSettings{}), "");
}

TEST(RtiSolver, QpLayoutFollowsTheOcp) {
  AttitudeOcp e(firefly(), ocpSettings(StateSpaceKind::kEuclidean));
  AttitudeOcp t(firefly(), ocpSettings(StateSpaceKind::kTangent));
  const qp::OcpQpDims de = RtiSolver::qpDims(e), dt = RtiSolver::qpDims(t);
  EXPECT_EQ(de.N, 10);
  EXPECT_EQ(de.nx, 12);
  EXPECT_EQ(dt.nx, 6);
  EXPECT_EQ(de.nu, 6);
  EXPECT_EQ(de.ng.front(), 0);
  EXPECT_EQ(de.ng[5], 3);
  EXPECT_EQ(de.ng.back(), 4);
}

TEST(RtiSolver, HoverIsAnEquilibrium) {
  AttitudeOcp ocp(firefly(), OcpSettings{});
  RtiSolver s(ocp, RtiSettings{});
  hoverTargets(&s);
  const Vec12 x = packAttitude(Mat3::Identity(), Vec3::Zero());
  ASSERT_TRUE(s.initialize(x));
  ASSERT_TRUE(s.prepare());
  RotorVec u;
  const RtiResult& r = s.feedback(x, &u);
  EXPECT_EQ(r.status, ControlStatus::kOk);
  EXPECT_LT((u - RotorVec::Constant(6, hoverThrust() / 6)).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT(r.step_norm, 1e-9);
  EXPECT_EQ(r.sqp_iterations, 1);
}

/// Runs to convergence from a tilted, spinning state and returns the solver for inspection.
std::unique_ptr<RtiSolver> converged(const AttitudeOcp& ocp, const std::string& qp,
                                     const Vec12& x0) {
  RtiSettings rs;
  rs.run_to_convergence = true;
  rs.step_tolerance = 1e-10;
  rs.qp_solver = qp;
  auto s = std::make_unique<RtiSolver>(ocp, rs);
  ocp::NodeParams p = ocp.hoverParams(hoverThrust());
  p.R_d = so3::exp(Vec3(0.0, 0.0, 0.3));
  p.omega_d = Vec3(0.0, 0.0, 0.5);
  for (int k = 0; k <= s->N(); ++k) EXPECT_TRUE(s->setNodeParams(k, p));
  EXPECT_TRUE(s->initialize(x0));
  EXPECT_TRUE(s->prepare());
  RotorVec u;
  const RtiResult r = s->feedback(x0, &u);
  EXPECT_EQ(r.status == ControlStatus::kOk || r.status == ControlStatus::kRelaxed, true)
      << toString(r.status) << " after " << r.sqp_iterations << " iterations, step " << r.step_norm;
  EXPECT_LT(r.step_norm, 1e-10);
  EXPECT_GT(r.sqp_iterations, 1);
  return s;
}

class ConvergenceTest : public ::testing::TestWithParam<Case> {};

TEST_P(ConvergenceTest, ReachesAFeasibleStationaryPointWithLowerCost) {
  const auto [kind, qp] = GetParam();
  AttitudeOcp ocp(firefly(), ocpSettings(kind));
  const Vec12 x0 = tilted(Vec3(0.5, -0.3, 0.2), Vec3(1.0, -2.0, 0.5));
  auto s = converged(ocp, qp, x0);
  // Feasible: no dynamics defect, thrusts inside bounds, x_0 is the measurement.
  EXPECT_LT(s->maxDefect(), 1e-9);
  EXPECT_LT((s->states().front() - x0).cwiseAbs().maxCoeff(), 1e-12);
  for (int k = 0; k < s->N(); ++k) EXPECT_TRUE(insideBounds(s->controls()[k], s->nodeParams(k)));
  // The Gauss-Newton model of the cost equals the true cost at a converged iterate.
  EXPECT_NEAR(s->lastResult().objective, s->objective(), 1e-6 * s->objective());
  // Better than the hover guess it started from.
  RtiSolver cold(ocp, RtiSettings{});
  for (int k = 0; k <= cold.N(); ++k) cold.setNodeParams(k, s->nodeParams(k));
  cold.initialize(x0);
  EXPECT_LT(s->objective(), 0.9 * cold.objective());
  // The converged solution tilts the vehicle back: u_0 produces a moment against the error.
  const Vec4 wrench = firefly().wrench(s->controls()[0]);
  EXPECT_LT(wrench(1), 0.0);  // roll error +0.5 rad -> negative roll moment
}

INSTANTIATE_TEST_SUITE_P(SpacesAndSolvers, ConvergenceTest,
                         ::testing::Combine(::testing::Values(StateSpaceKind::kEuclidean,
                                                              StateSpaceKind::kTangent),
                                            ::testing::Values("condensing", "riccati")),
                         caseName);

TEST(RtiSolver, AllStateSpacesAndQpSolversFindTheSameSolution) {
  // The discretised OCP is the same problem whichever coordinates the QP uses.
  const Vec12 x0 = tilted(Vec3(0.5, -0.3, 0.2), Vec3(1.0, -2.0, 0.5));
  AttitudeOcp e(firefly(), ocpSettings(StateSpaceKind::kEuclidean));
  AttitudeOcp t(firefly(), ocpSettings(StateSpaceKind::kTangent));
  auto ref = converged(e, "condensing", x0);
  for (auto* other :
       {converged(e, "riccati", x0).release(), converged(t, "condensing", x0).release(),
        converged(t, "riccati", x0).release()}) {
    std::unique_ptr<RtiSolver> o(other);
    for (int k = 0; k < ref->N(); ++k) {
      EXPECT_LT((o->controls()[k] - ref->controls()[k]).cwiseAbs().maxCoeff(), 1e-6)
          << ocp::toString(o->ocp().stateSpace().kind()) << " " << o->qpSolver().name() << " node "
          << k;
    }
    for (int k = 0; k <= ref->N(); ++k) {
      EXPECT_LT((o->states()[k] - ref->states()[k]).cwiseAbs().maxCoeff(), 1e-8);
    }
  }
}

class ClosedLoopTest : public ::testing::TestWithParam<Case> {};

TEST_P(ClosedLoopTest, OneIterationPerStepRegulatesA30DegreeError) {
  // Plant = the prediction model, controller period = one interval: the RTI scheme alone.
  const auto [kind, qp] = GetParam();
  AttitudeOcp ocp(firefly(), ocpSettings(kind));
  RtiSettings rs;
  rs.qp_solver = qp;
  RtiSolver s(ocp, rs);
  hoverTargets(&s);
  Vec12 x = tilted(Vec3(0.4, -0.3, 0.1));  // 29 degrees
  ASSERT_TRUE(s.initialize(x));
  RotorVec u;
  for (int step = 0; step < 200; ++step) {  // 1 s
    ASSERT_TRUE(s.prepare());
    const RtiResult& r = s.feedback(x, &u);
    ASSERT_NE(r.status, ControlStatus::kFallback);
    ASSERT_NE(r.status, ControlStatus::kInvalidInput);
    ASSERT_TRUE(insideBounds(u, s.nodeParams(0))) << u.transpose();
    ASSERT_TRUE(ocp.dynamics(x, u, &x));
  }
  EXPECT_LT(so3::angle(attitudeOf(x)) * 180.0 / M_PI, 0.5);
  EXPECT_LT(rateOf(x).norm(), 0.05);
}

INSTANTIATE_TEST_SUITE_P(SpacesAndSolvers, ClosedLoopTest,
                         ::testing::Combine(::testing::Values(StateSpaceKind::kEuclidean,
                                                              StateSpaceKind::kTangent),
                                            ::testing::Values("condensing", "riccati")),
                         caseName);

TEST(RtiSolver, ShiftMovesThePlanOneIntervalForward) {
  AttitudeOcp ocp(firefly(), OcpSettings{});
  RtiSolver s(ocp, RtiSettings{});
  hoverTargets(&s);
  const Vec12 x = tilted(Vec3(0.3, 0.1, 0.0));
  ASSERT_TRUE(s.initialize(x));
  ASSERT_TRUE(s.prepare());
  RotorVec u;
  s.feedback(x, &u);
  const std::vector<Vec12> xs = s.states();
  const std::vector<RotorVec> us = s.controls();
  ASSERT_TRUE(s.prepare());
  for (int k = 0; k < s.N(); ++k) EXPECT_EQ(s.states()[k], xs[k + 1]);
  for (int k = 0; k + 1 < s.N(); ++k) EXPECT_EQ(s.controls()[k], us[k + 1]);
  EXPECT_EQ(s.controls().back(), us.back());
  // Preparing twice does not shift twice.
  ASSERT_TRUE(s.prepare());
  EXPECT_EQ(s.states()[0], xs[1]);
}

TEST(RtiSolver, NonFiniteStateIsRejectedAndNeverEntersTheSolver) {
  AttitudeOcp ocp(firefly(), OcpSettings{});
  RtiSolver s(ocp, RtiSettings{});
  hoverTargets(&s);
  Vec12 x = tilted(Vec3(0.2, 0.0, 0.0));
  ASSERT_TRUE(s.initialize(x));
  ASSERT_TRUE(s.prepare());
  RotorVec u_good, u;
  s.feedback(x, &u_good);
  ASSERT_TRUE(ocp.dynamics(x, u_good, &x));
  ASSERT_TRUE(s.prepare());
  const std::vector<Vec12> xs = s.states();
  const std::vector<RotorVec> us = s.controls();

  Vec12 bad = x;
  bad(10) = std::numeric_limits<double>::quiet_NaN();
  const RtiResult r = s.feedback(bad, &u);
  EXPECT_EQ(r.status, ControlStatus::kInvalidInput);
  EXPECT_EQ(u, u_good);  // the last good command
  EXPECT_TRUE(insideBounds(u, s.nodeParams(0)));
  EXPECT_EQ(s.states(), xs);  // iterate untouched
  EXPECT_EQ(s.controls(), us);
  for (int k = 0; k <= s.N(); ++k) EXPECT_TRUE(s.qp().q[k].allFinite());

  // A good state right after: the solver works normally.
  ASSERT_TRUE(s.prepare());
  const RtiResult r2 = s.feedback(x, &u);
  EXPECT_TRUE(r2.status == ControlStatus::kOk || r2.status == ControlStatus::kRelaxed);
  EXPECT_TRUE(u.allFinite());
  for (int k = 0; k < s.N(); ++k) EXPECT_TRUE(s.controls()[k].allFinite());
}

TEST(RtiSolver, InvalidInputBeforeAnyGoodStepSendsClippedHover) {
  AttitudeOcp ocp(firefly(), OcpSettings{});
  RtiSolver s(ocp, RtiSettings{});
  hoverTargets(&s);
  Vec12 bad = Vec12::Constant(std::numeric_limits<double>::infinity());
  RotorVec u;
  EXPECT_EQ(s.feedback(bad, &u).status, ControlStatus::kInvalidInput);
  EXPECT_LT((u - RotorVec::Constant(6, hoverThrust() / 6)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_FALSE(s.initialized());
}

TEST(RtiSolver, NearlyOrthonormalAttitudeIsProjectedOthersRejected) {
  AttitudeOcp ocp(firefly(), OcpSettings{});
  RtiSolver s(ocp, RtiSettings{});
  hoverTargets(&s);
  const Vec12 x = tilted(Vec3(0.2, 0.1, 0.0));
  ASSERT_TRUE(s.initialize(x));
  ASSERT_TRUE(s.prepare());
  RotorVec u;
  Vec12 noisy = x;
  noisy.head<9>() *= 1.0 + 1e-4;  // orthonormality error 2e-4: projected
  const RtiResult r = s.feedback(noisy, &u);
  EXPECT_TRUE(r.projected);
  EXPECT_NE(r.status, ControlStatus::kInvalidInput);
  EXPECT_TRUE(so3::isRotation(attitudeOf(s.states()[0]), 1e-12));
  ASSERT_TRUE(s.prepare());
  Vec12 sheared = x;
  sheared(3) += 0.2;  // far from any rotation
  EXPECT_EQ(s.feedback(sheared, &u).status, ControlStatus::kInvalidInput);
  Vec12 mirrored = x;
  mirrored.segment<3>(6) *= -1.0;  // det = -1
  EXPECT_EQ(s.feedback(mirrored, &u).status, ControlStatus::kInvalidInput);
  Vec12 spinning = x;
  spinning(9) = 1e4;  // rad/s: a sensor fault
  EXPECT_EQ(s.feedback(spinning, &u).status, ControlStatus::kInvalidInput);
  EXPECT_TRUE(insideBounds(u, s.nodeParams(0)));
}

/// A QP solver that fails on demand and otherwise delegates to the real one.
class FlakyQpSolver final : public qp::OcpQpSolver {
 public:
  explicit FlakyQpSolver(const qp::OcpQpDims& d) : inner_(qp::makeOcpQpSolver("condensing", d)) {}
  void prepare(const qp::OcpQp& qp) override { inner_->prepare(qp); }
  qp::QpStatus solve(const Eigen::Ref<const Eigen::VectorXd>& x0, qp::OcpQpSolution* sol) override {
    if (fail_next) {
      fail_next = false;
      // What a broken solver might leave behind: garbage in the solution.
      for (auto& v : sol->u) v.setConstant(std::numeric_limits<double>::quiet_NaN());
      sol->status = qp::QpStatus::kInfeasible;
      return sol->status;
    }
    return inner_->solve(x0, sol);
  }
  void resetWarmStart() override {
    ++resets;
    inner_->resetWarmStart();
  }
  const char* name() const override { return "flaky"; }

  bool fail_next = false;
  int resets = 0;

 private:
  std::unique_ptr<qp::OcpQpSolver> inner_;
};

TEST(RtiSolver, QpFailureSendsTheFallbackResetsTheWarmStartAndRecovers) {
  AttitudeOcp ocp(firefly(), OcpSettings{});
  auto flaky = std::make_unique<FlakyQpSolver>(RtiSolver::qpDims(ocp));
  FlakyQpSolver* f = flaky.get();
  RtiSolver s(ocp, RtiSettings{}, std::move(flaky));
  hoverTargets(&s);
  Vec12 x = tilted(Vec3(0.3, 0.0, 0.0));
  ASSERT_TRUE(s.initialize(x));
  RotorVec u_good, u;
  ASSERT_TRUE(s.prepare());
  ASSERT_NE(s.feedback(x, &u_good).status, ControlStatus::kFallback);
  ASSERT_TRUE(ocp.dynamics(x, u_good, &x));
  ASSERT_TRUE(s.prepare());
  const std::vector<RotorVec> us = s.controls();
  const int resets = f->resets;
  f->fail_next = true;
  const RtiResult r = s.feedback(x, &u);
  EXPECT_EQ(r.status, ControlStatus::kFallback);
  EXPECT_EQ(r.qp_status, qp::QpStatus::kInfeasible);
  EXPECT_EQ(u, u_good);
  EXPECT_EQ(f->resets, resets + 1);
  EXPECT_EQ(s.controls(), us);  // the NaNs of the failed QP stayed out of the iterate
  ASSERT_TRUE(s.prepare());
  const RtiResult r2 = s.feedback(x, &u);
  EXPECT_NE(r2.status, ControlStatus::kFallback);
  EXPECT_TRUE(insideBounds(u, s.nodeParams(0)));
}

TEST(RtiSolver, FailedRotorGetsZeroThrustAndTheVehicleIsStillRegulated) {
  AttitudeOcp ocp(firefly(), OcpSettings{});
  RtiSolver s(ocp, RtiSettings{});
  ocp::NodeParams p = ocp.hoverParams(hoverThrust());
  const int failed = 0, opposite = firefly().oppositeRotor(failed);
  p.f_max(failed) = 0.0;
  p.u_ss.setConstant(hoverThrust() / 4);
  p.u_ss(failed) = p.u_ss(opposite) = 0.0;
  p.free_heading = true;
  for (int k = 0; k <= s.N(); ++k) ASSERT_TRUE(s.setNodeParams(k, p));
  Vec12 x = tilted(Vec3(0.2, -0.1, 0.0));
  ASSERT_TRUE(s.initialize(x));
  RotorVec u;
  for (int step = 0; step < 200; ++step) {
    ASSERT_TRUE(s.prepare());
    s.feedback(x, &u);
    ASSERT_EQ(u(failed), 0.0);
    ASSERT_TRUE(insideBounds(u, p));
    ASSERT_TRUE(ocp.dynamics(x, u, &x));
  }
  // Tilt (not heading) regulated.
  EXPECT_GT(attitudeOf(x)(2, 2), std::cos(2.0 * M_PI / 180.0));
  EXPECT_NEAR(u.sum(), hoverThrust(), 0.05 * hoverThrust());
}

TEST(RtiSolver, TimeBudgetStopsTheIterationsWithTheLastIterate) {
  AttitudeOcp ocp(firefly(), OcpSettings{});
  RtiSettings rs;
  rs.run_to_convergence = true;
  rs.feedback_budget_s = 1e-9;  // no time for a second iteration
  RtiSolver s(ocp, rs);
  hoverTargets(&s);
  const Vec12 x = tilted(Vec3(0.8, 0.0, 0.0), Vec3(3.0, 0.0, 0.0));
  ASSERT_TRUE(s.initialize(x));
  ASSERT_TRUE(s.prepare());
  RotorVec u;
  const RtiResult& r = s.feedback(x, &u);
  EXPECT_EQ(r.sqp_iterations, 1);
  EXPECT_EQ(r.status, ControlStatus::kIterationLimit);
  EXPECT_TRUE(insideBounds(u, s.nodeParams(0)));
  EXPECT_EQ(u, s.controls()[0]);
}

TEST(RtiSolver, ReportsRelaxedSoftConstraints) {
  // Upside down: the terminal cone cannot be met within 50 ms.
  AttitudeOcp ocp(firefly(), OcpSettings{});
  RtiSolver s(ocp, RtiSettings{});
  hoverTargets(&s);
  const Vec12 x = tilted(Vec3(2.5, 0.0, 0.0));
  ASSERT_TRUE(s.initialize(x));
  ASSERT_TRUE(s.prepare());
  RotorVec u;
  const RtiResult& r = s.feedback(x, &u);
  EXPECT_EQ(r.status, ControlStatus::kRelaxed);
  EXPECT_GT(r.max_slack, 0.1);
  EXPECT_GE(r.relaxed_rows, 1);
  EXPECT_TRUE(insideBounds(u, s.nodeParams(0)));
}

class AllocationTest : public ::testing::TestWithParam<Case> {};

TEST_P(AllocationTest, PrepareAndFeedbackNeverAllocate) {
  const auto [kind, qp] = GetParam();
  AttitudeOcp ocp(firefly(), ocpSettings(kind));
  RtiSettings rs;
  rs.qp_solver = qp;
  RtiSolver s(ocp, rs);
  hoverTargets(&s);
  Vec12 x = tilted(Vec3(0.6, -0.4, 0.2), Vec3(1.0, 0.0, -1.0));
  ASSERT_TRUE(s.initialize(x));
  RotorVec u(6);
  Vec12 bad = x;
  bad(0) = std::numeric_limits<double>::quiet_NaN();
  // Warm up once (first calls may size nothing, but be generous), then count.
  ASSERT_TRUE(s.prepare());
  s.feedback(x, &u);
  so3nmpc::testing::AllocationGuard news;
  for (int step = 0; step < 30; ++step) {
    s.prepare();
    s.feedback(step == 10 ? bad : x, &u);
    ocp.dynamics(x, u, &x);
  }
  const std::size_t n = news.count();
  EXPECT_EQ(n, 0u);
  EXPECT_TRUE(so3nmpc::testing::AllocationGuard::active()) << "malloc not counted in this build";
}

INSTANTIATE_TEST_SUITE_P(SpacesAndSolvers, AllocationTest,
                         ::testing::Combine(::testing::Values(StateSpaceKind::kEuclidean,
                                                              StateSpaceKind::kTangent),
                                            ::testing::Values("condensing", "riccati")),
                         caseName);

}  // namespace
