#pragma once
// What the controller is told: the truth state, delayed by a whole number of plant steps and
// corrupted by Gaussian noise (attitude noise on the group, R exp(n^)).
#include <cstdint>
#include <random>
#include <vector>

#include "so3nmpc/control/controller.hpp"
#include "so3nmpc/sim/plant_settings.hpp"
#include "so3nmpc/sim/plant_state.hpp"

namespace so3nmpc {

class Sensor {
 public:
  /// Sizes the delay line (round(delay_s / dt_s) + 1 samples) once.
  Sensor(const SensorSettings& settings, double dt_s);

  /// Fills the delay line with `x` (as if the vehicle had been there forever) and seeds the
  /// noise generator.
  void reset(const PlantState& x, double t_s, std::uint64_t seed);
  /// Stores the truth after a plant step.
  void record(const PlantState& x, double t_s);
  /// The sample taken delaySteps() steps ago, with fresh noise; t_s is when it was taken.
  StateEstimate measure();

  int delaySteps() const { return delay_steps_; }

 private:
  SensorSettings settings_;
  int delay_steps_;
  std::vector<StateEstimate> line_;  // ring buffer, sized at construction
  double dt_s_;
  std::size_t head_ = 0;             // newest sample
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace so3nmpc
