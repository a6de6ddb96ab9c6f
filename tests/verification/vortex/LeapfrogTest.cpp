#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "VortexRings.hpp"
#include "mantafsi/vortex/VortexSolver.hpp"

namespace mantafsi::vortex {
namespace {

// Issue 3, test 6: leapfrogging of two coaxial rings (R = 1 and 0.5, Gamma = 1, equal cores,
// inviscid), against a reduced model of two thin-cored rings.

/// Velocity (u_r, u_z) induced at (r, z) by a circular filament of radius a in the plane z = 0
/// with circulation Gamma (moving towards +z), from the complete elliptic integrals K and E of
/// modulus k, k^2 = 4 a r / ((r + a)^2 + z^2) (Lamb, Hydrodynamics §161).
struct Meridional {
    Real ur;
    Real uz;
};

Meridional filamentVelocity(Real gamma, Real a, Real r, Real z) {
    const Real d2 = (r + a) * (r + a) + z * z;
    const Real d = std::sqrt(d2);
    const Real k = std::sqrt(4.0 * a * r / d2);
    const Real bigK = std::comp_ellint_1(k);
    const Real bigE = std::comp_ellint_2(k);
    const Real den = (a - r) * (a - r) + z * z;
    return {gamma * z / (2.0 * M_PI * r * d) * (-bigK + (a * a + r * r + z * z) / den * bigE),
            gamma / (2.0 * M_PI * d) * (bigK + (a * a - r * r - z * z) / den * bigE)};
}

/// Reduced model: ring k moves with its own Saffman speed (core sigma_k) plus the velocity the
/// other ring's centre-line filament induces at its centre line. Stretching thins the cores: the
/// particles keep eps, their strength distribution contracts as sqrt(R0/R) (tube volume
/// conservation), so sigma_k^2 = eps^2 + (sigma_eff,k^2 - eps^2) R0_k / R_k.
struct ReducedRings {
    Real z[2];
    Real r[2];
    Real r0[2];
    Real sigma0[2];
    Real eps;

    void rates(const Real* zz, const Real* rr, Real* dz, Real* dr) const {
        for (int k = 0; k < 2; ++k) {
            const int m = 1 - k;
            const Real sigma =
                std::sqrt(eps * eps + (sigma0[k] * sigma0[k] - eps * eps) * r0[k] / rr[k]);
            const Meridional v = filamentVelocity(1.0, rr[m], rr[k], zz[k] - zz[m]);
            dz[k] = testing::saffmanSpeed(1.0, rr[k], sigma) + v.uz;
            dr[k] = v.ur;
        }
    }

    /// The radius the particle diagnostic measures, sqrt(sum w r^2 / sum w): the centre-line radius
    /// plus the radial variance of the strength distribution, (sigma_k^2 - eps^2) R0_k / R_k.
    Real impulseRadius(int k) const {
        return std::sqrt(r[k] * r[k] + (sigma0[k] * sigma0[k] - eps * eps) * r0[k] / r[k]);
    }

    /// Classical RK4 step (dt small against the leapfrog period: error far below the tolerance).
    void step(Real dt) {
        Real k[4][4];
        Real zt[2], rt[2];
        rates(z, r, k[0], k[0] + 2);
        for (int s = 1; s < 4; ++s) {
            const Real h = s == 3 ? dt : 0.5 * dt;
            for (int i = 0; i < 2; ++i) {
                zt[i] = z[i] + h * k[s - 1][i];
                rt[i] = r[i] + h * k[s - 1][2 + i];
            }
            rates(zt, rt, k[s], k[s] + 2);
        }
        for (int i = 0; i < 2; ++i) {
            z[i] += dt / 6.0 * (k[0][i] + 2 * k[1][i] + 2 * k[2][i] + k[3][i]);
            r[i] += dt / 6.0 * (k[0][2 + i] + 2 * k[1][2 + i] + 2 * k[2][2 + i] + k[3][2 + i]);
        }
    }
};

/// Pass-through times (axial order of the rings changes) and radius extremes of one history.
struct Passes {
    std::vector<Real> times;
    Real minRadiusLarge = 1e9;  // ring 0, initially R = 1
    Real maxRadiusSmall = 0.0;  // ring 1, initially R = 0.5
};

TEST(VortexLeapfrog, TwoPassThroughsMatchTheReducedRingModel) {
    // Cores of 0.08 R_small: the reduced model is a thin-core one, and the particles' full period
    // approaches it as the cores thin (5.5 % short of it at sigma = 0.1, 2.6 % at 0.08).
    const Real sigma = 0.08;
    // Resolution that survives the deformation (no remeshing): the large ring shrinks to R ~ 0.5,
    // so its cross-section spreads by sqrt(2); a finer lattice keeps its particles overlapping.
    // (The small ring's azimuthal resolution, doubled, changed the pass-through times by < 0.5 % at sigma = 0.1.)
    testing::CoreDiscretisation coreLarge;
    coreLarge.spacingOverEps = 0.6;
    const testing::CoreDiscretisation core;
    // N ~ 4000: the fast summation at its default settings (2.3x faster than the direct sum here,
    // pass-through times and radii the same to the digits printed).
    VortexSolver solver;
    const Real sigmaLarge = testing::addRing(solver.particles(), {0.0, 1.0, 1.0, sigma}, coreLarge);
    const std::size_t split = solver.particles().size();
    const Real sigmaSmall = testing::addRing(solver.particles(), {0.0, 0.5, 1.0, sigma}, core);
    const std::size_t n = solver.particles().size();
    const Real eps = core.epsOverSigma * sigma;

    ReducedRings model{{0.0, 0.0}, {1.0, 0.5}, {1.0, 0.5}, {sigmaLarge, sigmaSmall}, eps};
    // A quarter of the cores' turnover time 4 pi^2 sigma^2 / Gamma; halving it moved the
    // pass-through times by < 0.5 % (the large ring's smallest radius by 1.6 %).
    const Real dt = M_PI * M_PI * sigma * sigma;
    const Real tEnd = 9.0;  // the model's second pass-through is at t ~ 8.48
    const Real impulse0 = solver.diagnostics().linearImpulse.z;
    const int steps = static_cast<int>(std::lround(tEnd / dt));
    Passes sim;
    Passes ref;
    Real simGap = 0.0;
    Real refGap = 0.0;
    constexpr int kModelSubsteps = 20;
    for (int k = 0; k < steps; ++k) {
        const Real t = (k + 1) * dt;
        solver.step(k * dt, dt);
        const auto a = testing::ringState(solver.particles(), 0, split);
        const auto b = testing::ringState(solver.particles(), split, n);
        const Real gap = a.z - b.z;
        if ((gap > 0.0) != (simGap > 0.0) && k > 0) {
            sim.times.push_back(t - dt * gap / (gap - simGap));
        }
        sim.minRadiusLarge = std::fmin(sim.minRadiusLarge, a.radius);
        sim.maxRadiusSmall = std::fmax(sim.maxRadiusSmall, b.radius);
        simGap = gap;
        for (int s = 0; s < kModelSubsteps; ++s) {
            model.step(dt / kModelSubsteps);
        }
        const Real mgap = model.z[0] - model.z[1];
        if ((mgap > 0.0) != (refGap > 0.0) && k > 0) {
            ref.times.push_back(t - dt * mgap / (mgap - refGap));
        }
        ref.minRadiusLarge = std::fmin(ref.minRadiusLarge, model.impulseRadius(0));
        ref.maxRadiusSmall = std::fmax(ref.maxRadiusSmall, model.impulseRadius(1));
        refGap = mgap;
    }
    std::printf("leapfrog: N = %zu; pass-throughs particles:", n);
    for (Real t : sim.times) {
        std::printf(" %.3f", t);
    }
    std::printf("; model:");
    for (Real t : ref.times) {
        std::printf(" %.3f", t);
    }
    std::printf("\nleapfrog: min R(large) %.4f vs %.4f, max R(small) %.4f vs %.4f\n",
                sim.minRadiusLarge, ref.minRadiusLarge, sim.maxRadiusSmall, ref.maxRadiusSmall);
    ASSERT_GE(sim.times.size(), 2u) << "fewer than two pass-throughs";
    ASSERT_GE(ref.times.size(), 2u);
    const Real periodDeviation = sim.times[1] / ref.times[1] - 1.0;
    std::printf("leapfrog: half period %+.4f, full period %+.4f relative to the model\n",
                sim.times[0] / ref.times[0] - 1.0, periodDeviation);
    // Issue 3: leapfrog period and ring radii within 5 % of the reduced model.
    constexpr Real kTolerance = 0.05;
    EXPECT_NEAR(sim.times[0] / ref.times[0], 1.0, kTolerance);
    EXPECT_NEAR(periodDeviation, 0.0, kTolerance);
    EXPECT_NEAR(sim.minRadiusLarge / ref.minRadiusLarge, 1.0, kTolerance);
    EXPECT_NEAR(sim.maxRadiusSmall / ref.maxRadiusSmall, 1.0, kTolerance);
    // Inviscid: the linear impulse is conserved (to the time-stepping error).
    EXPECT_NEAR(solver.diagnostics().linearImpulse.z / impulse0, 1.0, 0.005);
}

}  // namespace
}  // namespace mantafsi::vortex
