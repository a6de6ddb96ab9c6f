#include <gtest/gtest.h>

#include <cmath>

#include "mantafsi/vortex/VortexSolver.hpp"

namespace mantafsi::vortex {
namespace {

// Issue 3, test 7: viscous diffusion by PSE of a Gaussian blob of vorticity
// omega_z = exp(-|x|^2 / (2 sigma_b^2)), on a fixed lattice (no convection, no stretching, so the
// strengths obey the PSE approximation of the heat equation alone).
TEST(VortexDiffusion, PeakVorticityFollowsTheExactGaussianDecayOverADoublingOfCoreArea) {
    const Real sigmaB = 1.0;
    // PSE's modelling error: its Fourier symbol (2/eps^2)(exp(-eps^2 k^2/2) - 1) = -k^2 (1 - eps^2
    // k^2/4 ...) diffuses the blob's modes too slowly; integrated over the blob's spectrum the peak
    // lags the exact one by 5.6 % at eps/sigma_b = 0.36, 2.8 % at 0.25 and 1.8 % at 0.2 (doubling
    // of the variance). The simulation reproduces that analysis to 1e-4, so eps/sigma_b = 0.2 is
    // the resolution needed.
    const Real eps = 0.2 * sigmaB;
    const Real h = eps;  // eps/h = 1: overlapping cores on the lattice
    // Lattice out to 3.5 sigma_b: the boundary's influence diffuses in by only ~sigma over the run.
    const Real extent = 3.5 * sigmaB;
    const Real nu = 0.01;
    VortexSolverOptions opt;
    opt.convection = false;
    opt.stretching = StretchingScheme::None;
    opt.viscosity = nu;
    // PSE interactions out to 4.4 eps (exchange weight exp(-9.7) = 6e-5 there) instead of 5.55 eps.
    opt.fast.regularisationTolerance = 1e-4;
    VortexSolver solver(opt);
    const int m = static_cast<int>(std::floor(extent / h));
    for (int i = -m; i <= m; ++i) {
        for (int j = -m; j <= m; ++j) {
            for (int k = -m; k <= m; ++k) {
                const Vec3 x{i * h, j * h, k * h};
                if (norm2(x) > extent * extent) {
                    continue;
                }
                const Real w = std::exp(-0.5 * norm2(x) / (sigmaB * sigmaB));
                solver.addParticle(x, {0.0, 0.0, w * h * h * h}, eps, h * h * h);
            }
        }
    }
    // The smoothed field sum alpha zeta_eps is the blob convolved with the particle Gaussian:
    // variance s0 = sigma_b^2 + eps^2, and exactly s0 + 2 nu t under the heat equation. Run until
    // the core area (variance) has doubled.
    const Real s0 = sigmaB * sigmaB + eps * eps;
    const Real tEnd = s0 / (2.0 * nu);
    const int steps =
        28;  // nu dt / eps^2 = 0.46: PSE eigenvalues reach -4 nu/eps^2, RK3 is stable to -2.5/dt
    const Real dt = tEnd / steps;
    const Real origin[3] = {0.0, 0.0, 0.0};
    auto peak = [&]() {
        FieldSamples w;
        solver.evaluate({origin, origin + 1, origin + 2, 1}, {false, false, true}, w);
        return w.vorticity[2][0];
    };
    const Real peak0 = peak();
    const Vec3 total0 = solver.diagnostics().totalVorticity;
    Real worst = 0.0;
    for (int n = 0; n < steps; ++n) {
        solver.step(n * dt, dt);
        if ((n + 1) % 7 == 0) {
            const Real t = (n + 1) * dt;
            const Real exact = peak0 * std::pow(s0 / (s0 + 2.0 * nu * t), 1.5);
            const Real got = peak();
            std::printf("diffusion: t = %.2f, peak %.5f, exact %.5f, rel. error %.4f\n", t, got,
                        exact, got / exact - 1);
            worst = std::fmax(worst, std::fabs(got / exact - 1.0));
        }
    }
    std::printf("diffusion: N = %zu, worst relative error %.4f\n", solver.particles().size(),
                worst);
    // Issue 3: within 3 % (PSE's own error is O(eps^2 k^2 / 4) in the decay rate: ~2e-2 here).
    EXPECT_LT(worst, 0.03);
    // PSE exchanges strength symmetrically: total vorticity is conserved to round-off.
    EXPECT_NEAR(solver.diagnostics().totalVorticity.z, total0.z, 1e-12 * total0.z);
}

}  // namespace
}  // namespace mantafsi::vortex
