#pragma once
// Reproducible random rotations and vectors for tests, drawn from a caller-seeded std::mt19937.
//
// Uniform numbers come from std::generate_canonical, whose algorithm the standard fixes, so a
// seed gives the same sequence with every standard library (std::uniform_real_distribution
// and std::normal_distribution are implementation-defined).
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>

#include "so3nmpc/core/types.hpp"

namespace so3nmpc::testing {

/// Uniform in [0, 1).
inline double uniform01(std::mt19937& rng) {
  const double u = std::generate_canonical<double, 53>(rng);
  return u < 1.0 ? u : 0.0;  // some libstdc++ versions can round up to exactly 1
}

/// Uniform in [lo, hi).
inline double uniform(std::mt19937& rng, double lo, double hi) {
  return lo + (hi - lo) * uniform01(rng);
}

/// Each entry uniform in [-scale, scale).
inline Vec3 randomVec3(std::mt19937& rng, double scale = 1.0) {
  return Vec3(uniform(rng, -scale, scale), uniform(rng, -scale, scale),
              uniform(rng, -scale, scale));
}

/// Uniform on the unit sphere (Archimedes: z uniform in [-1, 1], azimuth uniform).
inline Vec3 randomUnitVector(std::mt19937& rng) {
  const double z = uniform(rng, -1.0, 1.0);
  const double a = uniform(rng, -M_PI, M_PI);
  const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
  return Vec3(r * std::cos(a), r * std::sin(a), z);
}

/// Unit quaternion uniform on S^3 (Shoemake, "Uniform random rotations", Graphics Gems III).
inline Eigen::Quaterniond randomQuaternion(std::mt19937& rng) {
  const double u1 = uniform01(rng), u2 = uniform01(rng), u3 = uniform01(rng);
  const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
  return Eigen::Quaterniond(b * std::cos(2.0 * M_PI * u3), a * std::sin(2.0 * M_PI * u2),
                            a * std::cos(2.0 * M_PI * u2), b * std::sin(2.0 * M_PI * u3));
}

/// A rotation drawn from the Haar (uniform) measure on SO(3).
inline Mat3 randomRotation(std::mt19937& rng) { return randomQuaternion(rng).toRotationMatrix(); }

/// A rotation vector with uniform axis and angle uniform in [min_angle, max_angle) [rad].
inline Vec3 randomRotationVector(std::mt19937& rng, double min_angle, double max_angle) {
  return randomUnitVector(rng) * uniform(rng, min_angle, max_angle);
}

}  // namespace so3nmpc::testing
