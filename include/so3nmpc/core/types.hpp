#pragma once
// Fixed-size linear-algebra vocabulary shared by every module.
//
// Frames: W is the world frame (z up, gravity along -z), B the body frame (x forward, z along
// the rotor axes). R_WB maps body coordinates to world coordinates; its columns are b1, b2, b3.
// Names carry frames and units: omega_B [rad/s] is the body rate in B, p_W [m] the position in W.
#include <Eigen/Core>

namespace so3nmpc {

/// Compile-time cap on the rotor count: rotor-sized vectors live on the stack.
inline constexpr int kMaxRotors = 8;
/// Standard gravity [m/s^2].
inline constexpr double kGravity = 9.80665;

using Vec3 = Eigen::Vector3d;
using Vec4 = Eigen::Vector4d;
using Mat3 = Eigen::Matrix3d;
using Vec12 = Eigen::Matrix<double, 12, 1>;
using Mat12 = Eigen::Matrix<double, 12, 12>;

/// One entry per rotor (thrusts [N], bounds); dynamic size up to kMaxRotors, never on the heap.
using RotorVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxRotors, 1>;
/// Maps rotor thrusts to the body wrench [total thrust N; moment_B N m] (4 x n).
using AllocationMatrix = Eigen::Matrix<double, 4, Eigen::Dynamic, 0, 4, kMaxRotors>;
/// 12 x n: sensitivity of the 12-element attitude state to rotor thrusts.
using Mat12xU = Eigen::Matrix<double, 12, Eigen::Dynamic, 0, 12, kMaxRotors>;
/// 3 x n.
using Mat3xU = Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxRotors>;

}  // namespace so3nmpc
