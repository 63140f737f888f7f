#pragma once
// The discrete shooting map of the attitude NMPC and its sensitivities.
//
// State X = [b1 b2 b3 omega_B] (12 entries, R_WB column-major, see model/attitude_dynamics.hpp),
// rotor thrusts f [N] held constant over the interval (zero-order hold). step() returns
// X+ = Phi(X, f, h) and, on request, A = dX+/dX (12 x 12, the nine R entries treated as
// independent coordinates of the embedding) and B = dX+/df (12 x n).
#include "so3nmpc/core/types.hpp"
#include "so3nmpc/integrator/integrator_settings.hpp"
#include "so3nmpc/model/vehicle.hpp"

namespace so3nmpc {

class AttitudeIntegrator {
 public:
  /// Keeps a pointer to `vehicle`, which must outlive the integrator. Throws
  /// std::invalid_argument naming the field if `s` is invalid (see validate()).
  AttitudeIntegrator(const Vehicle& vehicle, IntegratorSettings s = {});
  /// A temporary vehicle would dangle.
  AttitudeIntegrator(const Vehicle&& vehicle, IntegratorSettings s = {}) = delete;

  /// One interval of length h [s] with thrusts f held constant. A and B are optional; x_next
  /// may alias x. Allocation-free. Returns false, and writes x_next = x, A = I, B = 0, when f does not have
  /// vehicle().rotorCount() entries or x, f or h is not finite; true otherwise.
  bool step(const Vec12& x, const RotorVec& f, double h, Vec12* x_next, Mat12* A = nullptr,
            Mat12xU* B = nullptr) const;

  const IntegratorSettings& settings() const { return settings_; }
  const Vehicle& vehicle() const { return *vehicle_; }

 private:
  void crouchGrossman3(const Vec12& x, const Vec3& u, double h, Vec12* x_next, Mat12* A,
                       Mat12xU* B) const;
  void rk4(const Vec12& x, const RotorVec& f, double h, Vec12* x_next, Mat12* A,
           Mat12xU* B) const;
  void singleStep(const Vec12& x, const RotorVec& f, const Vec3& u, double h, Vec12* x_next,
                  Mat12* A, Mat12xU* B) const;

  const Vehicle* vehicle_;
  IntegratorSettings settings_;
  Mat3xU rate_input_;  ///< J^-1 * moment allocation: d omega_dot / d f (3 x n)
};

}  // namespace so3nmpc
