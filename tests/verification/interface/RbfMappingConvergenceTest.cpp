// Interpolation error of the RBF mapping for a smooth plate-bending field under refinement of
// the structural (source) grid, with the documented automatic support radius (a fixed multiple
// of the spacing) and with a fixed support radius. Observed orders are printed.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <vector>

#include "mantafsi/interface/RbfMapping.hpp"

namespace mantafsi::coupling {
namespace {

// Plate 0.6 m (span y) x 0.3 m (chord x); a smooth bending + twist deflection w(x, y) in z, m.
double bending(double x, double y) {
    return 0.02 * (1.0 - std::cos(std::numbers::pi * y / 1.2)) * (1.0 + 0.5 * std::sin(2.0 * x + 0.3)) +
           0.01 * x * y;
}

std::vector<Vec3> fluidPoints() {
    std::mt19937 gen(17);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<Vec3> p;
    for (int i = 0; i < 1200; ++i) {
        p.push_back({0.3 * u(gen), 0.6 * u(gen), 0.0});
    }
    return p;
}

struct Errors {
    double all = 0.0;       // max over the fluid points, m
    double interior = 0.0;  // max over fluid points at least 0.05 m inside the plate edges, m
};

// Errors at the fluid points for a source grid of (2m + 1) x (4m + 1) points (spacing h).
Errors mapError(int m, const RbfMappingOptions& options, double* spacing) {
    const double h = 0.15 / m;
    std::vector<Vec3> sources;
    for (int i = 0; i <= 2 * m; ++i) {
        for (int j = 0; j <= 4 * m; ++j) {
            sources.push_back({i * h, j * h, 0.0});
        }
    }
    const auto targets = fluidPoints();
    const RbfMapping map(sources, targets, options);
    EXPECT_EQ(map.polynomialAxes(), 2);
    std::vector<Vec3> w;
    for (const auto& s : sources) {
        w.push_back({0.0, 0.0, bending(s.x, s.y)});
    }
    const auto hz = map.mapConsistent(w);
    Errors err;
    for (std::size_t i = 0; i < targets.size(); ++i) {
        const Vec3& t = targets[i];
        const double e = std::abs(hz[i].z - bending(t.x, t.y));
        err.all = std::max(err.all, e);
        if (t.x > 0.05 && t.x < 0.25 && t.y > 0.05 && t.y < 0.55) {
            err.interior = std::max(err.interior, e);
        }
    }
    *spacing = h;
    return err;
}

// Refines the source grid (h = 0.075, 0.0375, 0.01875 m), prints errors and observed orders,
// checks that both errors decrease and that the last observed order of `which` exceeds minOrder.
void checkOrder(const char* label, const RbfMappingOptions& options, bool interiorOrder,
                double minOrder) {
    const std::vector<int> levels = {2, 4, 8};
    Errors previous;
    double previousH = 0.0;
    double lastOrder = 0.0;
    for (std::size_t l = 0; l < levels.size(); ++l) {
        double h = 0.0;
        const Errors err = mapError(levels[l], options, &h);
        if (l > 0) {
            const double orderAll = std::log(previous.all / err.all) / std::log(previousH / h);
            const double orderIn =
                std::log(previous.interior / err.interior) / std::log(previousH / h);
            std::printf("[ RBF     ] %s: h = %.5f m, max error %.3e m (order %.2f), interior "
                        "%.3e m (order %.2f)\n",
                        label, h, err.all, orderAll, err.interior, orderIn);
            EXPECT_LT(err.all, previous.all) << label << " h = " << h;
            EXPECT_LT(err.interior, previous.interior) << label << " h = " << h;
            lastOrder = interiorOrder ? orderIn : orderAll;
        } else {
            std::printf("[ RBF     ] %s: h = %.5f m, max error %.3e m, interior %.3e m\n", label,
                        h, err.all, err.interior);
        }
        previous = err;
        previousH = h;
    }
    EXPECT_GT(lastOrder, minOrder) << label;
}

// Stationary rule: the interior converges at about second order (observed 1.8-1.9); the
// maximum, reached next to the plate edges, levels off (known behaviour of stationary CS-RBF
// interpolation), so only its decrease is required.
TEST(RbfMappingConvergence, BendingFieldErrorDecreasesWithTheAutomaticSupportRule) {
    checkOrder("automatic support (8 spacings)", RbfMappingOptions{}, true, 1.5);
}

// Fixed support radius (non-stationary): the whole plate converges, faster than second order.
TEST(RbfMappingConvergence, BendingFieldErrorDecreasesWithAFixedSupportRadius) {
    RbfMappingOptions options;
    options.supportRadius = 0.25;  // m
    checkOrder("fixed support 0.25 m", options, false, 2.0);
}

}  // namespace
}  // namespace mantafsi::coupling
