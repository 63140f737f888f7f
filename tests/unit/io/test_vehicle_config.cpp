// The YAML vehicle loader: every shipped config loads (firefly.yaml is exactly fireflyParams()),
// every bad fixture is rejected with the field, value, file and line, and the schema's options
// (both rotor forms, full inertia, rotor-speed limits, defaults) mean what firefly.yaml says.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "so3nmpc/io/config_error.hpp"
#include "so3nmpc/io/vehicle_config.hpp"
#include "so3nmpc/model/vehicle.hpp"

namespace {

using namespace so3nmpc;
namespace fs = std::filesystem;

const fs::path kVehicles = fs::path(SO3NMPC_CONFIG_DIR) / "vehicles";
const fs::path kBad = fs::path(SO3NMPC_FIXTURE_DIR) / "vehicles";
constexpr double kDeg = M_PI / 180.0;

void expectSameVehicle(const VehicleParams& a, const VehicleParams& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.mass_kg, b.mass_kg);
  EXPECT_EQ(a.inertia_kgm2, b.inertia_kgm2);
  ASSERT_EQ(a.rotorCount(), b.rotorCount());
  for (std::size_t i = 0; i < a.rotors.size(); ++i) {
    EXPECT_LT((a.rotors[i].position_B - b.rotors[i].position_B).norm(), 1e-15) << "rotor " << i;
    EXPECT_EQ(a.rotors[i].spin, b.rotors[i].spin) << "rotor " << i;
  }
  EXPECT_EQ(a.thrust_constant, b.thrust_constant);
  EXPECT_EQ(a.moment_constant_m, b.moment_constant_m);
  EXPECT_EQ(a.f_min_N, b.f_min_N);
  EXPECT_EQ(a.f_max_N, b.f_max_N);
  EXPECT_LT((a.omega_max_rad_s - b.omega_max_rad_s).norm(), 1e-13);
  EXPECT_EQ(a.motor_tau_up_s, b.motor_tau_up_s);
  EXPECT_EQ(a.motor_tau_down_s, b.motor_tau_down_s);
  EXPECT_EQ(a.rotor_drag_coefficient, b.rotor_drag_coefficient);
}

// A valid vehicle as text, for tests that vary one thing.
const char* kQuad = R"(
mass_kg: 1.0
inertia_kgm2: [0.01, 0.01, 0.02]
rotors:
  - {x_m: 0.14, y_m: 0.14, spin: ccw}
  - {x_m: -0.14, y_m: 0.14, spin: cw}
  - {x_m: -0.14, y_m: -0.14, z_m: 0.03, spin: ccw}
  - {x_m: 0.14, y_m: -0.14, spin: cw}
thrust_constant_N_s2_per_rad2: 8.5e-6
moment_constant_m: 0.016
f_max_N: 6.0
body_rate_max_rad_s: 12.0
)";

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t pos = text.find(from);
  if (pos == std::string::npos) throw std::logic_error("test text lacks '" + from + "'");
  return text.replace(pos, from.size(), to);
}

ConfigError parseError(const std::string& text, const std::string& source = "inline.yaml") {
  try {
    parseVehicleConfig(text, source);
  } catch (const ConfigError& e) {
    return e;
  }
  throw std::logic_error("expected a ConfigError");
}

// ----------------------------------------------------------------------------- shipped files

TEST(ShippedVehicleConfigs, FireflyYamlIsFireflyParams) {
  expectSameVehicle(loadVehicleConfig((kVehicles / "firefly.yaml").string()), fireflyParams());
}

TEST(ShippedVehicleConfigs, EveryFileLoadsIntoAUsableVehicle) {
  int count = 0;
  for (const auto& entry : fs::directory_iterator(kVehicles)) {
    if (entry.path().extension() != ".yaml") continue;
    ++count;
    SCOPED_TRACE(entry.path().string());
    const VehicleParams p = loadVehicleConfig(entry.path().string());
    EXPECT_EQ(validate(p), "");
    EXPECT_FALSE(p.name.empty());
    const Vehicle v(p);
    // Thrust-to-weight ratio at least 1.5: every shipped vehicle can manoeuvre.
    EXPECT_GT(v.rotorCount() * p.f_max_N / (p.mass_kg * kGravity), 1.5);
    EXPECT_LT(v.wrench(RotorVec::Constant(v.rotorCount(), 1.0)).tail<3>().norm(), 1e-12);
  }
  EXPECT_EQ(count, 4);
}

TEST(ShippedVehicleConfigs, RotorsFireflyDerivesFMaxFromTheRotorSpeed) {
  const VehicleParams p = loadVehicleConfig((kVehicles / "rotors_firefly.yaml").string());
  EXPECT_EQ(p.mass_kg, 1.56779);
  EXPECT_EQ(p.inertia_kgm2, Mat3(Vec3(0.0347563, 0.0458929, 0.0977).asDiagonal()));
  EXPECT_DOUBLE_EQ(p.f_max_N, 8.54858e-6 * 838.0 * 838.0);
  EXPECT_NEAR(p.f_max_N, 6.0032, 1e-4);
  EXPECT_EQ(p.moment_constant_m, 0.016);
  // Same geometry as the paper's Firefly.
  const VehicleParams f = fireflyParams();
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_LT((p.rotors[i].position_B - f.rotors[i].position_B).norm(), 1e-15);
    EXPECT_EQ(p.rotors[i].spin, f.rotors[i].spin);
  }
}

TEST(ShippedVehicleConfigs, IrisHasPx4RotorOrderAndSpins) {
  const VehicleParams p = loadVehicleConfig((kVehicles / "iris.yaml").string());
  ASSERT_EQ(p.rotorCount(), 4);
  const Vec3 pos[] = {{0.13, -0.22, 0}, {-0.13, 0.20, 0}, {0.13, 0.22, 0}, {-0.13, -0.20, 0}};
  const Spin spin[] = {Spin::kCcw, Spin::kCcw, Spin::kCw, Spin::kCw};
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(p.rotors[i].position_B, pos[i]) << "rotor " << i;
    EXPECT_EQ(p.rotors[i].spin, spin[i]) << "rotor " << i;
  }
  EXPECT_DOUBLE_EQ(p.f_max_N, 5.84e-6 * 1100.0 * 1100.0);
  EXPECT_EQ(p.moment_constant_m, 0.06);
  EXPECT_EQ(p.inertia_kgm2, Mat3(Vec3(0.029125, 0.029125, 0.055225).asDiagonal()));
  const Vehicle v(p);
  EXPECT_EQ(v.oppositeRotor(0), 1);
  EXPECT_EQ(v.oppositeRotor(2), 3);
}

TEST(ShippedVehicleConfigs, OctoUsesPerAxisRatesAndAnIdleSpeed) {
  const VehicleParams p = loadVehicleConfig((kVehicles / "octo_x.yaml").string());
  ASSERT_EQ(p.rotorCount(), 8);
  EXPECT_LT((p.omega_max_rad_s - Vec3(800, 800, 400) * kDeg).norm(), 1e-13);
  EXPECT_DOUBLE_EQ(p.f_min_N, 8.54858e-6 * 100.0 * 100.0);
  const Vehicle v(p);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(v.oppositeRotor(i), (i + 4) % 8);
}

// ----------------------------------------------------------------------------- bad fixtures

struct Expectation {
  std::string field, message;
};

Expectation readExpectation(const fs::path& file) {
  std::ifstream in(file);
  Expectation x;
  bool has_field = false, has_message = false;
  for (std::string line; std::getline(in, line);) {
    const std::string f = "# expect-field:", m = "# expect-message:";
    auto value = [&](const std::string& tag) {
      std::string v = line.substr(tag.size());
      v.erase(0, v.find_first_not_of(' '));
      return v;
    };
    if (line.rfind(f, 0) == 0) x.field = value(f), has_field = true;
    if (line.rfind(m, 0) == 0) x.message = value(m), has_message = true;
  }
  if (!has_field || !has_message) throw std::logic_error(file.string() + " lacks expect- lines");
  return x;
}

TEST(BadVehicleConfigs, EachIsRejectedNamingFileFieldAndProblem) {
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(kBad))
    if (entry.path().extension() == ".yaml") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  ASSERT_GE(files.size(), 25u);
  for (const fs::path& file : files) {
    SCOPED_TRACE(file.filename().string());
    const Expectation x = readExpectation(file);
    try {
      loadVehicleConfig(file.string());
      ADD_FAILURE() << "accepted";
    } catch (const ConfigError& e) {
      const std::string what = e.what();
      EXPECT_EQ(e.field(), x.field) << what;
      EXPECT_NE(what.find(x.message), std::string::npos) << what;
      EXPECT_EQ(what.rfind(file.string(), 0), 0u) << what;  // starts with the path
      if (!x.field.empty()) {
        EXPECT_GT(e.line(), 3) << what;  // past the three comment lines
        EXPECT_NE(what.find(": " + x.field + ": "), std::string::npos) << what;
      }
    }
  }
}

TEST(BadVehicleConfigs, ErrorPointsAtTheOffendingLine) {
  const fs::path file = kBad / "angle_not_a_number.yaml";
  try {
    loadVehicleConfig(file.string());
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.line(), 11);  // the third rotor's line
    EXPECT_EQ(std::string(e.what()),
              file.string() + ":11: rotors[2].angle_deg: expected a number, got 'south'");
    EXPECT_EQ(e.source(), file.string());
    EXPECT_EQ(e.problem(), "expected a number, got 'south'");
  }
}

TEST(BadVehicleConfigs, UnknownKeyListsTheAllowedOnes) {
  const ConfigError e = parseError(replaced(kQuad, "mass_kg:", "mass:"));
  EXPECT_EQ(e.field(), "mass");
  const std::string what = e.what();
  for (const char* key : {"mass_kg", "inertia_kgm2", "rotors", "f_max_N", "body_rate_max_deg_s",
                          "rotor_drag_coefficient_N_s2_per_rad_m"})
    EXPECT_NE(what.find(key), std::string::npos) << key << " missing from: " << what;
}

TEST(BadVehicleConfigs, MissingFileIsAConfigError) {
  const std::string path = (kBad / "no_such_vehicle.yaml").string();
  try {
    loadVehicleConfig(path);
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.source(), path);
    EXPECT_NE(std::string(e.what()).find("no such file"), std::string::npos);
  }
  EXPECT_THROW(loadVehicleConfig(kBad.string()), ConfigError);  // a directory
}

TEST(BadVehicleConfigs, ErrorsAreRuntimeErrors) {
  EXPECT_THROW(parseVehicleConfig("mass_kg: [", "x"), std::runtime_error);
  const ConfigError e("a.yaml", "", "whole-document problem");
  EXPECT_STREQ(e.what(), "a.yaml: whole-document problem");
}

TEST(BadVehicleConfigs, TooWeakWithRotorSpeedNamesTheSpeedKey) {
  const ConfigError e =
      parseError(replaced(kQuad, "f_max_N: 6.0", "rotor_speed_max_rad_s: 400"));  // 1.36 N
  EXPECT_EQ(e.field(), "rotor_speed_max_rad_s") << e.what();
  EXPECT_NE(std::string(e.what()).find("cannot lift"), std::string::npos) << e.what();
}

// ----------------------------------------------------------------------------- schema options

TEST(VehicleConfigSchema, ExplicitRotorsFullInertiaAndDefaults) {
  const VehicleParams p = parseVehicleConfig(kQuad, "configs/my_quad.yaml");
  EXPECT_EQ(p.name, "my_quad");  // the file stem when no name is given
  ASSERT_EQ(p.rotorCount(), 4);
  EXPECT_EQ(p.rotors[2].position_B, Vec3(-0.14, -0.14, 0.03));
  EXPECT_EQ(p.rotors[0].position_B.z(), 0.0);
  EXPECT_EQ(p.rotors[1].spin, Spin::kCw);
  EXPECT_EQ(p.omega_max_rad_s, Vec3::Constant(12.0));
  EXPECT_EQ(p.f_min_N, 0.0);
  EXPECT_EQ(p.motor_tau_up_s, 0.0);
  EXPECT_EQ(p.motor_tau_down_s, 0.0);
  EXPECT_EQ(p.rotor_drag_coefficient, 0.0);

  const VehicleParams full = parseVehicleConfig(
      replaced(kQuad, "inertia_kgm2: [0.01, 0.01, 0.02]",
               "inertia_kgm2: [[0.01, 0.001, 0], [0.001, 0.01, 0], [0, 0, 0.02]]"),
      "full");
  EXPECT_EQ(full.inertia_kgm2(0, 1), 0.001);
  EXPECT_EQ(full.inertia_kgm2(1, 0), 0.001);
  EXPECT_EQ(full.inertia_kgm2(2, 2), 0.02);
}

TEST(VehicleConfigSchema, AngleRotorsAreOnTheArmCircle) {
  const std::string text = R"(
name: ring
mass_kg: 1.0
inertia_kgm2: [0.01, 0.01, 0.02]
arm_length_m: 0.25
rotors:
  - {angle_deg: 0, spin: ccw}
  - {angle_deg: 90, spin: cw}
  - {angle_deg: 180, spin: ccw}
  - {angle_deg: 270, spin: cw}
thrust_constant_N_s2_per_rad2: 8.5e-6
moment_constant_m: 0.016
rotor_speed_max_rad_s: 900
rotor_speed_min_rad_s: 50
body_rate_max_deg_s: [100, 200, 300]
motor_tau_up_s: 0.01
motor_tau_down_s: 0.03
rotor_drag_coefficient_N_s2_per_rad_m: 1e-4
)";
  const VehicleParams p = parseVehicleConfig(text, "ring.yaml");
  EXPECT_EQ(p.name, "ring");
  EXPECT_LT((p.rotors[0].position_B - Vec3(0.25, 0, 0)).norm(), 1e-15);
  EXPECT_LT((p.rotors[1].position_B - Vec3(0, 0.25, 0)).norm(), 1e-15);
  EXPECT_LT((p.rotors[3].position_B - Vec3(0, -0.25, 0)).norm(), 1e-15);
  EXPECT_DOUBLE_EQ(p.f_max_N, 8.5e-6 * 900 * 900);
  EXPECT_DOUBLE_EQ(p.f_min_N, 8.5e-6 * 50 * 50);
  EXPECT_LT((p.omega_max_rad_s - Vec3(100, 200, 300) * kDeg).norm(), 1e-14);
  EXPECT_EQ(p.motor_tau_up_s, 0.01);
  EXPECT_EQ(p.motor_tau_down_s, 0.03);
  EXPECT_EQ(p.rotor_drag_coefficient, 1e-4);
}

TEST(VehicleConfigSchema, RejectsOutOfRangeOptionalValues) {
  EXPECT_EQ(parseError(std::string(kQuad) + "motor_tau_up_s: -0.1\n").field(), "motor_tau_up_s");
  EXPECT_EQ(parseError(std::string(kQuad) + "rotor_drag_coefficient_N_s2_per_rad_m: -1\n").field(),
            "rotor_drag_coefficient_N_s2_per_rad_m");
  EXPECT_EQ(parseError(std::string(kQuad) + "name: [a, b]\n").field(), "name");
  EXPECT_EQ(parseError(replaced(kQuad, "body_rate_max_rad_s: 12.0", "body_rate_max_rad_s: [1, 0, 1]"))
                .field(),
            "body_rate_max_rad_s[1]");
  EXPECT_EQ(parseError(replaced(kQuad, "body_rate_max_rad_s: 12.0\n", "")).field(),
            "body_rate_max_deg_s");
  EXPECT_EQ(parseError(replaced(kQuad, "x_m: 0.14, y_m: 0.14", "x_m: 0.14")).field(), "rotors[0].y_m");
  EXPECT_EQ(parseError(replaced(kQuad, "inertia_kgm2: [0.01, 0.01, 0.02]",
                                "inertia_kgm2: [[0.01, 0], [0, 0.01], [0, 0]]"))
                .field(),
            "inertia_kgm2[0]");
  EXPECT_EQ(parseError(replaced(kQuad, "[0.01, 0.01, 0.02]", "[0.01, 0.0, 0.02]")).field(),
            "inertia_kgm2[1]");
}

}  // namespace
