// VehicleParams: the Firefly preset and validate(), whose every rejection must name the field.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "so3nmpc/model/vehicle.hpp"
#include "so3nmpc/model/vehicle_params.hpp"

namespace {

using namespace so3nmpc;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(FireflyParams, ArePaperValuesAndValid) {
  const VehicleParams p = fireflyParams();
  EXPECT_EQ(validate(p), "");
  EXPECT_EQ(p.mass_kg, 1.54);
  EXPECT_EQ(p.inertia_kgm2, Mat3(Vec3(0.0348, 0.0459, 0.0978).asDiagonal()));
  EXPECT_EQ(p.thrust_constant, 6.7e-6);
  EXPECT_EQ(p.moment_constant_m, 0.0365);
  EXPECT_EQ(p.f_max_N, 6.13);
  EXPECT_NEAR(p.omega_max_rad_s.x(), 1000.0 * M_PI / 180.0, 1e-13);
  ASSERT_EQ(p.rotorCount(), 6);
  const double angles_deg[] = {30, 90, 150, -150, -90, -30};
  for (int i = 0; i < 6; ++i) {
    const double a = angles_deg[i] * M_PI / 180.0;
    const Vec3 expected(0.215 * std::cos(a), 0.215 * std::sin(a), 0.0);
    EXPECT_LT((p.rotors[static_cast<std::size_t>(i)].position_B - expected).norm(), 1e-15);
    EXPECT_EQ(p.rotors[static_cast<std::size_t>(i)].spin, i % 2 == 0 ? Spin::kCcw : Spin::kCw);
  }
  // 6 x 6.13 N against 1.54 kg x g: a thrust-to-weight ratio of 2.4.
  EXPECT_NEAR(6 * p.f_max_N / (p.mass_kg * kGravity), 2.435, 1e-3);
}

TEST(CircularRotors, PlacesRotorsCounterClockwiseFromB1) {
  const auto r = circularRotors(2.0, {0.0, M_PI / 2}, {Spin::kCw, Spin::kCcw});
  ASSERT_EQ(r.size(), 2u);
  EXPECT_LT((r[0].position_B - Vec3(2, 0, 0)).norm(), 1e-15);
  EXPECT_LT((r[1].position_B - Vec3(0, 2, 0)).norm(), 1e-15);
  EXPECT_EQ(r[0].spin, Spin::kCw);
  EXPECT_EQ(r[1].spin, Spin::kCcw);
}

struct BadCase {
  std::string what;
  std::function<void(VehicleParams&)> spoil;
  std::string field;  ///< must appear in the message
};

std::vector<BadCase> badCases() {
  const auto addRotor = [](VehicleParams& p) {
    p.rotors.push_back(p.rotors.front());
  };
  return {
      {"negative mass", [](VehicleParams& p) { p.mass_kg = -1.0; }, "mass_kg"},
      {"zero mass", [](VehicleParams& p) { p.mass_kg = 0.0; }, "mass_kg"},
      {"NaN mass", [](VehicleParams& p) { p.mass_kg = kNaN; }, "mass_kg"},
      {"non-PD inertia", [](VehicleParams& p) { p.inertia_kgm2(2, 2) = -0.01; }, "inertia_kgm2"},
      {"singular inertia", [](VehicleParams& p) { p.inertia_kgm2(0, 0) = 0.0; }, "inertia_kgm2"},
      {"indefinite symmetric inertia",
       [](VehicleParams& p) {
         p.inertia_kgm2(0, 1) = p.inertia_kgm2(1, 0) = 0.1;  // |Jxy| > sqrt(Jxx Jyy)
       },
       "inertia_kgm2"},
      {"asymmetric inertia", [](VehicleParams& p) { p.inertia_kgm2(0, 1) = 0.001; },
       "inertia_kgm2"},
      {"inf inertia", [](VehicleParams& p) { p.inertia_kgm2(1, 1) = kInf; }, "inertia_kgm2"},
      {"three rotors", [](VehicleParams& p) { p.rotors.resize(3); }, "rotors"},
      {"no rotors", [](VehicleParams& p) { p.rotors.clear(); }, "rotors"},
      {"nine rotors",
       [&](VehicleParams& p) {
         addRotor(p), addRotor(p), addRotor(p);
       },
       "rotors"},
      {"NaN rotor position",
       [](VehicleParams& p) { p.rotors[2].position_B.y() = kNaN; }, "rotors[2]"},
      {"zero thrust constant", [](VehicleParams& p) { p.thrust_constant = 0.0; },
       "thrust_constant"},
      {"NaN thrust constant", [](VehicleParams& p) { p.thrust_constant = kNaN; },
       "thrust_constant"},
      {"negative moment constant", [](VehicleParams& p) { p.moment_constant_m = -0.01; },
       "moment_constant_m"},
      {"negative f_min", [](VehicleParams& p) { p.f_min_N = -0.1; }, "f_min_N"},
      {"f_max below f_min",
       [](VehicleParams& p) {
         p.f_min_N = 2.0;
         p.f_max_N = 1.0;
       },
       "f_max_N"},
      {"f_max equal f_min",
       [](VehicleParams& p) {
         p.f_min_N = 2.0;
         p.f_max_N = 2.0;
       },
       "f_max_N"},
      {"inf f_max", [](VehicleParams& p) { p.f_max_N = kInf; }, "f_max_N"},
      {"zero rate limit", [](VehicleParams& p) { p.omega_max_rad_s.y() = 0.0; },
       "omega_max_rad_s"},
      {"NaN rate limit", [](VehicleParams& p) { p.omega_max_rad_s.z() = kNaN; },
       "omega_max_rad_s"},
      {"negative tau up", [](VehicleParams& p) { p.motor_tau_up_s = -0.01; }, "motor_tau_up_s"},
      {"NaN tau down", [](VehicleParams& p) { p.motor_tau_down_s = kNaN; }, "motor_tau_down_s"},
      {"negative rotor drag", [](VehicleParams& p) { p.rotor_drag_coefficient = -1e-5; },
       "rotor_drag_coefficient"},
      {"too weak to lift", [](VehicleParams& p) { p.f_max_N = 2.0; }, "f_max_N"},
      {"all rotors co-rotating",
       [](VehicleParams& p) {
         for (auto& r : p.rotors) r.spin = Spin::kCcw;
       },
       "rank"},
      {"no drag torque (yaw uncontrollable)",
       [](VehicleParams& p) { p.moment_constant_m = 0.0; }, "moment_constant_m"},
      {"rotors on one line",
       [](VehicleParams& p) {
         for (auto& r : p.rotors) r.position_B.y() = 0.0;
       },
       "rank"},
  };
}

TEST(Validate, RejectsEachBadFieldByName) {
  for (const BadCase& c : badCases()) {
    VehicleParams p = fireflyParams();
    c.spoil(p);
    const std::string msg = validate(p);
    EXPECT_NE(msg.find(c.field), std::string::npos)
        << c.what << ": message '" << msg << "' does not name '" << c.field << "'";
  }
}

TEST(Validate, VehicleConstructorThrowsWithTheSameMessage) {
  for (const BadCase& c : badCases()) {
    VehicleParams p = fireflyParams();
    c.spoil(p);
    try {
      const Vehicle v(p);
      ADD_FAILURE() << c.what << ": no exception";
    } catch (const std::invalid_argument& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("asctec_firefly"), std::string::npos) << msg;
      EXPECT_NE(msg.find(validate(p)), std::string::npos) << msg;
    }
  }
}

TEST(Validate, MessagesCarryTheBadValue) {
  VehicleParams p = fireflyParams();
  p.mass_kg = -3.5;
  EXPECT_NE(validate(p).find("-3.5"), std::string::npos) << validate(p);
  p = fireflyParams();
  p.rotors.resize(3);
  EXPECT_NE(validate(p).find("got 3"), std::string::npos) << validate(p);
}

TEST(Validate, AcceptsBoundaryValues) {
  VehicleParams p = fireflyParams();
  p.f_min_N = 0.0;
  p.motor_tau_up_s = p.motor_tau_down_s = 0.0;  // ideal motors
  p.rotor_drag_coefficient = 0.0;
  p.rotors.resize(4);  // a lopsided but controllable four-rotor subset
  p.f_max_N = 4.0;     // 16 N lifts 15.1 N
  EXPECT_EQ(validate(p), "") << validate(p);
  p.inertia_kgm2(0, 1) = p.inertia_kgm2(1, 0) = 0.001;  // symmetric products of inertia are fine
  EXPECT_EQ(validate(p), "") << validate(p);
}

}  // namespace
