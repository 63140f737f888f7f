#pragma once
// The recovery-floor model of tools/recovery_floor.py, in C++ (the Python tool is the spec).
//
// State per trajectory, x = [s (3), w (3), z, vz, f (n)]: s = e3 in body axes (third row of
// R_WB), w the body rate [rad/s], z the altitude [m] (0 at the start), vz [m/s], f the delivered
// rotor thrusts [N]. Commands u (n) are constant over one interval dt, integrated in 1 ms
// substeps: first-order thrust lag (exact exponential, tau up / tau down), J w_dot = M - w x J w,
// s <- exp(-hat(h w)) s (Rodrigues), vz += h (sum f s_z / m - g), z += h vz. g = 9.81.
#include <Eigen/Core>

#include "so3nmpc/model/vehicle.hpp"
#include <string>
#include <vector>

namespace so3floor {

inline constexpr double kG = 9.81;

/// The parts of a vehicle file the floor needs (as tools/vehicle_yaml.py reads them).
struct FloorVehicle {
  std::string name;
  double m = 0.0;
  Eigen::Matrix3d J = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d Jinv = Eigen::Matrix3d::Zero();
  int n = 0;
  /// Rows [T; Mx; My; Mz], column i = (1, y_i, -x_i, -sigma_i k_m), sigma = +1 ccw.
  Eigen::MatrixXd A;
  double fmin = 0.0, fmax = 0.0;
  double tau_up = 0.0, tau_down = 0.0;
};

/// What the floor needs of a vehicle of the library.
FloorVehicle fromVehicle(const so3nmpc::Vehicle& v);

/// Reads a vehicle file with the library's reader (configs/vehicles/*.yaml; its errors name the
/// file, line and field). Throws what that reader throws.
FloorVehicle loadFloorVehicle(const std::string& path);

struct FloorSettings {
  double duration = 2.5;  ///< horizon [s]
  double dt = 0.02;       ///< command interval [s]
  double substep = 0.001; ///< integration step [s] (dt is split into round(dt / substep))
  bool yaw_free_end = false;
  bool no_lag = false;
};

/// End conditions (Python: LEVEL, RATE).
inline const double kLevel = 0.98480775301220802;  // cos(10 deg)
inline constexpr double kRate2 = 0.25;              // |w|^2 <= 0.5^2

class FloorModel {
 public:
  FloorModel(const FloorVehicle& v, const FloorSettings& s);

  int n() const { return v_.n; }
  int nx() const { return 8 + v_.n; }
  int N() const { return N_; }
  double dt() const { return dt_; }
  const FloorVehicle& vehicle() const { return v_; }
  const FloorSettings& settings() const { return set_; }

  /// Initial state: s0 from the quaternion (w x y z, body to world), w0, z = vz = 0, hover f.
  Eigen::VectorXd initialState(const Eigen::Vector4d& q_wxyz, const Eigen::Vector3d& w0) const;

  /// Phi: one command interval from x with command u into xn (may not alias x). zmin_sub, if
  /// given, is lowered to the least z over the substeps.
  void step(const double* x, const double* u, double* xn, double* zmin_sub = nullptr) const;

  /// Central-difference Jacobians of Phi at (x, u): A (nx x nx), B (nx x n), column-major.
  /// Step per column: rel * (1 + |value|).
  void jacobian(const double* x, const double* u, Eigen::MatrixXd* A, Eigen::MatrixXd* B,
                double rel = 1e-6) const;

  /// Structural nonzeros of [dPhi/dx, dPhi/du] (nx x (nx + n)): entries that can be nonzero.
  bool structural(int row, int col) const;

  /// Forward simulation of U (N x n, row k = interval k) from x0: z at each interval end,
  /// the end state, and the least z over the substeps.
  struct Rollout {
    std::vector<double> z_end;   ///< N values
    std::vector<Eigen::VectorXd> xs;  ///< N + 1 node states
    double zmin_nodes = 0.0;     ///< min(0, min z_end)
    double zmin_sub = 0.0;
    Eigen::VectorXd x_end;
  };
  Rollout simulate(const Eigen::VectorXd& x0, const Eigen::MatrixXd& U) const;

  /// End constraints, >= 0 when met: [s_z - cos 10 deg, 0.25 - |w|^2 (or wx^2 + wy^2), vz].
  Eigen::Vector3d endConstraints(const Eigen::VectorXd& x_end) const;
  double endViolation(const Eigen::VectorXd& x_end) const;

 private:
  FloorVehicle v_;
  FloorSettings set_;
  int N_ = 0, sub_ = 1;
  double dt_ = 0.02, h_ = 0.001, eu_ = 0.0, ed_ = 0.0;
  Eigen::Matrix<double, 3, Eigen::Dynamic> Am_;  ///< moment rows of A
};

/// One starting guess: commands (N x n) and a name.
struct Guess {
  std::string name;
  Eigen::MatrixXd U;
  double loss = 0.0;       ///< forward-simulated loss (nodes) of U
  double violation = 0.0;  ///< its end violation
};

/// The Python tool's feedback-law family (kp, alpha fraction, kd, kv, yaw weight, gyroscopic
/// cancellation, axis when exactly upside down), every member simulated; sorted as the Python
/// tool ranks them: (violation > 1e-3, violation or loss) ascending.
std::vector<Guess> feedbackGuesses(const FloorModel& model, const Eigen::VectorXd& x0);

/// Commands of a simulator log.csv (thrust_cmd_i_N) from t >= t_event, averaged per dt interval;
/// intervals past the log's end hold the last command. Throws std::runtime_error.
Guess logGuess(const FloorModel& model, const Eigen::VectorXd& x0, const std::string& path,
               double t_event = 0.5);

/// One CSV line split at commas outside double quotes (quotes dropped, CR dropped).
std::vector<std::string> splitCsv(const std::string& line);

/// Bounded least squares A f = b, lo <= f <= hi (the Python tool's box_lsq).
Eigen::VectorXd boxLsq(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, double lo, double hi);

}  // namespace so3floor
