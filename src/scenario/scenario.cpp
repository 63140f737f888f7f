#include "so3nmpc/scenario/scenario.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "so3nmpc/lie/so3.hpp"

namespace so3nmpc {

void applyOptions(const ScenarioOptions& options, Scenario* scenario) {
  if (options.duration_s) {
    const double d = *options.duration_s;
    if (!(std::isfinite(d) && d > 0.0)) {
      std::ostringstream e;
      e << "duration must be a positive number of seconds, got " << d;
      throw std::invalid_argument(e.str());
    }
    scenario->duration_s = d;
  }
  if (!(std::isfinite(options.delay_s) && options.delay_s >= 0.0 && options.delay_s <= 1.0)) {
    std::ostringstream e;
    e << "delay must be in [0, 1] s, got " << options.delay_s << " s";
    throw std::invalid_argument(e.str());
  }
  scenario->plant.seed = options.seed;
  scenario->plant.sensor.delay_s = options.delay_s;
  if (options.noise) scenario->plant.sensor.noise = NoiseSettings::typical();
}

std::string validate(const Scenario& s) {
  std::ostringstream e;
  e << "scenario '" << s.name << "': ";
  if (!(std::isfinite(s.duration_s) && s.duration_s > 0.0)) {
    e << "duration_s must be positive, got " << s.duration_s;
    return e.str();
  }
  if (!(std::isfinite(s.controller_rate_hz) && s.controller_rate_hz > 0.0)) {
    e << "controller_rate_hz must be positive, got " << s.controller_rate_hz;
    return e.str();
  }
  if (!s.make_reference) {
    e << "make_reference is empty";
    return e.str();
  }
  const std::string plant = validate(s.plant);
  if (!plant.empty()) {
    e << "plant." << plant;
    return e.str();
  }
  const double ratio = 1.0 / (s.controller_rate_hz * s.plant.dt_s);
  if (ratio < 1.0 - 1e-9 || std::abs(ratio - std::round(ratio)) > 1e-6) {
    e << "controller period 1/" << s.controller_rate_hz << " s must be a whole number of plant "
      << "steps of " << s.plant.dt_s << " s";
    return e.str();
  }
  if (!so3::isRotation(s.initial_state.R_WB, 1e-9)) {
    e << "initial_state.R_WB is not a rotation";
    return e.str();
  }
  return {};
}

}  // namespace so3nmpc
