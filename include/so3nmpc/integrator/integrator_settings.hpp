#pragma once
// Typed options of the attitude integrator: which scheme, which exponential, how many substeps.
#include <string>

namespace so3nmpc {

/// The discrete map used for one shooting interval.
enum class IntegratorType {
  /// Crouch-Grossman, 3 stages, order 3: R advanced by products of exponentials, so R stays on
  /// SO(3) (exactly with ExpMethod::kRodrigues); omega by the same Butcher tableau.
  kCrouchGrossman3,
  /// Classical Runge-Kutta 4 on the 12-element embedding; R slowly leaves SO(3).
  kRk4,
};

/// How the Crouch-Grossman stage exponentials exp(phi^) are evaluated (ignored by kRk4).
enum class ExpMethod {
  /// Rodrigues' closed form (so3::exp): orthonormal to machine precision.
  kRodrigues,
  /// Cubic Taylor series I + K + K^2/2 + K^3/6, K = phi^. Cheaper, not orthonormal:
  /// E^T E - I = -K^4/12 - K^6/36, i.e. |theta|^4/12 per exponential. The cubic term is kept
  /// because the quadratic series has a local error O(theta^3) and drops CG3 to order 2.
  kTruncatedSeries,
};

struct IntegratorSettings {
  IntegratorType type = IntegratorType::kCrouchGrossman3;
  ExpMethod exp = ExpMethod::kRodrigues;
  /// Equal substeps per interval (>= 1); A and B are chained through them.
  int substeps = 1;
};

/// Empty if `s` is usable, otherwise a message naming the bad field and its value.
std::string validate(const IntegratorSettings& s);

/// Stable lower-case names ("crouch_grossman3", "rk4"; "rodrigues", "truncated_series").
const char* toString(IntegratorType t);
const char* toString(ExpMethod m);

/// Classical order of accuracy of the scheme (3 for CG3, 4 for RK4).
int orderOf(IntegratorType t);

}  // namespace so3nmpc
