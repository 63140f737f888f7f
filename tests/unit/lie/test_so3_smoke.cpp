#include <gtest/gtest.h>

#include "so3nmpc/lie/so3.hpp"

using namespace so3nmpc;

TEST(So3Smoke, ExpLogRoundTrip) {
  const Vec3 phi(0.3, -0.2, 0.5);
  EXPECT_LT((so3::log(so3::exp(phi)) - phi).norm(), 1e-12);
}
