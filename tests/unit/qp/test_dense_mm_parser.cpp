// The Maros-Meszaros text reader, on a hand-made fixture (runs without ../shared).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include "so3nmpc/qp/dense_qp_solver.hpp"
#include "testing/maros_meszaros.hpp"

namespace {

using so3nmpc::testing::loadMarosMeszaros;
using so3nmpc::testing::parseMarosMeszaros;
using so3nmpc::testing::toDenseQp;
constexpr double kInf = std::numeric_limits<double>::infinity();

const std::string kTiny = std::string(SO3NMPC_FIXTURE_DIR) + "/qp/tiny.qp.txt";

TEST(MarosMeszarosParser, ReadsEverySectionOfTheFixture) {
  const auto p = loadMarosMeszaros(kTiny);
  EXPECT_EQ(p.name, "tiny");
  ASSERT_EQ(p.n, 2);
  ASSERT_EQ(p.m, 3);
  EXPECT_EQ(p.r, 0.5);
  Eigen::Matrix2d P;
  P << 2.0, 0.5, 0.5, 1.0;
  EXPECT_EQ(p.P, P);
  EXPECT_EQ(p.q, Eigen::Vector2d(-1.0, -1.0));
  Eigen::Matrix<double, 3, 2> A;
  A << 1.0, 1.0, 1.0, 0.0, 0.0, 1.0;
  EXPECT_EQ(p.A, A);
  EXPECT_EQ(p.l, Eigen::Vector3d(2.0, 0.0, -kInf));
  EXPECT_EQ(p.u, Eigen::Vector3d(kInf, 0.4, kInf));
}

TEST(MarosMeszarosParser, MapsTheIdentityRowsToBounds) {
  const auto qp = toDenseQp(loadMarosMeszaros(kTiny));
  ASSERT_EQ(qp.nv(), 2);
  ASSERT_EQ(qp.nc(), 1);
  EXPECT_EQ(qp.A, Eigen::RowVector2d(1.0, 1.0));
  EXPECT_EQ(qp.lbA[0], 2.0);
  EXPECT_EQ(qp.ubA[0], kInf);
  EXPECT_EQ(qp.lb, Eigen::Vector2d(0.0, -kInf));
  EXPECT_EQ(qp.ub, Eigen::Vector2d(0.4, kInf));
}

TEST(MarosMeszarosParser, FixtureSolvesToTheHandComputedOptimum) {
  const auto p = loadMarosMeszaros(kTiny);
  const auto qp = toDenseQp(p);
  so3nmpc::qp::DenseQpSolver solver(qp.nv(), qp.nc());
  ASSERT_EQ(solver.solve(qp), so3nmpc::qp::QpStatus::kSolved);
  EXPECT_NEAR(solver.x()[0], 0.4, 1e-12);
  EXPECT_NEAR(solver.x()[1], 1.6, 1e-12);
  EXPECT_NEAR(solver.objective() + p.r, 0.26, 1e-12);
  EXPECT_NEAR(solver.yConstraints()[0], -0.8, 1e-12);  // lower side of x0 + x1 >= 2
  EXPECT_NEAR(solver.yBounds()[0], 0.2, 1e-12);        // upper side of x0 <= 0.4
  EXPECT_EQ(solver.yBounds()[1], 0.0);
}

std::string fixtureWith(const std::string& from, const std::string& to) {
  std::ifstream f(kTiny);
  std::stringstream s;
  s << f.rdbuf();
  std::string text = s.str();
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

void expectParseError(const std::string& text, const std::string& fragment) {
  std::istringstream in(text);
  try {
    (void)parseMarosMeszaros(in, "memory", "bad");
    ADD_FAILURE() << "no error, expected one mentioning '" << fragment << "'";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(MarosMeszarosParser, RejectsMalformedFilesWithTheLine) {
  expectParseError(fixtureWith("q\n-1\n-1\n", "q\n-1\n"), "memory:13: expected q, got 'A'");
  expectParseError(fixtureWith("2 1 1\n", "2 5 1\n"), "column index in [0, 1]");
  expectParseError(fixtureWith("0 1 0.5\n", "0 1 0.7\n"), "not symmetric");
  expectParseError(fixtureWith("r 0.5", "r half"), "memory:5: expected r");
  expectParseError(fixtureWith("u\ninf\n0.4\ninf\n", "u\ninf\n0.4\ninf\n7\n"), "trailing data");
}

TEST(MarosMeszarosParser, RejectsBoundRowsThatAreNotTheIdentity) {
  std::istringstream in(fixtureWith("2 1 1\n", "2 1 2\n"));
  const auto p = parseMarosMeszaros(in, "memory", "scaled");
  EXPECT_THROW((void)toDenseQp(p), std::runtime_error);
}

}  // namespace
