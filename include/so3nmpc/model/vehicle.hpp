#pragma once
// The const vehicle model: parameters plus everything derived from them once (allocation,
// inverse inertia, opposite rotors). Shared read-only by controllers and the plant.
#include <array>

#include "so3nmpc/core/types.hpp"
#include "so3nmpc/model/vehicle_params.hpp"

namespace so3nmpc {

class Vehicle {
 public:
  /// Throws std::invalid_argument with validate()'s message if `p` is not usable.
  explicit Vehicle(const VehicleParams& p);

  const VehicleParams& params() const { return params_; }
  int rotorCount() const { return n_; }
  double mass() const { return params_.mass_kg; }
  const Mat3& inertia() const { return J_; }
  const Mat3& inertiaInverse() const { return J_inv_; }

  /// Rows: total thrust [N], then moment_B [N m]; column i is rotor i's unit-thrust effect.
  const AllocationMatrix& allocation() const { return A_; }
  /// The moment rows of allocation() (3 x n).
  Mat3xU momentAllocation() const { return A_.bottomRows<3>(); }

  /// [T; M_B] produced by rotor thrusts f [N].
  Vec4 wrench(const RotorVec& f) const { return A_ * f; }

  /// The rotor whose hub is closest to the mirror image -r_i of rotor i (itself if none is).
  int oppositeRotor(int i) const { return opposite_[static_cast<std::size_t>(i)]; }

  RotorVec fMin() const { return RotorVec::Constant(n_, params_.f_min_N); }
  RotorVec fMax() const { return RotorVec::Constant(n_, params_.f_max_N); }
  /// Equal-thrust hover [N per rotor].
  double hoverThrustPerRotor() const { return params_.mass_kg * kGravity / n_; }

 private:
  VehicleParams params_;
  int n_;
  Mat3 J_, J_inv_;
  AllocationMatrix A_;
  std::array<int, kMaxRotors> opposite_{};
};

}  // namespace so3nmpc
