#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "mantafsi/render/ParticleVorticity.hpp"

namespace mantafsi::render {
namespace {

// Direct sum of the Gaussian kernel of SPEC §3.2, without cut-off.
Vec3 direct(const snapshot::ParticleField& p, const Vec3& x) {
    Vec3 w;
    for (std::size_t i = 0; i < p.particleCount(); ++i) {
        const double e = p.coreRadius[i];
        const double rho2 = norm2(x - p.position[i]) / (e * e);
        w += std::exp(-0.5 * rho2) / (std::pow(2.0 * std::numbers::pi, 1.5) * e * e * e) *
             p.alpha[i];
    }
    return w;
}

TEST(ParticleVorticity, MatchesTheDirectKernelSum) {
    snapshot::ParticleField p;
    for (int i = 0; i < 200; ++i) {
        const double t = 0.1 * i;
        p.position.push_back({0.05 * i, std::sin(t) * 0.3, std::cos(1.3 * t) * 0.2});
        p.alpha.push_back({1e-3 * std::cos(t), 2e-3, -1e-3 * std::sin(t)});
        p.coreRadius.push_back(0.04 + 0.02 * (i % 3));
    }
    std::vector<Vec3> pts;
    for (int i = 0; i < 300; ++i)
        pts.push_back({0.033 * i, 0.2 * std::sin(0.7 * i), 0.1 * std::cos(0.4 * i)});
    const auto w = vorticityFromParticles(p, pts);
    double peak = 0.0;
    for (const Vec3& x : pts)
        peak = std::max(peak, norm(direct(p, x)));
    for (std::size_t i = 0; i < pts.size(); ++i) {
        // The cut-off at 4 cores drops at most exp(−8) ≈ 3.4e-4 of a particle's peak; 1e-3 of
        // the field's peak leaves room for several truncated neighbours.
        EXPECT_LT(norm(w[i] - direct(p, pts[i])), 1e-3 * peak) << "point " << i;
    }
}

TEST(ParticleVorticity, MirrorImageAddsTheReflectedParticle) {
    snapshot::ParticleField p;
    p.position = {{0.0, 0.1, 0.0}};
    p.alpha = {{1.0, 2.0, 3.0}};
    p.coreRadius = {0.1};
    const std::vector<Vec3> on{{0.0, 0.0, 0.0}};
    const Vec3 w = vorticityFromParticles(p, on, true)[0];
    // On the plane y = 0 both images are equally far: α + (−α_x, α_y, −α_z) = (0, 2α_y, 0).
    const double k = std::exp(-0.5) / (std::pow(2.0 * std::numbers::pi, 1.5) * 1e-3);
    EXPECT_NEAR(w.x, 0.0, 1e-12 * k);
    EXPECT_NEAR(w.y, 4.0 * k, 1e-12 * k);
    EXPECT_NEAR(w.z, 0.0, 1e-12 * k);
}

}  // namespace
}  // namespace mantafsi::render
