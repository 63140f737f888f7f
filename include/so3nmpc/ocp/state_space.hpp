#pragma once
// How the NMPC measures and applies changes of the attitude state, in the sense of Crocoddyl's
// State: a point is always the 12-element embedding X = [b1 b2 b3 omega_B] (nx = 12), a change
// is a tangent vector of size ndx, and the solver only ever uses
//   integrate(x, dx) = x (+) dx,   diff(x0, x1) = x1 (-) x0,
// and their Jacobians. The QP of a Gauss-Newton step is written in these changes, so its state
// size is ndx and the solver never needs to know which coordinates are in use.
//
// Two spaces are provided:
//  - EuclideanStateSpace (the paper's choice, ndx = 12): x (+) dx = x + dx. The nine entries of R
//    are independent coordinates; only the dynamics keep them on SO(3).
//  - TangentStateSpace (ndx = 6): dx = [delta; d_omega],
//    x (+) dx = [R exp(delta^); omega + d_omega]. Every iterate stays on SO(3) exactly and the
//    QP is half the size.
//
// Jacobian convention: J_x = d(...)/dx is taken with respect to the 12 embedding coordinates
// (ndx x 12 for diff). For the tangent space that derivative only has a meaning along directions
// tangent to SO(3) x R^3 (a change dR = R eps^); the returned matrix is exact there and is the
// natural linear extension (read the skew part of R^T dR) elsewhere. The solver only applies it
// to such directions: sensitivities of the integrator, which maps SO(3) into SO(3).
#include <Eigen/Core>
#include <memory>

#include "so3nmpc/core/types.hpp"

namespace so3nmpc::ocp {

/// Size of a state point (the embedding).
inline constexpr int kNx = 12;
/// Largest tangent size of any state space.
inline constexpr int kMaxNdx = 12;

/// A tangent vector (ndx entries), on the stack.
using TangentVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxNdx, 1>;
/// d integrate / d dx: embedding change per tangent change (12 x ndx).
using IntegrateJacobian = Eigen::Matrix<double, kNx, Eigen::Dynamic, 0, kNx, kMaxNdx>;
/// d diff / d x: tangent change per embedding change (ndx x 12).
using DiffJacobian = Eigen::Matrix<double, Eigen::Dynamic, kNx, 0, kMaxNdx, kNx>;

/// Which state space an OCP uses.
enum class StateSpaceKind {
  kEuclidean,  ///< the paper's 12-dimensional embedding
  kTangent,    ///< minimal coordinates R <- R exp(delta^), ndx = 6
};

/// Stable lower-case name: "euclidean" or "tangent".
const char* toString(StateSpaceKind k);

/// Integrate/difference interface of the attitude state (see the top of this header).
/// Implementations are stateless and allocation-free.
class StateSpace {
 public:
  virtual ~StateSpace() = default;

  virtual StateSpaceKind kind() const = 0;
  /// Size of a point (always 12).
  static constexpr int nx() { return kNx; }
  /// Size of a change.
  virtual int ndx() const = 0;

  /// out = x (+) dx. `out` may alias `x`.
  virtual void integrate(const Vec12& x, const TangentVec& dx, Vec12* out) const = 0;

  /// dx = x1 (-) x0, so that integrate(x0, diff(x0, x1)) == x1 (within the logarithm's domain
  /// for the tangent space: angle(R0^T R1) < pi).
  virtual void diff(const Vec12& x0, const Vec12& x1, TangentVec* dx) const = 0;

  /// d integrate(x, dx) / d dx (12 x ndx).
  virtual void jacobianIntegrate(const Vec12& x, const TangentVec& dx,
                                 IntegrateJacobian* J_dx) const = 0;

  /// d diff(x0, x1) / d x0 and / d x1 (ndx x 12 each; see the convention above). Either output
  /// may be null.
  virtual void jacobianDiff(const Vec12& x0, const Vec12& x1, DiffJacobian* J_x0,
                            DiffJacobian* J_x1) const = 0;

  /// True when integrate is plain addition (J_dx = I, J_x1 = I): the solver skips the products.
  virtual bool isEuclidean() const { return false; }
};

/// The paper's embedding: ndx = 12, x (+) dx = x + dx.
class EuclideanStateSpace final : public StateSpace {
 public:
  StateSpaceKind kind() const override { return StateSpaceKind::kEuclidean; }
  int ndx() const override { return kNx; }
  void integrate(const Vec12& x, const TangentVec& dx, Vec12* out) const override;
  void diff(const Vec12& x0, const Vec12& x1, TangentVec* dx) const override;
  void jacobianIntegrate(const Vec12& x, const TangentVec& dx,
                         IntegrateJacobian* J_dx) const override;
  void jacobianDiff(const Vec12& x0, const Vec12& x1, DiffJacobian* J_x0,
                    DiffJacobian* J_x1) const override;
  bool isEuclidean() const override { return true; }
};

/// Minimal coordinates: ndx = 6, dx = [delta; d_omega], R <- R exp(delta^).
class TangentStateSpace final : public StateSpace {
 public:
  StateSpaceKind kind() const override { return StateSpaceKind::kTangent; }
  int ndx() const override { return 6; }
  void integrate(const Vec12& x, const TangentVec& dx, Vec12* out) const override;
  void diff(const Vec12& x0, const Vec12& x1, TangentVec* dx) const override;
  void jacobianIntegrate(const Vec12& x, const TangentVec& dx,
                         IntegrateJacobian* J_dx) const override;
  void jacobianDiff(const Vec12& x0, const Vec12& x1, DiffJacobian* J_x0,
                    DiffJacobian* J_x1) const override;
};

/// The linear map dR (9 entries, columns b1 b2 b3) -> vee(R^T dR): the body-frame rotation
/// vector eps of a change dR = R eps^ (3 x 9).
Eigen::Matrix<double, 3, 9> bodyTangentOfChange(const Mat3& R);

/// Creates the state space of `kind`.
std::unique_ptr<StateSpace> makeStateSpace(StateSpaceKind kind);

}  // namespace so3nmpc::ocp
