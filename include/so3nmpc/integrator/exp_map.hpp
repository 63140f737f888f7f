#pragma once
// The stage exponential of the Crouch-Grossman integrator and its derivative, by either method.
#include <array>

#include "so3nmpc/core/types.hpp"
#include "so3nmpc/integrator/integrator_settings.hpp"

namespace so3nmpc {

/// E ~= exp(phi^) by `method`; if dE is given, (*dE)[k] = dE/dphi_k (exact for the chosen
/// formula, so the Crouch-Grossman sensitivities differentiate what is actually computed).
void expMap(const Vec3& phi, ExpMethod method, Mat3* E, std::array<Mat3, 3>* dE = nullptr);

}  // namespace so3nmpc
