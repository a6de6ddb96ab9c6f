#include "mantafsi/interface/RbfMapping.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

namespace mantafsi::coupling {
namespace {

// Round-off tolerance relative to the field magnitude: Phi is assembled from an LDLT solve, a
// least-squares projector and a polynomial-consistency correction; observed errors are a few
// 1e-15, and 1e-12 leaves margin without hiding any interpolation (O(h^2)) error.
constexpr double kRoundOff = 1e-12;

std::vector<Vec3> randomCloud(int n, Vec3 lo, Vec3 hi, unsigned seed) {
    std::mt19937 gen(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<Vec3> p(static_cast<std::size_t>(n));
    for (auto& x : p) {
        x = {lo.x + (hi.x - lo.x) * u(gen), lo.y + (hi.y - lo.y) * u(gen),
             lo.z + (hi.z - lo.z) * u(gen)};
    }
    return p;
}

// Rodrigues rotation of v by angle about the unit axis.
Vec3 rotate(const Vec3& axis, double angle, const Vec3& v) {
    return std::cos(angle) * v + std::sin(angle) * cross(axis, v) +
           (1.0 - std::cos(angle)) * dot(axis, v) * axis;
}

struct Clouds {
    std::vector<Vec3> structure = randomCloud(80, {0.0, 0.0, -0.02}, {0.3, 0.6, 0.02}, 1);
    std::vector<Vec3> fluid = randomCloud(1200, {-0.01, -0.01, -0.03}, {0.31, 0.61, 0.03}, 2);
};

double maxNorm(const std::vector<Vec3>& v) {
    double m = 0.0;
    for (const auto& x : v) {
        m = std::max(m, norm(x));
    }
    return m;
}

TEST(RbfMapping, WendlandC4HasTheDocumentedShape) {
    EXPECT_DOUBLE_EQ(wendlandC4(0.0), 3.0);
    EXPECT_DOUBLE_EQ(wendlandC4(0.5), std::pow(0.5, 6) * (35.0 * 0.25 + 9.0 + 3.0));
    EXPECT_DOUBLE_EQ(wendlandC4(1.0), 0.0);
    EXPECT_DOUBLE_EQ(wendlandC4(1.5), 0.0);
    EXPECT_LT(wendlandC4(0.999), 1e-15);
}

TEST(RbfMapping, LinearFieldsAreReproducedExactly) {
    const Clouds c;
    const RbfMapping map(c.structure, c.fluid);
    EXPECT_EQ(map.polynomialAxes(), 3);
    auto field = [](const Vec3& x) {
        return Vec3{0.1 + 2.0 * x.x - 0.5 * x.y + 3.0 * x.z, -0.3 + 0.7 * x.y,
                    0.05 - 1.5 * x.x + 0.2 * x.z};
    };
    std::vector<Vec3> xs;
    for (const auto& p : c.structure) {
        xs.push_back(field(p));
    }
    const auto h = map.mapConsistent(xs);
    double err = 0.0;
    for (std::size_t i = 0; i < h.size(); ++i) {
        err = std::max(err, norm(h[i] - field(c.fluid[i])));
    }
    EXPECT_LT(err, kRoundOff * maxNorm(xs));
}

TEST(RbfMapping, RigidTranslationsAndRotationsAreReproducedToRoundOff) {
    const Clouds c;
    const RbfMapping map(c.structure, c.fluid);
    const Vec3 axis = normalized(Vec3{0.3, 1.0, -0.4});
    const Vec3 centre{0.15, 0.1, 0.0};
    const Vec3 shift{0.01, -0.02, 0.03};
    for (const double angle : {1e-4, 0.05, 0.7, 2.5}) {
        auto motion = [&](const Vec3& x) { return rotate(axis, angle, x - centre) + centre + shift - x; };
        std::vector<Vec3> xs;
        for (const auto& p : c.structure) {
            xs.push_back(motion(p));
        }
        const auto h = map.mapConsistent(xs);
        double err = 0.0;
        for (std::size_t i = 0; i < h.size(); ++i) {
            err = std::max(err, norm(h[i] - motion(c.fluid[i])));
        }
        EXPECT_LT(err, kRoundOff * maxNorm(xs)) << "rotation " << angle << " rad";
    }
}

TEST(RbfMapping, LinearFieldsStayExactWithAVeryLargeSupport) {
    // r_support = 10 m over a 0.6 m cloud: the RBF system is badly conditioned, yet rigid and
    // linear fields are still reproduced to round-off (polynomial-consistency correction).
    const Clouds c;
    RbfMappingOptions options;
    options.supportRadius = 10.0;
    const RbfMapping map(c.structure, c.fluid, options);
    std::vector<Vec3> xs;
    for (const auto& p : c.structure) {
        xs.push_back({p.x + 2.0 * p.y, p.z, 1.0 - p.y});
    }
    const auto h = map.mapConsistent(xs);
    double err = 0.0;
    for (std::size_t i = 0; i < h.size(); ++i) {
        const Vec3& t = c.fluid[i];
        err = std::max(err, norm(h[i] - Vec3{t.x + 2.0 * t.y, t.z, 1.0 - t.y}));
    }
    EXPECT_LT(err, kRoundOff * maxNorm(xs));
}

TEST(RbfMapping, VirtualWorkIsEqualForRandomLoads) {
    const Clouds c;
    const RbfMapping map(c.structure, c.fluid);
    for (unsigned seed = 10; seed < 15; ++seed) {
        const auto dx = randomCloud(80, {-1, -1, -1}, {1, 1, 1}, seed);
        const auto ff = randomCloud(1200, {-1, -1, -1}, {1, 1, 1}, seed + 100);
        const auto dh = map.mapConsistent(dx);
        const auto fs = map.mapConservative(ff);
        double wf = 0.0, ws = 0.0, scale = 0.0;
        for (std::size_t i = 0; i < ff.size(); ++i) {
            wf += dot(dh[i], ff[i]);
            scale += std::abs(dot(dh[i], ff[i]));
        }
        for (std::size_t j = 0; j < fs.size(); ++j) {
            ws += dot(dx[j], fs[j]);
        }
        // Equal by construction (transpose), so only summation-order round-off remains.
        EXPECT_NEAR(wf, ws, 1e-13 * scale) << "seed " << seed;
    }
}

TEST(RbfMapping, TotalForceAndMomentAreConserved) {
    const Clouds c;
    const RbfMapping map(c.structure, c.fluid);
    const auto ff = randomCloud(1200, {-1, -1, -1}, {1, 1, 1}, 7);
    const auto fs = map.mapConservative(ff);
    Vec3 forceF, forceS, momentF, momentS;
    double scale = 0.0;
    for (std::size_t i = 0; i < ff.size(); ++i) {
        forceF += ff[i];
        momentF += cross(c.fluid[i], ff[i]);
        scale += norm(ff[i]);
    }
    for (std::size_t j = 0; j < fs.size(); ++j) {
        forceS += fs[j];
        momentS += cross(c.structure[j], fs[j]);
    }
    EXPECT_LT(norm(forceF - forceS), kRoundOff * scale);
    EXPECT_LT(norm(momentF - momentS), kRoundOff * scale);
}

TEST(RbfMapping, FlatInterfaceDropsTheNormalAxisAndStaysExactInPlane) {
    // Sources on a tilted plane: a pure linear polynomial in x, y, z would be rank deficient.
    const Vec3 e1 = normalized(Vec3{1.0, 0.2, 0.3});
    const Vec3 e2 = normalized(cross(Vec3{0.0, 0.0, 1.0}, e1));
    const Vec3 origin{0.1, 0.2, 0.3};
    std::mt19937 gen(3);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<Vec3> sources, targets;
    for (int i = 0; i < 60; ++i) {
        sources.push_back(origin + 0.4 * u(gen) * e1 + 0.2 * u(gen) * e2);
    }
    for (int i = 0; i < 500; ++i) {
        targets.push_back(origin + 0.4 * u(gen) * e1 + 0.2 * u(gen) * e2);
    }
    const RbfMapping map(sources, targets);
    EXPECT_EQ(map.polynomialAxes(), 2);
    // In-plane rigid rotation plus translation (linear on the plane) is reproduced on the plane.
    const Vec3 n = normalized(cross(e1, e2));
    auto motion = [&](const Vec3& x) { return rotate(n, 0.4, x - origin) + origin + Vec3{0.0, 0.0, 0.01} - x; };
    std::vector<Vec3> xs;
    for (const auto& p : sources) {
        xs.push_back(motion(p));
    }
    const auto h = map.mapConsistent(xs);
    double err = 0.0;
    for (std::size_t i = 0; i < h.size(); ++i) {
        err = std::max(err, norm(h[i] - motion(targets[i])));
    }
    EXPECT_LT(err, kRoundOff * maxNorm(xs));

    // Collinear sources keep one axis.
    std::vector<Vec3> line;
    for (int i = 0; i < 20; ++i) {
        line.push_back(origin + 0.05 * i * e1);
    }
    const RbfMapping lineMap(line, targets);
    EXPECT_EQ(lineMap.polynomialAxes(), 1);
    std::vector<double> linear;
    for (const auto& p : line) {
        linear.push_back(2.0 + dot(p - origin, e1));
    }
    const auto hl = lineMap.mapConsistent(std::span<const double>(linear));
    for (std::size_t i = 0; i < targets.size(); ++i) {
        EXPECT_NEAR(hl[i], 2.0 + dot(targets[i] - origin, e1), kRoundOff * 4.0);
    }
}

TEST(RbfMapping, SupportRadiusRuleGivesEveryTargetEnoughSources) {
    const Clouds c;
    RbfMappingOptions options;
    options.minSourcesPerTarget = 10;
    const RbfMapping map(c.structure, c.fluid, options);
    EXPECT_GE(map.minSourcesSeenByTarget(), 10);
    // A far target enlarges the radius rather than seeing nothing.
    std::vector<Vec3> far = c.fluid;
    far.push_back({2.0, 2.0, 2.0});
    const RbfMapping farMap(c.structure, far, options);
    EXPECT_GE(farMap.minSourcesSeenByTarget(), 10);
    EXPECT_GT(farMap.supportRadius(), map.supportRadius());

    RbfMappingOptions fixed;
    fixed.supportRadius = 0.05;
    const RbfMapping fixedMap(c.structure, c.fluid, fixed);
    EXPECT_DOUBLE_EQ(fixedMap.supportRadius(), 0.05);
    EXPECT_LT(fixedMap.systemNonZeros(), map.systemNonZeros());
}

TEST(RbfMapping, ScalarAndVectorMappingsAgree) {
    const Clouds c;
    const RbfMapping map(c.structure, c.fluid);
    const auto xs = randomCloud(80, {-1, -1, -1}, {1, 1, 1}, 21);
    std::vector<double> sx;
    for (const auto& v : xs) {
        sx.push_back(v.y);
    }
    const auto h = map.mapConsistent(xs);
    const auto hs = map.mapConsistent(std::span<const double>(sx));
    for (std::size_t i = 0; i < h.size(); ++i) {
        EXPECT_NEAR(h[i].y, hs[i], 1e-14);
    }
    double row = 0.0;
    for (int j = 0; j < map.sourceCount(); ++j) {
        row += map.weight(5, j);
    }
    EXPECT_NEAR(row, 1.0, kRoundOff);  // constants are reproduced: rows sum to one
}

TEST(RbfMapping, CoincidentSourcesAreRejected) {
    std::vector<Vec3> s = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 0, 0}};
    const std::vector<Vec3> t = {{0.5, 0.5, 0}};
    EXPECT_THROW(RbfMapping(s, t), std::invalid_argument);
    EXPECT_THROW(RbfMapping(std::vector<Vec3>{}, t), std::invalid_argument);
}

}  // namespace
}  // namespace mantafsi::coupling
