// The twelve Maros-Meszaros problems of ../shared/data solved to their published objectives.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>

#include "so3nmpc/qp/dense_qp_solver.hpp"
#include "testing/maros_meszaros.hpp"

namespace {

using so3nmpc::qp::DenseQp;
using so3nmpc::qp::DenseQpSolver;
using so3nmpc::qp::QpStatus;

const std::string kDir = std::string(SO3NMPC_SHARED_DATA_DIR) + "/qp/maros_meszaros";

std::string sci(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.10e", v);
  return buf;
}

class MarosMeszaros : public ::testing::TestWithParam<const char*> {};

TEST_P(MarosMeszaros, ReachesPublishedObjective) {
  const std::string name = GetParam();
  const std::string file = kDir + "/" + name + ".qp.txt";
  if (!std::filesystem::exists(file)) GTEST_SKIP() << "shared data absent: " << file;

  const auto refs = so3nmpc::testing::loadReferenceObjectives(kDir + "/reference_objectives.csv");
  ASSERT_EQ(refs.count(name), 1u) << name << " missing from reference_objectives.csv";
  const double ref = refs.at(name);

  const auto mm = so3nmpc::testing::loadMarosMeszaros(file);
  const DenseQp qp = so3nmpc::testing::toDenseQp(mm);
  DenseQpSolver solver(qp.nv(), qp.nc());
  ASSERT_EQ(solver.solve(qp), QpStatus::kSolved) << name << ": " << solver.message();

  const double f = solver.objective() + mm.r;
  const double err = std::abs(f - ref);
  const double rel = err / std::abs(ref);
  RecordProperty("objective", sci(f));
  RecordProperty("reference", sci(ref));
  RecordProperty("rel_error", sci(rel));
  RecordProperty("abs_error", sci(err));
  RecordProperty("iterations", solver.iterations());
  RecordProperty("prox_iterations", solver.proxIterations());
  if (std::abs(ref) < 1e-6) {
    EXPECT_LE(err, 1e-6) << name << ": objective " << f << " vs " << ref;
  } else {
    EXPECT_LE(rel, 1e-6) << name << ": objective " << f << " vs " << ref;
  }

  // Residuals relative to the data scale of the problem.
  const auto k = solver.kkt(qp);
  const double scale = 1.0 + qp.g.lpNorm<Eigen::Infinity>() +
                       qp.H.lpNorm<Eigen::Infinity>() * solver.x().lpNorm<Eigen::Infinity>();
  RecordProperty("kkt_stationarity", sci(k.stationarity));
  RecordProperty("kkt_primal", sci(k.primal));
  RecordProperty("kkt_complementarity", sci(k.complementarity));
  EXPECT_LE(k.stationarity, 1e-7 * scale) << name;
  EXPECT_LE(k.primal, 1e-8 * (1.0 + solver.x().lpNorm<Eigen::Infinity>())) << name;
  EXPECT_LE(k.complementarity, 1e-7 * scale) << name;
}

INSTANTIATE_TEST_SUITE_P(All, MarosMeszaros,
                         ::testing::Values("HS21", "HS35", "HS35MOD", "HS51", "HS52", "HS53",
                                           "HS76", "HS118", "QPTEST", "QAFIRO", "DUAL1",
                                           "CVXQP1_S"),
                         [](const ::testing::TestParamInfo<const char*>& param_info) {
                           return std::string(param_info.param);
                         });

}  // namespace
