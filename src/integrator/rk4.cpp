// Classical RK4 on the 12-element embedding, the comparison scheme: it treats the nine R
// entries as a flat vector, so R drifts off SO(3) by the local truncation error each step.
//
// Sensitivities by differentiating each stage: with x_i the stage points and F_i = df/dx(x_i),
// dk_i/dx = F_i dx_i/dx and dk_i/df = F_i dx_i/df + df/du (the latter constant).
#include "so3nmpc/integrator/attitude_integrator.hpp"
#include "so3nmpc/model/attitude_dynamics.hpp"

namespace so3nmpc {

void AttitudeIntegrator::rk4(const Vec12& x, const RotorVec& f, double h, Vec12* x_next, Mat12* A,
                             Mat12xU* B) const {
  const Vehicle& v = *vehicle_;
  const double h2 = 0.5 * h;
  Vec12 k1, k2, k3, k4;
  if (A == nullptr && B == nullptr) {
    attitudeDynamics(v, x, f, &k1);
    attitudeDynamics(v, x + h2 * k1, f, &k2);
    attitudeDynamics(v, x + h2 * k2, f, &k3);
    attitudeDynamics(v, x + h * k3, f, &k4);
    *x_next = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    return;
  }
  Mat12 F;
  Mat12xU Fu;
  // D_i = dk_i/dx, E_i = dk_i/df.
  attitudeDynamics(v, x, f, &k1, &F, &Fu);
  const Mat12 D1 = F;
  const Mat12xU E1 = Fu;
  attitudeDynamics(v, x + h2 * k1, f, &k2, &F);
  const Mat12 D2 = F + h2 * (F * D1);
  const Mat12xU E2 = h2 * (F * E1) + Fu;
  attitudeDynamics(v, x + h2 * k2, f, &k3, &F);
  const Mat12 D3 = F + h2 * (F * D2);
  const Mat12xU E3 = h2 * (F * E2) + Fu;
  attitudeDynamics(v, x + h * k3, f, &k4, &F);
  *x_next = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  if (A) {
    const Mat12 D4 = F + h * (F * D3);
    *A = Mat12::Identity() + (h / 6.0) * (D1 + 2.0 * D2 + 2.0 * D3 + D4);
  }
  if (B) {
    const Mat12xU E4 = h * (F * E3) + Fu;
    *B = (h / 6.0) * (E1 + 2.0 * E2 + 2.0 * E3 + E4);
  }
}

}  // namespace so3nmpc
