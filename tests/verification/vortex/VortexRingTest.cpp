#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <vector>

#include "VortexRings.hpp"
#include "mantafsi/vortex/Remesh.hpp"
#include "mantafsi/vortex/VortexSolver.hpp"

namespace mantafsi::vortex {
namespace {

/// Least-squares axial speed of a ring from its positions zs at times ts, after t = tFrom.
Real fittedSpeed(const std::vector<Real>& ts, const std::vector<Real>& zs, Real tFrom) {
    Real st = 0, sz = 0, stt = 0, stz = 0;
    int m = 0;
    for (std::size_t k = 0; k < ts.size(); ++k) {
        if (ts[k] < tFrom) {
            continue;
        }
        st += ts[k];
        sz += zs[k];
        stt += ts[k] * ts[k];
        stz += ts[k] * zs[k];
        ++m;
    }
    return (m * stz - st * sz) / (m * stt - st * st);
}

// Issue 3, test 5: a single Gaussian ring (R = 1, Gamma = 1, sigma = 0.1 R) travels 5 R inviscidly.
TEST(VortexRing, TranslatesAtSaffmanSpeedAndConservesVorticityAndImpulse) {
    const testing::RingSpec ring{0.0, 1.0, 1.0, 0.1};
    VortexSolver solver;
    const Real sigmaEff = testing::addRing(solver.particles(), ring);
    const std::size_t n = solver.particles().size();
    const Real uSaffman = testing::saffmanSpeed(ring.circulation, ring.radius, sigmaEff);
    // dt: an eighth of the core's turnover time 4 pi^2 sigma^2/Gamma = 0.4 (RK3 error ~1e-4 of U).
    const Real dt = 0.05;
    const Real travel = 5.0 * ring.radius;
    const int steps = static_cast<int>(std::ceil(travel / uSaffman / dt));
    const Vec3 w0 = solver.diagnostics().totalVorticity;
    const Vec3 i0 = solver.diagnostics().linearImpulse;
    std::vector<Real> ts, zs;
    Real maxImpulseDrift = 0.0;
    const auto start = std::chrono::steady_clock::now();
    for (int k = 0; k < steps; ++k) {
        solver.step(k * dt, dt);
        const auto s = testing::ringState(solver.particles(), 0, n);
        ts.push_back((k + 1) * dt);
        zs.push_back(s.z);
        const Vec3 imp = solver.diagnostics().linearImpulse;
        maxImpulseDrift = std::fmax(maxImpulseDrift, std::fabs(imp.z / i0.z - 1.0));
    }
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    // Least-squares speed after the first core turnover (the lattice core relaxes in that time).
    const Real speed = fittedSpeed(ts, zs, 1.0);
    const Vec3 w1 = solver.diagnostics().totalVorticity;
    std::printf("ring: sigma_eff = %.4f (target %.4f)\n", sigmaEff, ring.sigma);
    std::printf("ring: N = %zu, %d steps, travel %.2f R, %.1f s (fast summation: %s)\n", n, steps,
                zs.back(), seconds, solver.diagnostics().usedFastSummation ? "yes" : "no");
    std::printf("ring: U = %.5f, Saffman %.5f, rel. diff %.4f; impulse drift %.2e; |dW| = %.2e\n",
                speed, uSaffman, speed / uSaffman - 1.0, maxImpulseDrift, norm(w1 - w0));
    // Saffman's formula holds to O((sigma/R)^2 ln(R/sigma)) ~ 2 %: the tolerance.
    EXPECT_NEAR(speed / uSaffman, 1.0, 0.02);
    // Transposed stretching exchanges vorticity pairwise antisymmetrically: round-off only
    // (|alpha| ~ 1e-3 per particle, ~1e3 steps x 1e3 terms of 1e-16).
    EXPECT_LT(norm(w1 - w0), 1e-13);
    EXPECT_LT(maxImpulseDrift, 0.005);
    EXPECT_GT(zs.back(), 0.95 * travel);
}

// Redistribution (Remesh.hpp) as a case uses it in the far wake: onto a lattice of spacing eps
// every five steps, nodes below 1e-4 of the strongest dropped. M4' keeps the strength
// distribution's second moment, so the effective core, and the ring's impulse; the lattice's
// coarser overlap (eps / h = 1 against the ring's 1.14) and the interpolation's smoothing may cost
// a little speed. A thick core (sigma = 0.2 R) keeps the lattice small; the reference is the same
// ring without redistribution.
TEST(VortexRing, RemeshedEveryFiveStepsKeepsTheSpeedRadiusAndImpulse) {
    const testing::RingSpec ring{0.0, 1.0, 1.0, 0.2};
    const Real dt = 0.05;
    const int steps = 80;
    struct Run {
        Real speed = 0.0, radius = 0.0, impulse = 0.0, dropped = 0.0;
        std::size_t count = 0;
    };
    auto run = [&](bool remeshed) {
        VortexSolver solver;
        testing::addRing(solver.particles(), ring);
        RemeshOptions o;
        o.spacing = solver.particles().eps()[0];
        o.threshold = 1e-4;
        Run r;
        const Real i0 = solver.diagnostics().linearImpulse.z;
        std::vector<Real> ts, zs;
        for (int k = 0; k < steps; ++k) {
            solver.step(k * dt, dt);
            if (remeshed && (k + 1) % 5 == 0) {
                r.dropped += norm(remesh(solver.particles(), o).droppedStrength);
            }
            ts.push_back((k + 1) * dt);
            zs.push_back(testing::ringState(solver.particles(), 0, solver.particles().size()).z);
        }
        r.speed = fittedSpeed(ts, zs, 1.0);
        r.radius = testing::ringState(solver.particles(), 0, solver.particles().size()).radius;
        r.impulse = solver.diagnostics().linearImpulse.z / i0 - 1.0;
        r.count = solver.particles().size();
        return r;
    };
    const Run plain = run(false);
    const Run lattice = run(true);
    std::printf(
        "ring sigma 0.2 R: plain N %zu U %.5f R %.4f impulse %.2e | remeshed N %zu U %.5f "
        "R %.4f impulse %.2e, |dropped alpha| summed %.2e\n",
        plain.count, plain.speed, plain.radius, plain.impulse, lattice.count, lattice.speed,
        lattice.radius, lattice.impulse, lattice.dropped);
    EXPECT_NEAR(lattice.speed / plain.speed, 1.0, 0.01);
    EXPECT_NEAR(lattice.radius / plain.radius, 1.0, 0.005);
    EXPECT_LT(std::fabs(lattice.impulse), 0.005);
    EXPECT_LT(lattice.dropped, 1e-3 * ring.circulation * 2.0 * M_PI * ring.radius);
}

}  // namespace
}  // namespace mantafsi::vortex
