#pragma once
// The paper's attitude optimal-control problem, as a definition only (no solver in here):
//
//   min  sum_{k=0}^{N-1} |r_k(x_k, u_k)|^2 + |r_N(x_N)|^2 + soft-constraint penalties
//   s.t. x_0 = x_hat,  x_{k+1} = Phi(x_k, u_k, T_h/N)         (Crouch-Grossman, or RK4)
//        f_min <= u_k <= f_max                                  (hard, k < N)
//        -omega_max <= omega_k <= omega_max                     (soft, k = 1..N)
//        b3(x_N)^T e3 >= cos(theta)                             (soft, terminal cone; the
//                                                               bound is a node parameter)
//
// with the least-squares residuals (all weights diagonal, sqrt taken entry-wise)
//   r_k = [ sqrt(Q_R) e_R; sqrt(Q_omega) e_omega; sqrt(Q_T) (sum f - |T_d|); sqrt(R_U) (f - U_ss) ]
//   r_N = [ sqrt(P_R) e_R; sqrt(P_omega) e_omega ]
//   e_R = 1/2 (R_d^T R - R^T R_d)^vee,  e_omega = omega - R^T R_d omega_d.
// Every residual and constraint is returned with its Jacobian with respect to the 12 embedding
// coordinates X = [b1 b2 b3 omega_B]; a solver maps them to its own coordinates through the
// StateSpace (d/d dx = d/dx * jacobianIntegrate). In the embedding, e_R, e_omega and the cone
// are linear in X: the only nonlinearity of the problem is the dynamics.
#include <memory>

#include "so3nmpc/core/types.hpp"
#include "so3nmpc/integrator/attitude_integrator.hpp"
#include "so3nmpc/model/vehicle.hpp"
#include "so3nmpc/ocp/node_params.hpp"
#include "so3nmpc/ocp/ocp_settings.hpp"
#include "so3nmpc/ocp/state_space.hpp"

namespace so3nmpc::ocp {

/// Rows of the stage residual: 3 (e_R) + 3 (e_omega) + 1 (thrust) + n (rotors).
inline constexpr int kMaxStageResiduals = 7 + kMaxRotors;
/// Rows of the terminal residual.
inline constexpr int kTerminalResiduals = 6;
/// Largest number of constraint rows at one node (3 rates + cone).
inline constexpr int kMaxNodeConstraints = 4;

using StageResidual = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxStageResiduals, 1>;
using StageJx = Eigen::Matrix<double, Eigen::Dynamic, kNx, 0, kMaxStageResiduals, kNx>;
using StageJu =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxStageResiduals, kMaxRotors>;
using TerminalResidual = Eigen::Matrix<double, kTerminalResiduals, 1>;
using TerminalJx = Eigen::Matrix<double, kTerminalResiduals, kNx>;
using ConstraintVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxNodeConstraints, 1>;
using ConstraintJx = Eigen::Matrix<double, Eigen::Dynamic, kNx, 0, kMaxNodeConstraints, kNx>;

/// Bounds and penalty weights of the constraint rows at one node.
struct ConstraintBounds {
  ConstraintVec lower, upper;  ///< +-infinity where a side is absent
  ConstraintVec l1, l2;        ///< soft-constraint penalties (l1 > 0 on every row: all soft)
};

/// The OCP of the paper for one vehicle (see the top of this header). Immutable after
/// construction; every method is const and allocation-free.
class AttitudeOcp {
 public:
  /// Keeps a pointer to `vehicle`, which must outlive the OCP. Throws std::invalid_argument
  /// naming the bad field when `s` is unusable for this vehicle.
  AttitudeOcp(const Vehicle& vehicle, const OcpSettings& s);
  AttitudeOcp(const Vehicle&& vehicle, const OcpSettings& s) = delete;

  const Vehicle& vehicle() const { return *vehicle_; }
  const OcpSettings& settings() const { return settings_; }
  const StateSpace& stateSpace() const { return *state_space_; }
  const AttitudeIntegrator& integrator() const { return integrator_; }

  /// Number of shooting intervals.
  int N() const { return settings_.num_intervals; }
  /// Interval length T_h / N [s].
  double dt() const { return dt_; }
  /// Rotor count.
  int nu() const { return nu_; }
  /// Tangent size of the state (the QP's state size).
  int ndx() const { return state_space_->ndx(); }
  /// Body-rate limits in use [rad/s] (settings, or the vehicle's where the settings say 0).
  const Vec3& omegaMax() const { return omega_max_; }

  int stageResidualSize() const { return 7 + nu_; }
  static constexpr int terminalResidualSize() { return kTerminalResiduals; }
  /// Constraint rows at node k = 0..N (none at k = 0, where the state is fixed).
  int constraintCount(int k) const;

  /// Hover parameters for thrust |T_d| = thrust_N: R_d = I, omega_d = 0, U_ss = |T_d|/n,
  /// the vehicle's thrust bounds, the cone bound cos(cone_angle_rad).
  NodeParams hoverParams(double thrust_N) const;
  /// True when p can be used: finite, R_d a rotation, bounds of the right size with
  /// f_min <= f_max, cone_cos_min in [-1, 1]. Allocation-free (the control path calls it).
  bool isUsable(const NodeParams& p) const;

  /// One interval of the dynamics with its sensitivities A = dx+/dx, B = dx+/du (optional).
  /// False when the integrator rejects the input (non-finite values).
  bool dynamics(const Vec12& x, const RotorVec& u, Vec12* x_next, Mat12* A = nullptr,
                Mat12xU* B = nullptr) const;

  /// Stage residual r_k and, optionally, its Jacobians (embedding coordinates).
  void stageResidual(const NodeParams& p, const Vec12& x, const RotorVec& u, StageResidual* r,
                     StageJx* J_x = nullptr, StageJu* J_u = nullptr) const;
  /// Terminal residual r_N and, optionally, its Jacobian.
  void terminalResidual(const NodeParams& p, const Vec12& x, TerminalResidual* r,
                        TerminalJx* J_x = nullptr) const;

  /// Constraint functions at node k: g = [omega (3 rows, if enabled); b3^T e3 (at k = N, if
  /// enabled)] and their Jacobian. Sized constraintCount(k).
  void constraints(int k, const Vec12& x, ConstraintVec* g, ConstraintJx* G = nullptr) const;
  /// Bounds and penalties of those rows (the cone bound comes from p).
  void constraintBounds(int k, const NodeParams& p, ConstraintBounds* b) const;

  /// |r_k|^2 and |r_N|^2 (the cost of a node without the penalties).
  double stageCost(const NodeParams& p, const Vec12& x, const RotorVec& u) const;
  double terminalCost(const NodeParams& p, const Vec12& x) const;
  /// Penalty l1 s + 1/2 l2 s^2 summed over the rows of node k at x, s the row's violation.
  double constraintPenalty(int k, const NodeParams& p, const Vec12& x) const;

 private:
  const Vehicle* vehicle_;
  OcpSettings settings_;
  int nu_;
  double dt_;
  Vec3 omega_max_;
  std::unique_ptr<StateSpace> state_space_;
  AttitudeIntegrator integrator_;
  Vec3 sqrt_Q_R_, sqrt_Q_omega_, sqrt_P_R_, sqrt_P_omega_;
  double sqrt_Q_T_, sqrt_R_U_;
};

}  // namespace so3nmpc::ocp
