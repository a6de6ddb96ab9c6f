#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "mantafsi/snapshot/NarrowBandSampler.hpp"

namespace mantafsi::snapshot {
namespace {

// Lamb–Oseen vortex column along z through (x0, y0): v_θ(r) = Γ/(2πr)·(1 − exp(−r²/c²)).
constexpr double kGamma = 0.8;  // circulation, m²/s
constexpr double kCore = 0.1;   // core radius c, m
constexpr double kX0 = 0.013;
constexpr double kY0 = -0.021;

// f(r) = v_θ / r and its derivative; u = −f·y, v = f·x relative to the axis.
double fOf(double r) {
    const double r2 = r * r;
    if (r2 < 1e-16) return kGamma / (2.0 * std::numbers::pi * kCore * kCore);
    return kGamma / (2.0 * std::numbers::pi * r2) * (1.0 - std::exp(-r2 / (kCore * kCore)));
}
double dfOf(double r) {
    const double r2 = r * r;
    if (r2 < 1e-16) return 0.0;
    const double e = std::exp(-r2 / (kCore * kCore));
    return kGamma / (2.0 * std::numbers::pi) *
           (-2.0 / (r2 * r) * (1.0 - e) + 2.0 / (r * kCore * kCore) * e);
}

// Analytic Q of an axisymmetric column: Q = (v_θ/r)·dv_θ/dr = f·(f + r f').
double analyticQ(const Vec3& p) {
    const double r = std::hypot(p.x - kX0, p.y - kY0);
    return fOf(r) * (fOf(r) + r * dfOf(r));
}
// Analytic axial vorticity ω_z = (1/r) d(r v_θ)/dr = 2f + r f'.
double analyticOmegaZ(const Vec3& p) {
    const double r = std::hypot(p.x - kX0, p.y - kY0);
    return 2.0 * fOf(r) + r * dfOf(r);
}

// The velocity gradient of the column, row-major ∂u_r/∂x_c (what the fluid solver supplies).
void analyticGradient(std::span<const Vec3> points, std::span<double> g) {
    for (std::size_t i = 0; i < points.size(); ++i) {
        const double x = points[i].x - kX0, y = points[i].y - kY0;
        const double r = std::hypot(x, y);
        const double f = fOf(r), d = r > 0.0 ? dfOf(r) / r : 0.0;  // f'/r
        double* G = &g[9 * i];
        std::fill(G, G + 9, 0.0);
        G[0] = -d * x * y;      // ∂u/∂x
        G[1] = -f - d * y * y;  // ∂u/∂y
        G[3] = f + d * x * x;   // ∂v/∂x
        G[4] = d * x * y;       // ∂v/∂y
    }
}

ParticleField particlesOnTheAxis() {
    ParticleField p;
    for (int k = -10; k <= 10; ++k) {
        p.position.push_back({kX0, kY0, 0.05 * k});
        p.alpha.push_back({0.0, 0.0, kGamma * 0.05});
        p.coreRadius.push_back(kCore);
    }
    return p;
}

// Relative to the peak |Q| = (Γ/(2πc²))², the 1 %.
constexpr double kQTolerance = 0.01;

TEST(NarrowBandSampler, QOfLambOseenColumnMatchesAnalytic) {
    const ParticleField particles = particlesOnTheAxis();
    NarrowBandOptions opt;
    opt.spacing = 0.02;
    opt.bandCores = 3.0;
    const GridField g = sampleQCriterion(particles, analyticGradient, opt);
    ASSERT_EQ(g.q.size(), g.pointCount());
    const double qPeak = std::pow(kGamma / (2.0 * std::numbers::pi * kCore * kCore), 2);
    double worst = 0.0;
    std::size_t compared = 0;
    for (int k = 0; k < g.dims[2]; ++k)
        for (int j = 0; j < g.dims[1]; ++j)
            for (int i = 0; i < g.dims[0]; ++i) {
                const Vec3 p = g.point(i, j, k);
                const double r = std::hypot(p.x - kX0, p.y - kY0);
                if (r > 2.0 * kCore || std::abs(p.z) > 0.5) continue;  // well inside the band
                worst = std::max(worst, std::abs(g.q[g.index(i, j, k)] - analyticQ(p)) / qPeak);
                EXPECT_NEAR(g.vorticity[g.index(i, j, k)].z, analyticOmegaZ(p), 1e-9 * qPeak);
                ++compared;
            }
    std::printf("Lamb-Oseen Q: %zu points compared, worst error %.2e of peak Q\n", compared, worst);
    ASSERT_GT(compared, 1000u);
    EXPECT_LT(worst, kQTolerance);
}

TEST(NarrowBandSampler, QFromAFiniteDifferenceGradientMatchesAnalytic) {
    // A solver's gradient is approximate; a central difference of the velocity (step 1e-3·c,
    // error O(step²) ≈ 1e-6 relative) stands in for it.
    auto velocity = [](const Vec3& p) {
        const double x = p.x - kX0, y = p.y - kY0;
        const double f = fOf(std::hypot(x, y));
        return Vec3{-f * y, f * x, 0.0};
    };
    VelocityGradientFn fd = [&](std::span<const Vec3> pts, std::span<double> g) {
        const double h = 1e-3 * kCore;
        for (std::size_t i = 0; i < pts.size(); ++i) {
            for (int c = 0; c < 3; ++c) {
                Vec3 a = pts[i], b = pts[i];
                a[c] += h;
                b[c] -= h;
                const Vec3 du = (velocity(a) - velocity(b)) / (2.0 * h);
                for (int r = 0; r < 3; ++r)
                    g[9 * i + 3 * r + c] = du[r];
            }
        }
    };
    NarrowBandOptions opt;
    opt.spacing = 0.025;
    const GridField g = sampleQCriterion(particlesOnTheAxis(), fd, opt);
    const double qPeak = std::pow(kGamma / (2.0 * std::numbers::pi * kCore * kCore), 2);
    double worst = 0.0;
    for (int k = 0; k < g.dims[2]; ++k)
        for (int j = 0; j < g.dims[1]; ++j)
            for (int i = 0; i < g.dims[0]; ++i) {
                const Vec3 p = g.point(i, j, k);
                if (std::hypot(p.x - kX0, p.y - kY0) > 2.0 * kCore || std::abs(p.z) > 0.5) continue;
                worst = std::max(worst, std::abs(g.q[g.index(i, j, k)] - analyticQ(p)) / qPeak);
            }
    EXPECT_LT(worst, kQTolerance);
}

TEST(NarrowBandSampler, SamplesOnlyNearParticles) {
    ParticleField p;
    // Two distant clusters: the band must not fill the space between them.
    for (double x : {0.0, 10.0}) {
        p.position.push_back({x, 0.0, 0.0});
        p.alpha.push_back({0.0, 0.0, 1.0});
        p.coreRadius.push_back(0.1);
    }
    NarrowBandOptions opt;
    opt.spacing = 0.05;
    const NarrowBand band = planNarrowBand(p, opt);
    const std::size_t active = band.activePointCount();
    EXPECT_LT(active, band.grid.pointCount() / 3);
    // No block lies in the empty stretch between the clusters (one block = 8 points = 0.4 m).
    for (const GridBlock& b : band.blocks) {
        const double x0 = band.grid.point(b.first[0], 0, 0).x;
        const double x1 = band.grid.point(b.first[0] + b.count[0] - 1, 0, 0).x;
        EXPECT_TRUE(x1 < 1.0 || x0 > 9.0) << "block at x = " << x0 << " … " << x1;
    }
    // Every point within bandCores·ε of a particle is inside a listed block.
    std::size_t calls = 0;
    std::size_t evaluated = 0;
    VelocityGradientFn count = [&](std::span<const Vec3> pts, std::span<double> g) {
        ++calls;
        evaluated += pts.size();
        std::fill(g.begin(), g.end(), 0.0);
        for (std::size_t i = 0; i < pts.size(); ++i)
            g[9 * i + 1] = -1.0, g[9 * i + 3] = 1.0;  // rigid rotation
    };
    const GridField g = sampleNarrowBand(band, count);
    EXPECT_EQ(evaluated, active);
    for (int k = 0; k < g.dims[2]; ++k)
        for (int j = 0; j < g.dims[1]; ++j)
            for (int i = 0; i < g.dims[0]; ++i) {
                const Vec3 x = g.point(i, j, k);
                const double d = std::min(norm(x - p.position[0]), norm(x - p.position[1]));
                if (d <= opt.bandCores * 0.1) {
                    // Rigid rotation at rate 1 about z: Q = ½‖Ω‖² = ½·2·1² = 1, ω = (0, 0, 2).
                    ASSERT_DOUBLE_EQ(g.q[g.index(i, j, k)], 1.0);
                    ASSERT_DOUBLE_EQ(g.vorticity[g.index(i, j, k)].z, 2.0);
                }
            }
}

TEST(NarrowBandSampler, RejectsAGridAboveTheLimitWithAClearMessage) {
    ParticleField p = particlesOnTheAxis();
    p.position.push_back({1000.0, 0.0, 0.0});
    p.alpha.push_back({});
    p.coreRadius.push_back(kCore);
    NarrowBandOptions opt;
    opt.spacing = 0.01;
    try {
        planNarrowBand(p, opt);
        FAIL() << "expected std::invalid_argument";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("maxGridPoints"), std::string::npos) << e.what();
    }
}

TEST(NarrowBandSampler, AutomaticSpacingCoarsensToFitTheLimit) {
    ParticleField p = particlesOnTheAxis();
    p.position.push_back({1000.0, 0.0, 0.0});
    p.alpha.push_back({});
    p.coreRadius.push_back(kCore);
    NarrowBandOptions opt;
    opt.maxGridPoints = 1 << 20;
    const NarrowBand band = planNarrowBand(p, opt);
    EXPECT_LE(band.grid.pointCount(), opt.maxGridPoints);
    EXPECT_GT(band.grid.spacing.x, 0.5 * kCore);
}

TEST(NarrowBandSampler, QOfPureStrainIsNegativeAndOfRotationPositive) {
    const double strain[9] = {1, 0, 0, 0, -1, 0, 0, 0, 0};
    const double rotation[9] = {0, -1, 0, 1, 0, 0, 0, 0, 0};
    EXPECT_DOUBLE_EQ(qCriterion(strain), -1.0);
    EXPECT_DOUBLE_EQ(qCriterion(rotation), 1.0);
    const Vec3 w = vorticityFromGradient(rotation);
    EXPECT_DOUBLE_EQ(w.z, 2.0);
}

}  // namespace
}  // namespace mantafsi::snapshot
