#include "so3nmpc/nmpc/rti_settings.hpp"

#include <cmath>
#include <sstream>

namespace so3nmpc::nmpc {

namespace {
bool positive(double v) { return std::isfinite(v) && v > 0.0; }
}  // namespace

std::string validate(const RtiSettings& s) {
  std::ostringstream e;
  if (s.iterations_per_step < 1) {
    e << "iterations_per_step must be >= 1, got " << s.iterations_per_step;
  } else if (s.max_iterations < 1) {
    e << "max_iterations must be >= 1, got " << s.max_iterations;
  } else if (!positive(s.step_tolerance)) {
    e << "step_tolerance must be a positive number, got " << s.step_tolerance;
  } else if (s.qp_solver.empty()) {
    e << "qp_solver must name a solver (\"condensing\" or \"riccati\")";
  } else if (!(std::isfinite(s.feedback_budget_s) && s.feedback_budget_s >= 0.0)) {
    e << "feedback_budget_s must be >= 0 (0 = no budget), got " << s.feedback_budget_s;
  } else if (!positive(s.orthonormality_tolerance)) {
    e << "orthonormality_tolerance must be a positive number, got " << s.orthonormality_tolerance;
  } else if (!(std::isfinite(s.projection_tolerance) &&
               s.projection_tolerance >= s.orthonormality_tolerance)) {
    e << "projection_tolerance must be >= orthonormality_tolerance (" << s.orthonormality_tolerance
      << "), got " << s.projection_tolerance;
  } else if (!(std::isfinite(s.rate_sanity_factor) && s.rate_sanity_factor >= 1.0)) {
    e << "rate_sanity_factor must be >= 1, got " << s.rate_sanity_factor;
  } else if (!positive(s.relaxed_tolerance)) {
    e << "relaxed_tolerance must be a positive number, got " << s.relaxed_tolerance;
  } else if (!positive(s.clip_tolerance)) {
    e << "clip_tolerance must be a positive number, got " << s.clip_tolerance;
  } else if (s.shift_intervals < 0) {
    e << "shift_intervals must be >= 0, got " << s.shift_intervals;
  }
  return e.str();
}

}  // namespace so3nmpc::nmpc
