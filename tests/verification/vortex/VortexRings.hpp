#pragma once

// Shared set-up of Gaussian-cored vortex rings for the verification tests.

#include <cmath>

#include "mantafsi/vortex/ParticleSet.hpp"

namespace mantafsi::vortex::testing {

/// A thin vortex ring around the z axis: centre height z0 [m], radius R [m], circulation Gamma
/// [m^2/s] (moving towards +z for Gamma > 0), Gaussian core of standard deviation sigma [m].
struct RingSpec {
    Real z0 = 0.0;
    Real radius = 1.0;
    Real circulation = 1.0;
    Real sigma = 0.1;
};

/// Core discretisation. The smoothed vorticity is the particles' strength distribution convolved
/// with the particle Gaussian of size eps, so strengths follow a Gaussian of standard deviation
/// sigma0 = sqrt(sigma^2 - eps^2): the effective core then has exactly sigma. Particles sit on a
/// square lattice of spacing h (eps/h > 1 keeps the lattice aliasing below exp(-2 pi^2 (eps/h)^2))
/// in the meridian cross-section, truncated at `truncation` sigma0 and renormalised to Gamma, and
/// on azimuthal stations of arc spacing ~h at radius R. Truncation and the coarse lattice change
/// the strength distribution's second moment, so addRing returns the effective core sigma_eff =
/// sqrt(eps^2 + sum w d^2 / (2 sum w)) that the references must use.
struct CoreDiscretisation {
    Real epsOverSigma = 0.8;
    Real spacingOverEps = 0.875;           ///< Cross-section lattice spacing h / eps.
    Real azimuthalSpacingOverEps = 0.875;  ///< Arc spacing of the stations / eps.
    Real truncation = 2.5;
};

inline Real addRing(ParticleSet& p, const RingSpec& ring, const CoreDiscretisation& d = {}) {
    const Real eps = d.epsOverSigma * ring.sigma;
    const Real sigma0 = std::sqrt(ring.sigma * ring.sigma - eps * eps);
    const Real h = d.spacingOverEps * eps;
    const int stations =
        static_cast<int>(std::ceil(2.0 * M_PI * ring.radius / (d.azimuthalSpacingOverEps * eps)));
    const Real dtheta = 2.0 * M_PI / stations;
    const int m = static_cast<int>(std::floor(d.truncation * sigma0 / h));
    Real weightSum = 0.0;
    Real secondMoment = 0.0;
    for (int a = -m; a <= m; ++a) {
        for (int b = -m; b <= m; ++b) {
            const Real r2 = (a * a + b * b) * h * h;
            if (r2 <= std::pow(d.truncation * sigma0, 2)) {
                weightSum += std::exp(-0.5 * r2 / (sigma0 * sigma0));
                secondMoment += r2 * std::exp(-0.5 * r2 / (sigma0 * sigma0));
            }
        }
    }
    for (int k = 0; k < stations; ++k) {
        const Real th = (k + 0.5) * dtheta;
        const Real c = std::cos(th);
        const Real s = std::sin(th);
        for (int a = -m; a <= m; ++a) {
            for (int b = -m; b <= m; ++b) {
                const Real r2 = (a * a + b * b) * h * h;
                if (r2 > std::pow(d.truncation * sigma0, 2)) {
                    continue;
                }
                const Real gamma =
                    ring.circulation * std::exp(-0.5 * r2 / (sigma0 * sigma0)) / weightSum;
                const Real rr = ring.radius + a * h;
                const Real len = rr * dtheta;
                // Azimuthal direction (-sin, cos, 0): with Gamma > 0 the ring moves towards +z.
                p.add({rr * c, rr * s, ring.z0 + b * h}, {-s * gamma * len, c * gamma * len, 0.0},
                      eps, h * h * len);
            }
        }
    }
    return std::sqrt(eps * eps + 0.5 * secondMoment / weightSum);
}

/// Impulse-weighted axial position and radius of the particles with index in [begin, end):
/// weights w_i = (x_i x alpha_i)_z = r_i alpha_theta,i; radius^2 = sum w r^2 / sum w (SPEC §3.3).
struct RingState {
    Real z = 0.0;
    Real radius = 0.0;
};

inline RingState ringState(const ParticleSet& p, std::size_t begin, std::size_t end) {
    Real sw = 0.0, swz = 0.0, swr2 = 0.0;
    for (std::size_t i = begin; i < end; ++i) {
        const Real x = p.x()[i];
        const Real y = p.y()[i];
        const Real w = x * p.ay()[i] - y * p.ax()[i];
        sw += w;
        swz += w * p.z()[i];
        swr2 += w * (x * x + y * y);
    }
    return {swz / sw, std::sqrt(swr2 / sw)};
}

/// Saffman's speed of a thin ring with a Gaussian core of standard deviation sigma:
/// U = Gamma/(4 pi R) [ln(8R/sigma) - 0.904] (sigma^2 = 2 nu t in Saffman 1970).
inline Real saffmanSpeed(Real circulation, Real radius, Real sigma) {
    return circulation / (4.0 * M_PI * radius) * (std::log(8.0 * radius / sigma) - 0.904);
}

}  // namespace mantafsi::vortex::testing
