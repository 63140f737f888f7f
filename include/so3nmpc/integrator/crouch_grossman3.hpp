#pragma once
// The 3-stage, order-3 Crouch-Grossman tableau of Owren & Marthinsen (1999), shared by the
// integrator and by the test that checks its order conditions.
namespace so3nmpc::cg3 {

/// Explicit tableau: c2 = a21, c3 = a31 + a32.
inline constexpr double kA21 = 3.0 / 4.0;
inline constexpr double kA31 = 119.0 / 216.0;
inline constexpr double kA32 = 17.0 / 108.0;
inline constexpr double kB1 = 13.0 / 51.0;
inline constexpr double kB2 = -2.0 / 3.0;
inline constexpr double kB3 = 24.0 / 17.0;
inline constexpr double kC1 = 0.0;
inline constexpr double kC2 = 3.0 / 4.0;
inline constexpr double kC3 = 17.0 / 24.0;

}  // namespace so3nmpc::cg3
