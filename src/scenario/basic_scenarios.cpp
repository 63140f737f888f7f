// The foundation's scenarios: hover and a 1 m position step.
#include "so3nmpc/control/reference.hpp"
#include "so3nmpc/scenario/registry.hpp"

namespace so3nmpc {

Scenario makeHoverScenario(const ScenarioOptions& options) {
  Scenario s;
  s.name = "hover";
  s.description = "start level at rest at 1 m and hold the position for 10 s";
  s.duration_s = 10.0;
  const Vec3 p(0.0, 0.0, 1.0);
  s.initial_state = hoverState(p);
  s.make_reference = [p] { return std::make_unique<ConstantReference>(hoverReference(p)); };
  applyOptions(options, &s);
  return s;
}

Scenario makeStepScenario(const ScenarioOptions& options) {
  Scenario s;
  s.name = "step";
  s.description = "hover at 1 m; at t = 1 s the position reference steps 1 m along x; 6 s";
  s.duration_s = 6.0;
  const Vec3 from(0.0, 0.0, 1.0), to(1.0, 0.0, 1.0);
  const double t_step = 1.0;
  s.initial_state = hoverState(from);
  s.make_reference = [from, to, t_step] {
    return std::make_unique<StepReference>(hoverReference(from), hoverReference(to), t_step);
  };
  StepSpec step;
  step.t_s = t_step;
  step.from_W = from;
  step.to_W = to;
  s.metrics.step = step;
  s.metrics.evaluation_start_s = t_step;
  applyOptions(options, &s);
  return s;
}

}  // namespace so3nmpc
