// Bending and twist of a spar reach the fluid points through the offset interface points.
// The exact field (rigid sections) is linear across each section but its coefficients vary
// along the span; the error has a spanwise part, which falls as interface points are added, and
// a cross-section part from interpolating across the four points of a section, which does not
// (the pattern does not refine) and which shrinks as (section size / support radius)^2. Hence a
// support radius of the order of the span suits beam layouts (rigid motion stays exact at any
// radius, see RbfMapping).

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "mantafsi/interface/BeamInterfacePoints.hpp"
#include "mantafsi/interface/RbfMapping.hpp"

namespace mantafsi::coupling {
namespace {

constexpr double kSpan = 0.6;  // m

Vec3 rotate(const Vec3& axis, double angle, const Vec3& v) {
    return std::cos(angle) * v + std::sin(angle) * cross(axis, v) +
           (1.0 - std::cos(angle)) * dot(axis, v) * axis;
}

// Finite deformation of the spar, section at span s: deflection w(s) in z, flapwise rotation
// about x (slope of w), and pitch (twist) about the spar axis y.
struct Deformation {
    static double w(double s) { return 0.05 * (s / kSpan) * (s / kSpan); }
    static double slope(double s) { return std::atan(0.1 * s / (kSpan * kSpan)); }
    static double pitch(double s) { return 0.3 * std::sin(1.5 * s / kSpan); }
    // Rotation of the section: pitch about y first, then flapwise about x.
    static Vec3 apply(double s, const Vec3& v) {
        return rotate({1.0, 0.0, 0.0}, slope(s), rotate({0.0, 1.0, 0.0}, pitch(s), v));
    }
    // Current position of the material point (x, s, z) of a rigid section.
    static Vec3 position(const Vec3& p) {
        return Vec3{0.0, p.y, w(p.y)} + apply(p.y, Vec3{p.x, 0.0, p.z});
    }
};

struct Errors {
    double all = 0.0;
    double interior = 0.0;  // points at least 0.1 m from the spar ends
};

Errors mapError(int points, double radius, int* used) {
    std::vector<NodeFrame> nodes;
    std::vector<int> beam;
    for (int i = 0; i <= 240; ++i) {
        nodes.push_back({{0.0, kSpan * i / 240.0, 0.0}, {1.0, 0.0, 0.0}, {0.0, 0.0, 1.0}});
        beam.push_back(0);
    }
    BeamPointOptions o;
    o.targetPointCount = points;
    o.offsetY = 0.03;   // chordwise, m
    o.offsetZ = 0.005;  // thickness direction, m
    const auto layout = makeBeamInterfacePoints(nodes, beam, o);
    *used = static_cast<int>(layout.points.size());
    std::vector<NodeFrame> current;
    for (const auto& n : nodes) {
        const double s = n.position.y;
        current.push_back({Vec3{0.0, s, Deformation::w(s)}, Deformation::apply(s, n.sectionY),
                           Deformation::apply(s, n.sectionZ)});
    }
    std::mt19937 gen(11);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<Vec3> fluid;
    for (int i = 0; i < 1200; ++i) {
        fluid.push_back({-0.03 + 0.06 * u(gen), kSpan * u(gen), i % 2 == 0 ? 0.004 : -0.004});
    }
    RbfMappingOptions options;
    options.supportRadius = radius;
    const RbfMapping map(layout.points, fluid, options);
    const auto h = map.mapConsistent(interfacePointDisplacements(layout, current));
    Errors e;
    for (std::size_t i = 0; i < fluid.size(); ++i) {
        const double err = norm(fluid[i] + h[i] - Deformation::position(fluid[i]));
        e.all = std::max(e.all, err);
        if (fluid[i].y > 0.1 && fluid[i].y < kSpan - 0.1) {
            e.interior = std::max(e.interior, err);
        }
    }
    return e;
}

TEST(BeamPointsConvergence, SparBendingAndPitchErrorFallsWithPointCountToTheSectionLimit) {
    const double radius = 0.45;  // m, three quarters of the span
    double previous = 0.0;
    for (const int points : {40, 80, 160, 320}) {
        int used = 0;
        const Errors e = mapError(points, radius, &used);
        EXPECT_EQ(used, points);
        std::printf("[ Beam RBF ] support %.2f m, %3d points: max error %.3e m, interior %.3e m "
                    "(tip deflection %.3f m, pitch arm %.4f m)\n",
                    radius, used, e.all, e.interior, Deformation::w(kSpan),
                    0.03 * std::sin(Deformation::pitch(kSpan)));
        if (previous > 0.0) {
            EXPECT_LT(e.all, previous) << points << " points";
        }
        previous = e.all;
    }
    // At the baseline 80 points: under 0.3 % of the tip deflection (measured 1.5e-4 m).
    int used = 0;
    EXPECT_LT(mapError(80, radius, &used).all, 3e-3 * Deformation::w(kSpan));
}

TEST(BeamPointsConvergence, LargerSupportShrinksTheCrossSectionError) {
    double previous = 0.0;
    for (const double radius : {0.12, 0.2, 0.3, 0.6}) {
        int used = 0;
        const Errors e = mapError(320, radius, &used);
        std::printf("[ Beam RBF ] 320 points, support %.2f m: max error %.3e m\n", radius, e.all);
        if (previous > 0.0) {
            EXPECT_LT(e.all, previous) << "support " << radius << " m";
        }
        previous = e.all;
    }
}

}  // namespace
}  // namespace mantafsi::coupling
