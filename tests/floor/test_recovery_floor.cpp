// tools/floor (so3nmpc_floor): the recovery-floor model and its multiple-shooting NLP.
// The vehicle reader against the library's Firefly, the interval map (hover stays put, |s| = 1),
// its central-difference Jacobian against directional differences (which also catches a wrong
// sparsity pattern), a solve from a 90 deg tilt at rest checked by an independent forward pass,
// and an infeasible horizon reported as infeasible (library and executable).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <random>
#include <string>

#include "floor_model.hpp"
#include "floor_nlp.hpp"
#include "so3nmpc/model/vehicle.hpp"

using namespace so3floor;

namespace {

const FloorVehicle& firefly() {
  static const FloorVehicle v = loadFloorVehicle(SO3NMPC_CONFIG_DIR "/vehicles/firefly.yaml");
  return v;
}

FloorModel model(double duration, bool yaw_free = false) {
  FloorSettings s;
  s.duration = duration;
  s.yaw_free_end = yaw_free;
  return FloorModel(firefly(), s);
}

}  // namespace

TEST(FloorVehicle, FireflyFileMatchesLibraryAllocation) {
  const so3nmpc::Vehicle lib(so3nmpc::fireflyParams());
  const FloorVehicle& v = firefly();
  ASSERT_EQ(v.n, lib.rotorCount());
  EXPECT_LT((v.A - Eigen::MatrixXd(lib.allocation())).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(v.m, lib.mass(), 1e-12);
  EXPECT_LT((v.J - lib.inertia()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(v.fmax, lib.params().f_max_N, 1e-12);
  EXPECT_NEAR(v.fmin, lib.params().f_min_N, 1e-12);
  EXPECT_NEAR(v.tau_up, lib.params().motor_tau_up_s, 1e-12);
  EXPECT_NEAR(v.tau_down, lib.params().motor_tau_down_s, 1e-12);
}

TEST(FloorModel, LevelHoverStaysPutAndSpinKeepsUnitNorm) {
  const FloorModel m = model(2.0);
  const Eigen::VectorXd x0 = m.initialState(Eigen::Vector4d(1, 0, 0, 0), Eigen::Vector3d::Zero());
  const Eigen::MatrixXd U = Eigen::MatrixXd::Constant(m.N(), m.n(), firefly().m * kG / m.n());
  const FloorModel::Rollout r = m.simulate(x0, U);
  EXPECT_NEAR(r.x_end(6), 0.0, 1e-10);
  EXPECT_NEAR(r.x_end(7), 0.0, 1e-10);
  EXPECT_NEAR(r.x_end(2), 1.0, 1e-14);
  EXPECT_LT(m.endViolation(r.x_end), 1e-12);
  // A fast tumble with uneven thrust: the Rodrigues update keeps s on the sphere.
  const Eigen::VectorXd x1 = m.initialState(Eigen::Vector4d(0.3, 0.8, -0.4, 0.2), Eigen::Vector3d(9, -7, 5));
  Eigen::MatrixXd U1(m.N(), m.n());
  for (int k = 0; k < m.N(); ++k)
    for (int i = 0; i < m.n(); ++i) U1(k, i) = (k + i) % 3 == 0 ? 6.0 : 0.5;
  const FloorModel::Rollout r1 = m.simulate(x1, U1);
  EXPECT_NEAR(x1.head<3>().norm(), 1.0, 1e-14);
  EXPECT_NEAR(r1.x_end.head<3>().norm(), 1.0, 1e-12);
  EXPECT_LT(r1.x_end(6), -1.0);  // it does fall
}

TEST(FloorModel, CentralDifferenceJacobianMatchesDirectionalDifferences) {
  const FloorModel m = model(1.0);
  const int nx = m.nx(), nu = m.n();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd x(nx), u(nu);
    Eigen::Vector3d s(U(rng), U(rng), U(rng));
    x.head<3>() = s.normalized();
    for (int j = 0; j < 3; ++j) x(3 + j) = 8.0 * U(rng);
    x(6) = 2.0 * U(rng);
    x(7) = 3.0 * U(rng);
    for (int i = 0; i < nu; ++i) {
      x(8 + i) = 3.0 + 2.0 * U(rng);
      // keep every command at least 0.5 N from its rotor's thrust: the lag's up/down switch
      // (a kink of Phi) is then not crossed by any of the differences
      const double d = 0.5 + 2.0 * std::abs(U(rng));
      u(i) = std::clamp(x(8 + i) + (U(rng) > 0 ? d : -d), 0.0, 6.13);
      if (std::abs(u(i) - x(8 + i)) < 0.5) u(i) = x(8 + i) + (u(i) > x(8 + i) ? -1.0 : 1.0);
    }
    Eigen::MatrixXd A, B;
    m.jacobian(x.data(), u.data(), &A, &B);
    for (int dir = 0; dir < 5; ++dir) {
      Eigen::VectorXd dx(nx), du(nu);
      for (int j = 0; j < nx; ++j) dx(j) = U(rng);
      for (int j = 0; j < nu; ++j) du(j) = U(rng);
      auto D = [&](double t) {
        Eigen::VectorXd xp = x + t * dx, xm = x - t * dx, up = u + t * du, um = u - t * du;
        Eigen::VectorXd fp(nx), fm(nx);
        m.step(xp.data(), up.data(), fp.data());
        m.step(xm.data(), um.data(), fm.data());
        return Eigen::VectorXd((fp - fm) / (2.0 * t));
      };
      const double t = 1e-3;
      const Eigen::VectorXd ref = (4.0 * D(t / 2) - D(t)) / 3.0;  // Richardson: O(t^4)
      const Eigen::VectorXd lin = A * dx + B * du;
      EXPECT_LT((lin - ref).cwiseAbs().maxCoeff(), 1e-6 * (1.0 + ref.cwiseAbs().maxCoeff()))
          << "trial " << trial << " direction " << dir << "\nFD-Jacobian " << lin.transpose()
          << "\nreference   " << ref.transpose();
    }
  }
}

TEST(FloorNlp, NinetyDegreesAtRestRecoversAndForwardPassAgrees) {
  const FloorModel m = model(1.5);
  const double c = std::cos(M_PI / 4), s = std::sin(M_PI / 4);
  const Eigen::VectorXd x0 = m.initialState(Eigen::Vector4d(c, s, 0, 0), Eigen::Vector3d::Zero());
  ASSERT_NEAR(x0(2), 0.0, 1e-12);
  SolveOptions opt;
  opt.max_cpu_s = 20.0;
  const std::vector<Guess> guesses = selectGuesses(m, x0, 1);
  ASSERT_EQ(guesses.size(), 1u);
  const CaseResult r = solveCase(m, x0, guesses, opt);
  ASSERT_TRUE(r.ok) << r.status;
  ASSERT_TRUE(r.optimised) << r.status;
  EXPECT_TRUE(std::isfinite(r.loss));
  EXPECT_GT(r.loss, 0.05);                        // b3 horizontal at first: it must sink
  EXPECT_LE(r.loss, guesses[0].loss + 1e-6);      // no worse than its start
  EXPECT_NEAR(r.loss, r.L, 1e-3);                 // forward pass equals the NLP's L
  // independent forward pass of the returned commands
  ASSERT_EQ(r.U.rows(), m.N());
  EXPECT_GE(r.U.minCoeff(), firefly().fmin);
  EXPECT_LE(r.U.maxCoeff(), firefly().fmax);
  const FloorModel::Rollout f = m.simulate(x0, r.U);
  EXPECT_NEAR(-f.zmin_nodes, r.L, 1e-3);
  EXPECT_LT(m.endViolation(f.x_end), 1e-6);
  EXPECT_GE(f.x_end(2), kLevel - 1e-6);
  EXPECT_LE(f.x_end.segment<3>(3).squaredNorm(), kRate2 + 1e-6);
  EXPECT_GE(f.x_end(7), -1e-6);
}

TEST(FloorNlp, UpsideDownInOneTenthSecondIsInfeasible) {
  const FloorModel m = model(0.1);
  const Eigen::VectorXd x0 = m.initialState(Eigen::Vector4d(0, 1, 0, 0), Eigen::Vector3d::Zero());
  SolveOptions opt;
  opt.max_cpu_s = 10.0;
  opt.retries = 1;  // one start and its restart
  const CaseResult r = solveCase(m, x0, selectGuesses(m, x0, 1), opt);
  EXPECT_EQ(r.runs.size(), 2u);
  EXPECT_FALSE(r.ok) << "reported loss " << r.loss << " (" << r.status << ")";
  EXPECT_EQ(r.feasible_runs, 0);
  for (const RunResult& run : r.runs) EXPECT_GT(run.violation, 1e-3);
}

TEST(FloorCli, InfeasibleHorizonExitsOne) {
  const std::string cmd = std::string(SO3NMPC_FLOOR_EXE) +
                          " --quat 0 1 0 0 --duration 0.1 --starts 1 --retries 0 > /dev/null 2>&1";
  const int rc = std::system(cmd.c_str());
  ASSERT_NE(rc, -1);
  EXPECT_TRUE(WIFEXITED(rc));
  EXPECT_EQ(WEXITSTATUS(rc), 1);
}

TEST(FloorCsv, QuotedFieldsKeepTheirCommas) {
  const std::vector<std::string> f = splitCsv("937,random,0,\"crashed at t = 1.5 s, low\",1\r");
  ASSERT_EQ(f.size(), 5u);
  EXPECT_EQ(f[3], "crashed at t = 1.5 s, low");
  EXPECT_EQ(f[4], "1");
}

TEST(FloorCli, BadInputExitsTwoWithoutCrashing) {
  const std::string exe = SO3NMPC_FLOOR_EXE;
  const auto rc = [](const std::string& cmd) {
    const int r = std::system((cmd + " > /dev/null 2>&1").c_str());
    return WIFEXITED(r) ? WEXITSTATUS(r) : -1;
  };
  const std::string csv = testing::TempDir() + "floor_short.csv";
  {
    std::ofstream o(csv);
    o << "index,q_w,q_x,q_y,q_z,omega_x_rad_s,omega_y_rad_s,omega_z_rad_s,crashed,altitude_loss_m\n"
      << "1,1,0\n";
  }
  EXPECT_EQ(rc(exe + " --sweep-csv " + csv + " --case 1"), 2);  // a short row
  EXPECT_EQ(rc(exe + " --quat 1 0 0 0 --dt 0"), 2);
  EXPECT_EQ(rc(exe + " --quat 1 0 0 0 --starts 0"), 2);
  EXPECT_EQ(rc(exe + " --bogus"), 2);
  EXPECT_EQ(rc(exe + " --vehicle " + csv + " --quat 1 0 0 0"), 2);  // not a vehicle file
}
