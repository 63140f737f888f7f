// The integrator's contract: settings validation, bad inputs, no heap use, and outputs that
// do not depend on which optional outputs were asked for.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "so3nmpc/integrator/attitude_integrator.hpp"
#include "so3nmpc/lie/so3.hpp"
#include "so3nmpc/model/attitude_dynamics.hpp"
#include "testing/alloc_counter.hpp"

using namespace so3nmpc;

namespace {
const IntegratorSettings kAll[] = {
    {IntegratorType::kCrouchGrossman3, ExpMethod::kRodrigues, 1},
    {IntegratorType::kCrouchGrossman3, ExpMethod::kTruncatedSeries, 1},
    {IntegratorType::kRk4, ExpMethod::kRodrigues, 1},
    {IntegratorType::kCrouchGrossman3, ExpMethod::kRodrigues, 3},
    {IntegratorType::kRk4, ExpMethod::kRodrigues, 2},
};

Vec12 someState() { return packAttitude(so3::exp(Vec3(0.2, -0.7, 1.4)), Vec3(6.0, -3.0, 2.0)); }
}  // namespace

TEST(AttitudeIntegrator, DefaultsAreCg3Rodrigues) {
  const Vehicle v(fireflyParams());
  const AttitudeIntegrator I(v);
  EXPECT_EQ(I.settings().type, IntegratorType::kCrouchGrossman3);
  EXPECT_EQ(I.settings().exp, ExpMethod::kRodrigues);
  EXPECT_EQ(I.settings().substeps, 1);
  EXPECT_EQ(&I.vehicle(), &v);
  EXPECT_EQ(orderOf(IntegratorType::kCrouchGrossman3), 3);
  EXPECT_EQ(orderOf(IntegratorType::kRk4), 4);
  EXPECT_STREQ(toString(IntegratorType::kRk4), "rk4");
  EXPECT_STREQ(toString(ExpMethod::kTruncatedSeries), "truncated_series");
}

TEST(AttitudeIntegrator, RejectsBadSettingsNamingTheField) {
  const Vehicle v(fireflyParams());
  IntegratorSettings s;
  s.substeps = 0;
  try {
    AttitudeIntegrator I(v, s);
    FAIL() << "substeps = 0 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("substeps"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("0"), std::string::npos) << e.what();
  }
  s = {};
  s.type = static_cast<IntegratorType>(7);
  EXPECT_NE(validate(s).find("IntegratorSettings.type"), std::string::npos);
  EXPECT_THROW(AttitudeIntegrator(v, s), std::invalid_argument);
  s = {};
  s.exp = static_cast<ExpMethod>(-1);
  EXPECT_NE(validate(s).find("IntegratorSettings.exp"), std::string::npos);
  EXPECT_TRUE(validate(IntegratorSettings{}).empty());
}

TEST(AttitudeIntegrator, BadInputsReturnFalseWithFiniteOutputs) {
  const Vehicle v(fireflyParams());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const IntegratorSettings& s : kAll) {
    const AttitudeIntegrator I(v, s);
    const Vec12 x = someState();
    const RotorVec f = v.fMax() * 0.5;
    Vec12 y;
    Mat12 A;
    Mat12xU B;
    Vec12 x_nan = x;
    x_nan(4) = nan;
    RotorVec f_inf = f;
    f_inf(2) = std::numeric_limits<double>::infinity();
    const RotorVec f_short = RotorVec::Constant(4, 2.0);
    EXPECT_FALSE(I.step(x_nan, f, 1e-3, &y, &A, &B));
    EXPECT_TRUE(y.allFinite());
    EXPECT_FALSE(I.step(x, f_inf, 1e-3, &y, &A, &B));
    EXPECT_EQ(y, x);
    EXPECT_FALSE(I.step(x, f_short, 1e-3, &y, &A, &B));
    EXPECT_FALSE(I.step(x, f, nan, &y, &A, &B));
    EXPECT_EQ(y, x);
    EXPECT_EQ(A, Mat12::Identity());
    EXPECT_EQ(B.cols(), 6);
    EXPECT_TRUE(B.isZero());
  }
}

TEST(AttitudeIntegrator, ZeroStepIsTheIdentity) {
  const Vehicle v(fireflyParams());
  for (const IntegratorSettings& s : kAll) {
    const AttitudeIntegrator I(v, s);
    Vec12 y;
    Mat12 A;
    Mat12xU B;
    ASSERT_TRUE(I.step(someState(), v.fMax() * 0.3, 0.0, &y, &A, &B));
    EXPECT_LT((y - someState()).norm(), 1e-15);
    EXPECT_LT((A - Mat12::Identity()).norm(), 1e-15);
    EXPECT_LT(B.norm(), 1e-15);
  }
}

TEST(AttitudeIntegrator, OptionalOutputsAreIndependent) {
  // Asking for A only, B only, or neither must not change what is returned; x_next may alias x.
  const Vehicle v(fireflyParams());
  const RotorVec f = RotorVec::LinSpaced(6, 0.5, 5.5);
  for (const IntegratorSettings& s : kAll) {
    const AttitudeIntegrator I(v, s);
    Vec12 y_all, y_a, y_b, y_none;
    Mat12 A_all, A_only;
    Mat12xU B_all, B_only;
    ASSERT_TRUE(I.step(someState(), f, 4e-3, &y_all, &A_all, &B_all));
    ASSERT_TRUE(I.step(someState(), f, 4e-3, &y_a, &A_only, nullptr));
    ASSERT_TRUE(I.step(someState(), f, 4e-3, &y_b, nullptr, &B_only));
    ASSERT_TRUE(I.step(someState(), f, 4e-3, &y_none));
    EXPECT_EQ(y_all, y_none);
    EXPECT_EQ(y_a, y_none);
    EXPECT_EQ(y_b, y_none);
    EXPECT_EQ(A_all, A_only);
    EXPECT_EQ(B_all, B_only);
    Vec12 z = someState();  // in-place update, as a rollout loop writes it
    ASSERT_TRUE(I.step(z, f, 4e-3, &z));
    EXPECT_EQ(z, y_none);
  }
}

TEST(AttitudeIntegrator, StepDoesNotAllocate) {
  const Vehicle v(fireflyParams());
  const RotorVec f = RotorVec::LinSpaced(6, 0.5, 5.5);
  for (const IntegratorSettings& s : kAll) {
    const AttitudeIntegrator I(v, s);
    Vec12 x = someState();
    Vec12 y;
    Mat12 A;
    Mat12xU B;
    so3nmpc::testing::AllocationGuard guard;
    for (int i = 0; i < 10; ++i) {
      I.step(x, f, 2e-3, &y, &A, &B);
      I.step(y, f, 2e-3, &x);
      I.step(x, f, 2e-3, &y, nullptr, &B);
    }
    I.step(x, RotorVec::Constant(3, 1.0), 2e-3, &y, &A, &B);  // the rejection path too
    EXPECT_EQ(guard.count(), 0u) << toString(s.type) << " substeps=" << s.substeps;
  }
}
