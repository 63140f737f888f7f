// A downstream project: builds the default vehicle's allocation and checks hover thrust.
#include <cstdio>
#include <so3nmpc/lie/so3.hpp>
#include <so3nmpc/model/vehicle.hpp>

int main() {
  const so3nmpc::VehicleParams p = so3nmpc::fireflyParams();
  const so3nmpc::Vehicle v(p);
  const double hover = p.mass_kg * so3nmpc::kGravity / p.rotorCount();
  const so3nmpc::RotorVec f = so3nmpc::RotorVec::Constant(p.rotorCount(), hover);
  const auto w = v.wrench(f);
  const double angle = so3nmpc::so3::angle(so3nmpc::so3::exp(so3nmpc::Vec3(0.1, 0.2, 0.3)));
  std::printf("hover thrust %.4f N, moment norm %.2e, angle %.4f\n", w(0), w.tail<3>().norm(), angle);
  return (w.tail<3>().norm() < 1e-9 && angle > 0.37 && angle < 0.38) ? 0 : 1;
}
