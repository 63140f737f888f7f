#include "so3nmpc/sim/plant_settings.hpp"

#include <cmath>
#include <sstream>

namespace so3nmpc {

namespace {
bool finiteNonNegative(double v) { return std::isfinite(v) && v >= 0.0; }
}  // namespace

std::string validate(const PlantSettings& s) {
  std::ostringstream e;
  if (!(std::isfinite(s.dt_s) && s.dt_s > 0.0 && s.dt_s <= 1e-3)) {
    e << "dt_s must be in (0, 0.001] (at least 1 kHz), got " << s.dt_s;
    return e.str();
  }
  const NoiseSettings& n = s.sensor.noise;
  const std::pair<const char*, double> stds[] = {{"position_std_m", n.position_std_m},
                                                 {"velocity_std_m_s", n.velocity_std_m_s},
                                                 {"attitude_std_rad", n.attitude_std_rad},
                                                 {"rate_std_rad_s", n.rate_std_rad_s}};
  for (const auto& [name, value] : stds) {
    if (!finiteNonNegative(value)) {
      e << "sensor.noise." << name << " must be >= 0, got " << value;
      return e.str();
    }
  }
  if (!(finiteNonNegative(s.sensor.delay_s) && s.sensor.delay_s <= 1.0)) {
    e << "sensor.delay_s must be in [0, 1], got " << s.sensor.delay_s;
    return e.str();
  }
  if (!(s.aero.linear_drag_N_s_m.allFinite() && (s.aero.linear_drag_N_s_m.array() >= 0.0).all())) {
    e << "aero.linear_drag_N_s_m must be three numbers >= 0, got ["
      << s.aero.linear_drag_N_s_m.transpose() << "]";
    return e.str();
  }
  if (!s.aero.wind_W.allFinite()) {
    e << "aero.wind_W must be finite, got [" << s.aero.wind_W.transpose() << "]";
    return e.str();
  }
  return {};
}

}  // namespace so3nmpc
