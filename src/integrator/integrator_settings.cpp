#include "so3nmpc/integrator/integrator_settings.hpp"

namespace so3nmpc {

std::string validate(const IntegratorSettings& s) {
  if (s.type != IntegratorType::kCrouchGrossman3 && s.type != IntegratorType::kRk4) {
    return "IntegratorSettings.type is not a known IntegratorType (value " +
           std::to_string(static_cast<int>(s.type)) + ")";
  }
  if (s.exp != ExpMethod::kRodrigues && s.exp != ExpMethod::kTruncatedSeries) {
    return "IntegratorSettings.exp is not a known ExpMethod (value " +
           std::to_string(static_cast<int>(s.exp)) + ")";
  }
  if (s.substeps < 1) {
    return "IntegratorSettings.substeps must be >= 1, got " + std::to_string(s.substeps);
  }
  return {};
}

const char* toString(IntegratorType t) {
  switch (t) {
    case IntegratorType::kCrouchGrossman3: return "crouch_grossman3";
    case IntegratorType::kRk4: return "rk4";
  }
  return "unknown";
}

const char* toString(ExpMethod m) {
  switch (m) {
    case ExpMethod::kRodrigues: return "rodrigues";
    case ExpMethod::kTruncatedSeries: return "truncated_series";
  }
  return "unknown";
}

int orderOf(IntegratorType t) { return t == IntegratorType::kRk4 ? 4 : 3; }

}  // namespace so3nmpc
