// Order conditions of the CG3 tableau actually used by the integrator.
#include <gtest/gtest.h>

#include "so3nmpc/integrator/crouch_grossman3.hpp"

using namespace so3nmpc;

namespace {
// The condition a Lie-group (Crouch-Grossman) method needs for order 3 beyond the classical
// ones: sum_i b_i^2 c_i + 2 sum_{i<j} b_i c_i b_j = 1/3 (Owren & Marthinsen 1999).
double nonCommutativeCondition(const double b[3], const double c[3]) {
  double s = 0.0;
  for (int i = 0; i < 3; ++i) {
    s += b[i] * b[i] * c[i];
    for (int j = i + 1; j < 3; ++j) s += 2.0 * b[i] * c[i] * b[j];
  }
  return s;
}
}  // namespace

TEST(CrouchGrossman3Tableau, RowSumsAreNodes) {
  EXPECT_DOUBLE_EQ(cg3::kC1, 0.0);
  EXPECT_NEAR(cg3::kA21, cg3::kC2, 1e-16);
  EXPECT_NEAR(cg3::kA31 + cg3::kA32, cg3::kC3, 1e-16);
}

TEST(CrouchGrossman3Tableau, ClassicalOrderThree) {
  const double b[3] = {cg3::kB1, cg3::kB2, cg3::kB3};
  const double c[3] = {cg3::kC1, cg3::kC2, cg3::kC3};
  EXPECT_NEAR(b[0] + b[1] + b[2], 1.0, 1e-15);
  EXPECT_NEAR(b[1] * c[1] + b[2] * c[2], 0.5, 1e-15);
  EXPECT_NEAR(b[1] * c[1] * c[1] + b[2] * c[2] * c[2], 1.0 / 3.0, 1e-15);
  EXPECT_NEAR(b[2] * cg3::kA32 * c[1], 1.0 / 6.0, 1e-15);
}

TEST(CrouchGrossman3Tableau, LieGroupConditionHoldsAndDiscriminates) {
  const double b[3] = {cg3::kB1, cg3::kB2, cg3::kB3};
  const double c[3] = {cg3::kC1, cg3::kC2, cg3::kC3};
  EXPECT_NEAR(nonCommutativeCondition(b, c), 1.0 / 3.0, 1e-15);
  // Kutta's classical RK3 satisfies every classical condition but not this one (13/36), so as
  // a Crouch-Grossman method it would be only of order 2: the check is not vacuous.
  const double bk[3] = {1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0};
  const double ck[3] = {0.0, 0.5, 1.0};
  EXPECT_NEAR(nonCommutativeCondition(bk, ck), 13.0 / 36.0, 1e-15);
}
