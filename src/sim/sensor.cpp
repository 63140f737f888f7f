#include "so3nmpc/sim/sensor.hpp"

#include <cmath>

#include "so3nmpc/lie/so3.hpp"

namespace so3nmpc {

Sensor::Sensor(const SensorSettings& settings, double dt_s)
    : settings_(settings),
      delay_steps_(static_cast<int>(std::lround(settings.delay_s / dt_s))),
      line_(static_cast<std::size_t>(delay_steps_ + 1)),
      dt_s_(dt_s) {}

void Sensor::reset(const PlantState& x, double t_s, std::uint64_t seed) {
  rng_.seed(seed);
  normal_.reset();
  // Oldest first, so the sample read before any step is stamped t_s - delay.
  const std::size_t n = line_.size();
  for (std::size_t k = 0; k < n; ++k) {
    head_ = (k + n - 1) % n;  // record() writes at head_ + 1 = k
    record(x, t_s - dt_s_ * static_cast<double>(n - 1 - k));
  }
}

void Sensor::record(const PlantState& x, double t_s) {
  head_ = (head_ + 1) % line_.size();
  StateEstimate& s = line_[head_];
  s.t_s = t_s;
  s.p_W = x.p_W;
  s.v_W = x.v_W;
  s.R_WB = x.R_WB;
  s.omega_B = x.omega_B;
}

StateEstimate Sensor::measure() {
  // The slot after the newest is the oldest: delay_steps_ records ago.
  StateEstimate s = line_[(head_ + 1) % line_.size()];
  const NoiseSettings& n = settings_.noise;
  if (!n.any()) return s;
  auto gauss = [this](double sigma) {
    return Vec3(sigma * normal_(rng_), sigma * normal_(rng_), sigma * normal_(rng_));
  };
  if (n.position_std_m > 0.0) s.p_W += gauss(n.position_std_m);
  if (n.velocity_std_m_s > 0.0) s.v_W += gauss(n.velocity_std_m_s);
  if (n.attitude_std_rad > 0.0) s.R_WB = s.R_WB * so3::exp(gauss(n.attitude_std_rad));
  if (n.rate_std_rad_s > 0.0) s.omega_B += gauss(n.rate_std_rad_s);
  return s;
}

}  // namespace so3nmpc
