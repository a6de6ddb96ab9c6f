#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "PanelTestMeshes.hpp"
#include "mantafsi/panel/Influence.hpp"
#include "mantafsi/panel/PanelSolver.hpp"

namespace mantafsi::panel {
namespace {

// A planar, non-rectangular quadrilateral tilted out of the coordinate planes.
PanelShape tiltedQuad() {
    const Vec3 o{0.1, -0.2, 0.3};
    const Vec3 e1 = normalized(Vec3{1.0, 0.2, 0.1});
    const Vec3 e2 = normalized(cross(Vec3{0.1, -0.3, 1.0}, e1));
    auto at = [&](double u, double v) { return o + e1 * u + e2 * v; };
    return makePanelShape(at(0.0, 0.0), at(1.0, -0.1), at(1.2, 0.8), at(-0.1, 0.7));
}

// Gauss–Legendre quadrature of the unit source potential over the (planar) quad, by the
// bilinear map of the unit square; n² points.
double quadratureSourcePotential(const PanelShape& p, const Vec3& P, int n) {
    std::vector<double> x(n), w(n);
    for (int i = 0; i < n; ++i) {  // Newton iteration on Legendre polynomials
        double t = std::cos(std::numbers::pi * (i + 0.75) / (n + 0.5));
        for (int it = 0; it < 100; ++it) {
            double p0 = 1.0, p1 = t;
            for (int k = 2; k <= n; ++k) {
                const double pk = ((2.0 * k - 1.0) * t * p1 - (k - 1.0) * p0) / k;
                p0 = p1;
                p1 = pk;
            }
            const double dp = n * (t * p1 - p0) / (t * t - 1.0);
            t -= p1 / dp;
            if (it > 5 && std::abs(p1) < 1e-15) {
                w[i] = 2.0 / ((1.0 - t * t) * dp * dp);
                break;
            }
            w[i] = 2.0 / ((1.0 - t * t) * dp * dp);
        }
        x[i] = t;
    }
    double sum = 0.0;
    const auto& q = p.node;
    for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) {
            const double u = 0.5 * (x[i] + 1.0), v = 0.5 * (x[j] + 1.0);
            const Vec3 Q = q[0] * ((1 - u) * (1 - v)) + q[1] * (u * (1 - v)) + q[2] * (u * v) +
                           q[3] * ((1 - u) * v);
            const Vec3 Qu = (q[1] - q[0]) * (1 - v) + (q[2] - q[3]) * v;
            const Vec3 Qv = (q[3] - q[0]) * (1 - u) + (q[2] - q[1]) * u;
            sum += 0.25 * w[i] * w[j] * norm(cross(Qu, Qv)) / norm(P - Q);
        }
    }
    return -sum / (4.0 * std::numbers::pi);
}

TEST(PanelInfluence, SourcePotentialMatchesQuadratureNearThePanel) {
    const PanelShape p = tiltedQuad();
    const Vec3 P = p.centroid + p.normal * 0.4 + Vec3{0.2, 0.1, 0.0};
    double s = 0.0, d = 0.0;
    panelPotentials(p, P, kExactOnly, s, d);
    // 40² Gauss points integrate the smooth integrand (distance ≥ 0.3 panel sizes) to ~1e-10.
    constexpr double kQuadratureTolerance = 1e-9;
    EXPECT_NEAR(s, quadratureSourcePotential(p, P, 40), kQuadratureTolerance);
}

TEST(PanelInfluence, VelocitiesAreGradientsOfThePotentials) {
    const PanelShape p = tiltedQuad();
    const double h = 1e-5;
    // Central differences with h = 1e-5 have truncation ~h² ≈ 1e-10 and round-off ~1e-16/h.
    constexpr double kFiniteDifferenceTolerance = 1e-8;
    for (const Vec3 P :
         {p.centroid + p.normal * 0.3, p.centroid - p.normal * 0.05 + Vec3{0.3, 0, 0},
          p.centroid + Vec3{1.5, 0.4, -0.3}}) {
        const Vec3 us = sourceVelocity(p, P, kExactOnly);
        const Vec3 ud = doubletVelocity(p, P, kExactOnly, 0.0);
        for (int c = 0; c < 3; ++c) {
            Vec3 dP{};
            dP[c] = h;
            double sp, dp, sm, dm;
            panelPotentials(p, P + dP, kExactOnly, sp, dp);
            panelPotentials(p, P - dP, kExactOnly, sm, dm);
            EXPECT_NEAR(us[c], (sp - sm) / (2 * h), kFiniteDifferenceTolerance)
                << "component " << c;
            EXPECT_NEAR(ud[c], (dp - dm) / (2 * h), kFiniteDifferenceTolerance)
                << "component " << c;
        }
    }
}

TEST(PanelInfluence, DoubletPotentialJumpsByOneAcrossThePanel) {
    const PanelShape p = tiltedQuad();
    const double eps = 1e-9;
    const double above = doubletPotential(p, p.centroid + p.normal * eps, kExactOnly);
    const double below = doubletPotential(p, p.centroid - p.normal * eps, kExactOnly);
    // The solid angle approaches ±2π within O(eps / size).
    constexpr double kLimitTolerance = 1e-7;
    EXPECT_NEAR(above, 0.5, kLimitTolerance);
    EXPECT_NEAR(below, -0.5, kLimitTolerance);
}

TEST(PanelInfluence, FarFieldFormulaMatchesExactAtLargeDistance) {
    const PanelShape p = tiltedQuad();
    for (const double ratio : {5.0, 10.0}) {
        const Vec3 P = p.centroid + normalized(Vec3{0.3, 0.5, 0.8}) * (ratio * p.diameter);
        double se, de, sf, df;
        panelPotentials(p, P, kExactOnly, se, de);
        panelPotentials(p, P, 0.0, sf, df);
        const Vec3 ue = doubletVelocity(p, P, kExactOnly, 0.0);
        const Vec3 uf = doubletVelocity(p, P, 0.0, 0.0);
        const Vec3 ve = sourceVelocity(p, P, kExactOnly);
        const Vec3 vf = sourceVelocity(p, P, 0.0);
        // The dropped quadrupole term is O((D / 2r)²): 1 % at 5 diameters, 0.25 % at 10.
        const double tol = 0.25 / (ratio * ratio);
        EXPECT_NEAR(sf / se, 1.0, tol) << "ratio " << ratio;
        EXPECT_NEAR(df / de, 1.0, tol) << "ratio " << ratio;
        EXPECT_LT(norm(uf - ue) / norm(ue), tol) << "ratio " << ratio;
        EXPECT_LT(norm(vf - ve) / norm(ve), tol) << "ratio " << ratio;
    }
}

TEST(PanelInfluence, GaussPointTierMatchesExactVelocities) {
    // Inside the far field (5 diameters) the velocities come from the 2 x 2 Gauss points beyond
    // half of it. Required: at least as accurate as the point formulas where they take over
    // (1 % at 5 diameters, FarFieldFormulaMatchesExactAtLargeDistance), with half of that as the
    // bound, and an error falling at least as (D / r)^3 across the band. Measured: 8.0e-4 at 2.55
    // diameters for the skewed quad, 3.5e-3 for the triangle (its collapsed Gauss points).
    constexpr Real kRatio = 5.0;
    constexpr Real kTolerance = 5e-3;
    constexpr Real kNear = 2.55;
    constexpr Real kFar = 4.9;
    for (const PanelShape& p :
         {tiltedQuad(), makePanelShape({0, 0, 0}, {1, 0, 0}, {0.3, 0.8, 0}, {0.3, 0.8, 0})}) {
        Real sum = 0.0;
        for (Real w : p.gaussWeight)
            sum += w;
        EXPECT_NEAR(sum, p.area, 1e-14 * p.area);
        Real worst[2] = {0.0, 0.0};
        for (int k = 0; k < 2; ++k) {
            const Real dist = k == 0 ? kNear : kFar;
            for (const Vec3 dir :
                 {Vec3{0.3, 0.5, 0.8}, Vec3{1.0, -0.2, 0.1}, Vec3{-0.4, 0.9, -0.3}}) {
                const Vec3 P = p.centroid + normalized(dir) * (dist * p.diameter);
                ASSERT_TRUE(inQuadratureBand(p, norm2(P - p.centroid), kRatio));
                const Vec3 se = sourceVelocity(p, P, kExactOnly);
                const Vec3 de = doubletVelocity(p, P, kExactOnly, 0.0);
                const Real es = norm(sourceVelocity(p, P, kRatio) - se) / norm(se);
                const Real ed = norm(doubletVelocity(p, P, kRatio, 0.0) - de) / norm(de);
                worst[k] = std::max({worst[k], es, ed});
            }
        }
        std::printf(
            "Gauss-point tier (triangle %d): worst relative velocity error %.2e at %.2f "
            "diameters, %.2e at %.2f\n",
            p.triangle ? 1 : 0, worst[0], kNear, worst[1], kFar);
        EXPECT_LT(worst[0], kTolerance);
        EXPECT_LT(worst[1], worst[0] * std::pow(kNear / kFar, 3.0));
    }
}

TEST(PanelInfluence, ClosedBodyDoubletsSumToMinusOneInsideAndZeroOutside) {
    const auto mesh = testing::ellipsoid(1.0, 0.8, 0.6, 12, 16);
    std::vector<PanelShape> shapes;
    for (const auto& p : mesh.panels) {
        shapes.push_back(
            makePanelShape(mesh.nodes[p[0]], mesh.nodes[p[1]], mesh.nodes[p[2]], mesh.nodes[p[3]]));
    }
    // Watertight triangles: the solid angles close to round-off.
    constexpr double kClosureTolerance = 1e-10;
    for (std::size_t i = 0; i < shapes.size(); i += 17) {
        double others = 0.0;
        for (std::size_t j = 0; j < shapes.size(); ++j) {
            if (j != i) {
                others += doubletPotential(shapes[j], shapes[i].centroid, kExactOnly);
            }
        }
        // Self term −1/2 (limit from inside) + the others = −1 (a full sphere of solid angle).
        EXPECT_NEAR(others + kDoubletSelfInfluence, -1.0, kClosureTolerance) << "panel " << i;
    }
    double outside = 0.0;
    for (const auto& s : shapes) {
        outside += doubletPotential(s, Vec3{1.5, 0.2, 0.1}, kExactOnly);
    }
    EXPECT_NEAR(outside, 0.0, kClosureTolerance);
}

TEST(PanelInfluence, TriangleIsAQuadWithCollapsedLastNode) {
    const Vec3 a{0, 0, 0}, b{1, 0, 0}, c{0.3, 0.9, 0};
    const PanelShape tri = makePanelShape(a, b, c, c);
    EXPECT_TRUE(tri.triangle);
    constexpr double kRoundOff = 1e-14;
    EXPECT_NEAR(tri.area, 0.45, kRoundOff);
    EXPECT_NEAR(tri.normal.z, 1.0, kRoundOff);
    const Vec3 P{0.4, 0.3, 0.2};
    // The solid angle of the triangle equals the single-triangle formula.
    EXPECT_NEAR(doubletPotential(tri, P, kExactOnly),
                triangleSolidAngle(a, b, c, P) / (4.0 * std::numbers::pi), kRoundOff);
}

}  // namespace
}  // namespace mantafsi::panel
