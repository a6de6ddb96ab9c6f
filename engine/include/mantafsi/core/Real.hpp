#pragma once

namespace mantafsi {

/// The one floating-point type of the engine (SI units throughout).
using Real = double;

}  // namespace mantafsi
