#pragma once

// Long-double references of the Gaussian kernel for the kernel tests.

#include <cmath>

namespace mantafsi::vortex::test {

using LD = long double;
inline constexpr LD kPiL = 3.141592653589793238462643383279502884L;

/// A(rho) = q/rho^3 in long double: the positive power series below rho = 2 (no cancellation),
/// libm erfl above.
inline LD referenceA(LD rho) {
    if (rho < 2) {
        const LD x = rho * rho;
        LD term = 1.0L / 3.0L;
        LD sum = term;
        for (int n = 1; n < 400 && term > 1e-30L * sum; ++n) {
            term *= x / (2 * n + 3);
            sum += term;
        }
        return std::sqrt(2.0L / kPiL) * std::exp(-x / 2) * sum;
    }
    const LD q =
        std::erf(rho / std::sqrt(2.0L)) - std::sqrt(2.0L / kPiL) * rho * std::exp(-rho * rho / 2);
    return q / (rho * rho * rho);
}

}  // namespace mantafsi::vortex::test
