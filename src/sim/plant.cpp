#include "so3nmpc/sim/plant.hpp"

#include <algorithm>
#include <sstream>
#include <stdexcept>

#include "so3nmpc/lie/so3.hpp"

namespace so3nmpc {

namespace {

const PlantSettings& checked(const PlantSettings& s) {
  const std::string err = validate(s);
  if (!err.empty()) throw std::invalid_argument("plant settings: " + err);
  return s;
}

std::vector<PlantEvent> sortedEvents(std::vector<PlantEvent> events, int rotor_count) {
  const std::string err = validate(events, rotor_count);
  if (!err.empty()) throw std::invalid_argument("plant " + err);
  std::stable_sort(events.begin(), events.end(),
                   [](const PlantEvent& a, const PlantEvent& b) { return a.t_s < b.t_s; });
  return events;
}

}  // namespace

Plant::Plant(const VehicleParams& truth, const PlantSettings& settings,
             std::vector<PlantEvent> events)
    : settings_(checked(settings)),
      model_(Vehicle(truth), settings.aero),
      motors_(model_.vehicle(), settings.dt_s, settings.motor_dynamics),
      sensor_(settings.sensor, settings.dt_s),
      events_(sortedEvents(std::move(events), model_.vehicle().rotorCount())) {
  reset(hoverState(Vec3::Zero()));
}

void Plant::reset(const PlantState& initial) {
  const int n = vehicle().rotorCount();
  if (!(initial.p_W.allFinite() && initial.v_W.allFinite() && initial.omega_B.allFinite())) {
    throw std::invalid_argument("plant initial state: p_W, v_W and omega_B must be finite");
  }
  if (!so3::isRotation(initial.R_WB, 1e-9)) {
    std::ostringstream e;
    e << "plant initial state: R_WB is not a rotation (orthonormality error "
      << so3::orthonormalityError(initial.R_WB) << ")";
    throw std::invalid_argument(e.str());
  }
  RotorVec f = RotorVec::Constant(n, vehicle().hoverThrustPerRotor());
  if (initial.rotor_thrust_N.size() != 0) {
    if (initial.rotor_thrust_N.size() != n || !initial.rotor_thrust_N.allFinite()) {
      std::ostringstream e;
      e << "plant initial state: rotor_thrust_N needs " << n << " finite entries, got "
        << initial.rotor_thrust_N.size();
      throw std::invalid_argument(e.str());
    }
    f = initial.rotor_thrust_N;
  }
  steps_ = 0;
  next_event_ = 0;
  motors_.reset(f);
  body_.p_W = initial.p_W;
  body_.v_W = initial.v_W;
  body_.R_WB = initial.R_WB;
  body_.omega_B = initial.omega_B;
  state_.p_W = body_.p_W;
  state_.v_W = body_.v_W;
  state_.R_WB = body_.R_WB;
  state_.omega_B = body_.omega_B;
  state_.rotor_thrust_N = motors_.delivered();
  sensor_.reset(state_, 0.0, settings_.seed);
}

void Plant::setCommand(const RotorVec& thrust_cmd_N) {
  if (thrust_cmd_N.size() != vehicle().rotorCount()) {
    std::ostringstream e;
    e << "plant command: expected " << vehicle().rotorCount() << " rotor thrusts, got "
      << thrust_cmd_N.size();
    throw std::invalid_argument(e.str());
  }
  motors_.setCommand(thrust_cmd_N);
}

void Plant::fireEvents() {
  // Half a step of tolerance: an event at t fires at the first step starting at or after t.
  const double t_now = time() + 0.5 * settings_.dt_s;
  while (next_event_ < events_.size() && events_[next_event_].t_s < t_now) {
    const PlantEvent& ev = events_[next_event_++];
    switch (ev.type) {
      case PlantEvent::Type::kRotorFailure:
        motors_.setEfficiency(ev.rotor, ev.efficiency);
        break;
      case PlantEvent::Type::kSetAttitude:
        body_.R_WB = ev.R_WB;
        body_.omega_B = ev.omega_B;
        break;
      case PlantEvent::Type::kImpulse:
        break;  // applied through externalWrench() while active
    }
  }
}

ExternalWrench Plant::externalWrench(double t_mid) const {
  // An impulse acts on every step whose midpoint falls in [t, t + duration): with a duration
  // that is a whole number of steps the delivered impulse is exactly force * duration.
  ExternalWrench w;
  for (std::size_t k = 0; k < next_event_; ++k) {
    const PlantEvent& ev = events_[k];
    if (ev.type == PlantEvent::Type::kImpulse && t_mid >= ev.t_s &&
        t_mid < ev.t_s + ev.duration_s) {
      w.force_W += ev.force_W;
      w.torque_B += ev.torque_B;
    }
  }
  return w;
}

void Plant::step() {
  fireEvents();
  const double h = settings_.dt_s;
  motors_.preview(&f0_, &f_half_, &f1_);
  model_.step(&body_, f0_, f_half_, f1_, externalWrench(time() + 0.5 * h), h);
  motors_.step();
  ++steps_;
  state_.p_W = body_.p_W;
  state_.v_W = body_.v_W;
  state_.R_WB = body_.R_WB;
  state_.omega_B = body_.omega_B;
  state_.rotor_thrust_N = motors_.delivered();
  sensor_.record(state_, time());
}

}  // namespace so3nmpc
