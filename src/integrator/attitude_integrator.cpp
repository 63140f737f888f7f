#include "so3nmpc/integrator/attitude_integrator.hpp"

#include <cmath>
#include <stdexcept>

namespace so3nmpc {

AttitudeIntegrator::AttitudeIntegrator(const Vehicle& vehicle, IntegratorSettings s)
    : vehicle_(&vehicle), settings_(s) {
  const std::string err = validate(s);
  if (!err.empty()) throw std::invalid_argument("AttitudeIntegrator: " + err);
  rate_input_ = vehicle.inertiaInverse() * vehicle.momentAllocation();
}

bool AttitudeIntegrator::step(const Vec12& x, const RotorVec& f, double h, Vec12* x_next,
                              Mat12* A, Mat12xU* B) const {
  const int n = vehicle_->rotorCount();
  if (f.size() != n || !x.allFinite() || !f.allFinite() || !std::isfinite(h)) {
    // A defined, finite answer: the caller is told by the return value not to use it.
    if (x_next) *x_next = x.allFinite() ? x : Vec12::Zero();
    if (A) A->setIdentity();
    if (B) B->setZero(12, n);
    return false;
  }
  // The moment is constant over the interval (zero-order hold), so its rate effect is too.
  const Vec3 u = rate_input_ * f;
  if (settings_.substeps == 1) {
    singleStep(x, f, u, h, x_next, A, B);
    return true;
  }
  const double hs = h / settings_.substeps;
  const bool sens = A != nullptr || B != nullptr;
  Vec12 xs = x;
  Vec12 xn;
  Mat12 As;
  Mat12xU Bs;
  if (A) A->setIdentity();
  if (B) B->setZero(12, n);
  for (int s = 0; s < settings_.substeps; ++s) {
    // B needs each substep's A even when the caller did not ask for the total A.
    singleStep(xs, f, u, hs, &xn, sens ? &As : nullptr, B ? &Bs : nullptr);
    if (B) *B = As * *B + Bs;
    if (A) *A = As * *A;
    xs = xn;
  }
  if (x_next) *x_next = xs;
  return true;
}

void AttitudeIntegrator::singleStep(const Vec12& x, const RotorVec& f, const Vec3& u, double h,
                                    Vec12* x_next, Mat12* A, Mat12xU* B) const {
  Vec12 xn;
  if (settings_.type == IntegratorType::kRk4) {
    rk4(x, f, h, &xn, A, B);
  } else {
    crouchGrossman3(x, u, h, &xn, A, B);
  }
  if (x_next) *x_next = xn;
}

}  // namespace so3nmpc
