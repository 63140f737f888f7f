#pragma once
// From a body wrench [T; M_B] to rotor thrusts inside [f_min, f_max].
//
// kPrioritized: if the minimum-norm exact solution A^+ w fits the bounds it is returned
// (exact). Otherwise a box-constrained weighted least-squares problem
//   min_f  sum_k w_k ((A f - w)_k / s_k)^2 + eps |(f - A^+ w) / f_max|^2,  f_lo <= f <= f_hi
// is solved exactly by a primal active-set method, with s_k the largest magnitude axis k can
// reach and weights roll = pitch >> thrust >> yaw, so under saturation roll/pitch are kept
// first, then thrust, and yaw is given up first.
// kPseudoInverseClip: A^+ w clipped to the bounds (RotorS's baseline).
#include "so3nmpc/core/types.hpp"
#include "so3nmpc/model/vehicle.hpp"

namespace so3nmpc {

enum class AllocationMethod { kPrioritized, kPseudoInverseClip };

/// Relative weights of the prioritised allocation (per axis, on normalised residuals).
struct AllocationWeights {
  double roll_pitch = 1e4;
  double thrust = 1e2;
  double yaw = 1.0;
  double regularization = 1e-6;  ///< eps: picks one solution when several are optimal
};

/// s_k: the largest |axis k| of [T; M_B] the rotors can produce (thrust in [0, f_max] each):
/// the scale the prioritised allocation normalises residuals by.
Vec4 axisRanges(const Vehicle& vehicle);

/// Parses "prioritized" / "pseudo_inverse_clip"; throws std::invalid_argument otherwise.
AllocationMethod allocationMethodFromString(const char* name);
const char* toString(AllocationMethod m);

class WrenchAllocator {
 public:
  /// Throws std::invalid_argument if a weight is not positive and finite.
  explicit WrenchAllocator(const Vehicle& vehicle,
                           AllocationMethod method = AllocationMethod::kPrioritized,
                           const AllocationWeights& weights = {});

  /// Rotor thrusts for `wrench` = [T N; M_B N m]; always finite and inside the bounds (a
  /// non-finite wrench gives the lower bounds). Allocates nothing.
  RotorVec allocate(const Vec4& wrench);

  /// Changes rotor i's bounds (e.g. [0, 0] for a failed rotor); clamped to [f_min, f_max].
  void setRotorBounds(int rotor, double lower_N, double upper_N);
  /// Back to [f_min, f_max] for every rotor.
  void resetBounds();

  const RotorVec& lowerBounds() const { return lo_; }
  const RotorVec& upperBounds() const { return hi_; }
  AllocationMethod method() const { return method_; }
  /// Active-set iterations of the last call (0 when the exact solution fit).
  int lastIterations() const { return iterations_; }
  /// Whether the last call's result has a rotor on a bound it did not want to be on.
  bool lastSaturated() const { return saturated_; }

 private:
  using PinvMatrix = Eigen::Matrix<double, Eigen::Dynamic, 4, 0, kMaxRotors, 4>;
  using RotorMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxRotors, kMaxRotors>;

  RotorVec solveBoxQp(const RotorVec& g, const RotorVec& start);

  int n_;
  AllocationMethod method_;
  double f_min_, f_max_;
  AllocationMatrix A_;
  PinvMatrix A_pinv_;
  Vec4 D_;           // sqrt(w_k) / s_k
  double eps_;       // eps / f_max^2
  RotorMat H_;       // (D A)^T (D A) + eps I
  RotorVec lo_, hi_;
  int iterations_ = 0;
  bool saturated_ = false;
};

}  // namespace so3nmpc
