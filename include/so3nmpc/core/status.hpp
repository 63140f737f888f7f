#pragma once
// Outcome codes every controller hands to its caller with each command.
namespace so3nmpc {

enum class ControlStatus {
  kOk = 0,              ///< solved as asked
  kRelaxed = 1,         ///< solved, but soft constraints had to be relaxed (slacks > 0)
  kIterationLimit = 2,  ///< the iteration or time budget ran out; best feasible iterate used
  kFallback = 3,        ///< the optimiser failed; a safe bounded fallback command was sent
  kInvalidInput = 4,    ///< the state or reference was non-finite/unusable; safe command sent
};

inline const char* toString(ControlStatus s) {
  switch (s) {
    case ControlStatus::kOk: return "ok";
    case ControlStatus::kRelaxed: return "relaxed";
    case ControlStatus::kIterationLimit: return "iteration_limit";
    case ControlStatus::kFallback: return "fallback";
    case ControlStatus::kInvalidInput: return "invalid_input";
  }
  return "unknown";
}

}  // namespace so3nmpc
