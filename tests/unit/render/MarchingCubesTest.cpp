#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <numbers>
#include <set>
#include <utility>
#include <vector>

#include "mantafsi/render/MarchingCubes.hpp"

namespace mantafsi::render {
namespace {

struct SampledField {
    std::vector<double> values;
    ScalarGridView view;
};

SampledField sample(const std::function<double(const Vec3&)>& f,
                    const Vec3& lo,
                    const Vec3& hi,
                    double h) {
    SampledField s;
    s.view.origin = lo;
    s.view.spacing = {h, h, h};
    for (int a = 0; a < 3; ++a)
        s.view.dims[a] = static_cast<int>(std::ceil((hi[a] - lo[a]) / h)) + 1;
    const auto& d = s.view.dims;
    s.values.resize(static_cast<std::size_t>(d[0]) * d[1] * d[2]);
    for (int k = 0; k < d[2]; ++k)
        for (int j = 0; j < d[1]; ++j)
            for (int i = 0; i < d[0]; ++i)
                s.values[i + static_cast<std::size_t>(d[0]) *
                                 (j + static_cast<std::size_t>(d[1]) * k)] =
                    f({lo.x + i * h, lo.y + j * h, lo.z + k * h});
    s.view.values = s.values.data();
    return s;
}

struct Topology {
    bool closed = true;    // every undirected edge in exactly two triangles
    bool oriented = true;  // ... traversed once in each direction
    long euler = 0;        // V − E + F
};

Topology topology(const TriangleMesh& m) {
    std::map<std::pair<int, int>, int> directed;
    for (const auto& t : m.triangles)
        for (int e = 0; e < 3; ++e)
            ++directed[{t[e], t[(e + 1) % 3]}];
    Topology topo;
    std::set<std::pair<int, int>> undirected;
    for (const auto& [e, n] : directed) {
        undirected.insert({std::min(e.first, e.second), std::max(e.first, e.second)});
        const auto back = directed.find({e.second, e.first});
        if (n != 1) topo.oriented = false;
        if (back == directed.end()) {
            topo.closed = false;
        } else if (back->second != 1) {
            topo.oriented = false;
        }
    }
    std::set<int> used;
    for (const auto& t : m.triangles)
        used.insert(t.begin(), t.end());
    topo.euler = static_cast<long>(used.size()) - static_cast<long>(undirected.size()) +
                 static_cast<long>(m.triangles.size());
    return topo;
}

// The centre is off the grid's symmetry so that no grid point lies exactly on the surface.
const Vec3 kCentre{0.0123, 0.0371, -0.0213};
constexpr double kRadius = 1.0;
// Area tolerance of the issue (1 % at a fine grid).
constexpr double kAreaTolerance = 0.01;

double sphereField(const Vec3& p) {
    return kRadius - norm(p - kCentre);
}

constexpr double kTorusR = 1.0;
constexpr double kTorusTube = 0.35;
double torusField(const Vec3& p) {
    const Vec3 q = p - kCentre;
    const double rho = std::hypot(q.x, q.y);
    return kTorusTube - std::hypot(rho - kTorusR, q.z);
}

TEST(MarchingCubes, SphereIsClosedOrientedOutwardAndAreaConverges) {
    const double exact = 4.0 * std::numbers::pi * kRadius * kRadius;
    std::vector<double> errors;
    std::vector<double> spacings{0.12, 0.06, 0.03};
    for (double h : spacings) {
        const SampledField s = sample(sphereField, {-1.3, -1.3, -1.3}, {1.3, 1.3, 1.3}, h);
        const TriangleMesh m = extractIsosurface(s.view, 0.0);
        ASSERT_FALSE(m.triangles.empty());
        const Topology t = topology(m);
        EXPECT_TRUE(t.closed) << "h = " << h;
        EXPECT_TRUE(t.oriented) << "h = " << h;
        EXPECT_EQ(t.euler, 2) << "a sphere has Euler characteristic 2, h = " << h;
        // Outward winding encloses a positive volume close to 4/3 π R³.
        EXPECT_NEAR(m.signedVolume(), 4.0 / 3.0 * std::numbers::pi,
                    0.02 * 4.0 / 3.0 * std::numbers::pi);
        for (std::size_t v = 0; v < m.positions.size(); ++v) {
            ASSERT_GT(dot(m.normals[v], m.positions[v] - kCentre), 0.0)
                << "normal " << v << " points inwards";
        }
        errors.push_back(std::abs(m.area() - exact) / exact);
        std::printf("sphere h = %.3f: %zu triangles, relative area error %.3e\n", h,
                    m.triangles.size(), errors.back());
    }
    for (std::size_t i = 1; i < errors.size(); ++i) {
        const double order =
            std::log(errors[i - 1] / errors[i]) / std::log(spacings[i - 1] / spacings[i]);
        std::printf("sphere observed order of the area error: %.2f\n", order);
        // Linear interpolation on the grid: second order; 1.5 leaves room for the pre-asymptotic
        // range.
        EXPECT_GT(order, 1.5);
    }
    EXPECT_LT(errors.back(), kAreaTolerance);
}

TEST(MarchingCubes, TorusIsClosedOrientedAndAreaConverges) {
    const double exact = 4.0 * std::numbers::pi * std::numbers::pi * kTorusR * kTorusTube;
    std::vector<double> errors;
    std::vector<double> spacings{0.08, 0.04, 0.02};
    for (double h : spacings) {
        const SampledField s = sample(torusField, {-1.45, -1.45, -0.45}, {1.45, 1.45, 0.45}, h);
        const TriangleMesh m = extractIsosurface(s.view, 0.0);
        const Topology t = topology(m);
        EXPECT_TRUE(t.closed) << "h = " << h;
        EXPECT_TRUE(t.oriented) << "h = " << h;
        EXPECT_EQ(t.euler, 0) << "a torus has Euler characteristic 0, h = " << h;
        EXPECT_GT(m.signedVolume(), 0.0);
        errors.push_back(std::abs(m.area() - exact) / exact);
        std::printf("torus h = %.3f: %zu triangles, relative area error %.3e\n", h,
                    m.triangles.size(), errors.back());
    }
    for (std::size_t i = 1; i < errors.size(); ++i) {
        const double order =
            std::log(errors[i - 1] / errors[i]) / std::log(spacings[i - 1] / spacings[i]);
        std::printf("torus observed order of the area error: %.2f\n", order);
        EXPECT_GT(order, 1.5);
    }
    EXPECT_LT(errors.back(), kAreaTolerance);
}

TEST(MarchingCubes, SurfaceOnTheGridBoundaryIsOpenNotWrong) {
    // A plane cutting the whole box: an open sheet, still consistently oriented (normal −∇f).
    const SampledField s =
        sample([](const Vec3& p) { return 0.33 - p.z; }, {0, 0, 0}, {1, 1, 1}, 0.1);
    const TriangleMesh m = extractIsosurface(s.view, 0.0);
    EXPECT_NEAR(m.area(), 1.0, 1e-9);
    for (const Vec3& n : m.normals)
        EXPECT_NEAR(n.z, 1.0, 1e-12);
    for (const auto& t : m.triangles) {
        const Vec3 g =
            cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]);
        EXPECT_GT(g.z, 0.0);
    }
}

}  // namespace
}  // namespace mantafsi::render
