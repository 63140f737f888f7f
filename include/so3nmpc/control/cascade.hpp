#pragma once
// The paper's cascade: a position loop turns the flat reference into an attitude target
// (R_d, omega_d, |T_d|); an attitude loop turns that into rotor thrusts.
#include <memory>
#include <string>

#include "so3nmpc/control/controller.hpp"

namespace so3nmpc {

class PositionController {
 public:
  virtual ~PositionController() = default;
  virtual std::string name() const = 0;
  virtual AttitudeTarget update(const StateEstimate& x, const FlatReference& ref) = 0;
  /// After each step: whether the attitude loop flew the target it was given (false while the
  /// NMPC's reference governor flies a path of its own). A loop with integral action should not
  /// integrate an error its command did not act on. Default: ignore.
  virtual void innerLoopFollowed(bool /*followed*/) {}
  virtual void notifyRotorFailure(int /*rotor*/) {}
  virtual void reset() {}
};

class AttitudeController {
 public:
  virtual ~AttitudeController() = default;
  virtual std::string name() const = 0;
  virtual RotorCommand update(const StateEstimate& x, const AttitudeTarget& target) = 0;
  virtual void notifyRotorFailure(int /*rotor*/) {}
  virtual void reset() {}
};

/// Position loop over attitude loop; owns both.
class CascadeController final : public Controller {
 public:
  CascadeController(std::unique_ptr<PositionController> position,
                    std::unique_ptr<AttitudeController> attitude, std::string name)
      : position_(std::move(position)), attitude_(std::move(attitude)), name_(std::move(name)) {}

  std::string name() const override { return name_; }
  RotorCommand update(const StateEstimate& x, const FlatReference& ref) override {
    const AttitudeTarget target = position_->update(x, ref);
    RotorCommand cmd = attitude_->update(x, target);
    position_->innerLoopFollowed(!cmd.governed);
    cmd.target = target;
    return cmd;
  }
  void notifyRotorFailure(int rotor) override {
    position_->notifyRotorFailure(rotor);
    attitude_->notifyRotorFailure(rotor);
  }
  void reset() override {
    position_->reset();
    attitude_->reset();
  }
  PositionController& position() { return *position_; }
  AttitudeController& attitude() { return *attitude_; }

 private:
  std::unique_ptr<PositionController> position_;
  std::unique_ptr<AttitudeController> attitude_;
  std::string name_;
};

}  // namespace so3nmpc
