#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <vector>

#include "VortexRings.hpp"
#include "mantafsi/vortex/VortexSolver.hpp"

namespace mantafsi::vortex {
namespace {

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
    Real st = 0, sz = 0, stt = 0, stz = 0;
    int m = 0;
    for (std::size_t k = 0; k < ts.size(); ++k) {
        if (ts[k] < 1.0) {
            continue;
        }
        st += ts[k];
        sz += zs[k];
        stt += ts[k] * ts[k];
        stz += ts[k] * zs[k];
        ++m;
    }
    const Real speed = (m * stz - st * sz) / (m * stt - st * st);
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

}  // namespace
}  // namespace mantafsi::vortex
