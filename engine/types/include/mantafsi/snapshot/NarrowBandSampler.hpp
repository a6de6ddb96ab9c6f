#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "mantafsi/snapshot/Snapshot.hpp"
#include "mantafsi/snapshot/Vec3.hpp"

/// Q-criterion sampling on a grid restricted to the band around the vortex particles.
///
/// The velocity gradient comes from whoever owns the flow (the fluid solver, or an analytic
/// field in tests) through a callback, so this header needs neither the solver nor the renderer.
namespace mantafsi::snapshot {

/// Evaluates the velocity-gradient tensor at a batch of points.
///
/// points: positions, m, inertial frame. gradients: 9·points.size() values to fill, row-major
/// per point, gradients[9·i + 3·r + c] = ∂u_r/∂x_c at points[i], 1/s (r, c = 0, 1, 2 for x, y, z).
/// May be called many times; each call is independent, so an implementation may parallelise
/// inside a call. It must not keep the spans.
using VelocityGradientFn =
    std::function<void(std::span<const Vec3> points, std::span<double> gradients)>;

/// Q-criterion of one velocity-gradient tensor g (row-major ∂u_r/∂x_c, 1/s):
/// Q = ½(‖Ω‖² − ‖S‖²), S = ½(g + gᵀ), Ω = ½(g − gᵀ), Frobenius norms; result in 1/s².
inline double qCriterion(const double* g) {
    double s2 = 0.0;
    double w2 = 0.0;
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
            const double s = 0.5 * (g[3 * r + c] + g[3 * c + r]);
            const double w = 0.5 * (g[3 * r + c] - g[3 * c + r]);
            s2 += s * s;
            w2 += w * w;
        }
    }
    return 0.5 * (w2 - s2);
}

/// Vorticity ω = ∇ × u of one velocity-gradient tensor g (row-major ∂u_r/∂x_c), 1/s.
inline Vec3 vorticityFromGradient(const double* g) {
    return {g[3 * 2 + 1] - g[3 * 1 + 2], g[3 * 0 + 2] - g[3 * 2 + 0], g[3 * 1 + 0] - g[3 * 0 + 1]};
}

/// How the narrow-band grid is laid out.
struct NarrowBandOptions {
    double spacing = 0.0;    ///< Grid spacing, m, all axes; 0 = half the median core radius,
                             ///< coarsened as needed to stay within maxGridPoints.
    double bandCores = 3.0;  ///< Band half-width around each particle, in its core radii ε_i.
    int blockSize = 8;       ///< Points per block edge; blocks are the unit of sampling.
    std::size_t maxGridPoints = std::size_t{1} << 24;  ///< Named limit on the dense grid size.
    std::size_t batchPoints =
        16384;  ///< Points handed to one VelocityGradientFn call (at least one block).
};

/// A block of grid points: first point index per axis and the number of points per axis.
struct GridBlock {
    std::array<int, 3> first{0, 0, 0};  ///< Index of the block's first point per axis.
    std::array<int, 3> count{0, 0,
                             0};  ///< Number of points per axis (≤ blockSize at the grid end).
};

/// The grid enclosing the band and the blocks that touch it.
struct NarrowBand {
    GridField grid;  ///< Grid geometry (origin, spacing, dims); arrays left empty.
    std::vector<GridBlock>
        blocks;  ///< Blocks within bandCores·ε_i of some particle, in i-j-k order.

    /// Number of grid points inside the listed blocks (what sampling evaluates).
    std::size_t activePointCount() const {
        std::size_t n = 0;
        for (const GridBlock& b : blocks) {
            n += static_cast<std::size_t>(b.count[0]) * b.count[1] * b.count[2];
        }
        return n;
    }
};

/// Lays out the grid around the particles and lists the blocks within bandCores·ε_i of a
/// particle. Throws std::invalid_argument, naming the field, for unusable input (no particles,
/// mismatched arrays, a non-finite position, a non-positive core radius, an explicit spacing whose
/// grid exceeds maxGridPoints).
inline NarrowBand planNarrowBand(const ParticleField& particles, const NarrowBandOptions& options) {
    const std::size_t n = particles.particleCount();
    if (n == 0) {
        throw std::invalid_argument("narrow band: the snapshot has no particles to sample around");
    }
    if (particles.coreRadius.size() != n) {
        throw std::invalid_argument("narrow band: particles.coreRadius has " +
                                    std::to_string(particles.coreRadius.size()) +
                                    " entries, expected " + std::to_string(n));
    }
    if (options.blockSize < 1 || options.bandCores <= 0.0 || !(options.spacing >= 0.0)) {
        throw std::invalid_argument(
            "narrow band: options need blockSize >= 1, bandCores > 0 and spacing >= 0 (0 = "
            "automatic)");
    }
    Vec3 lo = particles.position[0];
    Vec3 hi = lo;
    for (std::size_t p = 0; p < n; ++p) {
        const double eps = particles.coreRadius[p];
        if (!(eps > 0.0) || !std::isfinite(eps)) {
            throw std::invalid_argument("narrow band: particles.coreRadius[" + std::to_string(p) +
                                        "] = " + std::to_string(eps) +
                                        " must be positive and finite");
        }
        const Vec3& x = particles.position[p];
        if (!std::isfinite(x.x) || !std::isfinite(x.y) || !std::isfinite(x.z)) {
            throw std::invalid_argument("narrow band: particles.position[" + std::to_string(p) +
                                        "] is not finite");
        }
        const double reach = options.bandCores * eps;
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], particles.position[p][a] - reach);
            hi[a] = std::max(hi[a], particles.position[p][a] + reach);
        }
    }
    const bool automatic = options.spacing == 0.0;
    double h = options.spacing;
    if (automatic) {
        std::vector<double> cores = particles.coreRadius;
        std::nth_element(cores.begin(), cores.begin() + static_cast<std::ptrdiff_t>(n / 2),
                         cores.end());
        h = 0.5 * cores[n / 2];
    }
    NarrowBand band;
    GridField& g = band.grid;
    // An automatic spacing grows (by 10 % a try) until the grid fits maxGridPoints; an
    // explicit one that does not fit is an error the caller has to resolve.
    while (true) {
        g.spacing = {h, h, h};
        double total = 1.0;
        for (int a = 0; a < 3; ++a) {
            // Snap the origin to a multiple of h so grids of successive snapshots line up.
            const double first = std::floor(lo[a] / h);
            const double last = std::ceil(hi[a] / h);
            g.origin[a] = first * h;
            const double count = last - first + 1.0;
            total *= count;
            g.dims[a] = std::isfinite(count) && count < 2e9 ? static_cast<int>(count) : 0;
        }
        if (std::isfinite(total) && total <= static_cast<double>(options.maxGridPoints)) {
            break;
        }
        if (!automatic) {
            throw std::invalid_argument(
                "narrow band: the grid around the particles would have more than maxGridPoints = " +
                std::to_string(options.maxGridPoints) + " points at spacing " + std::to_string(h) +
                " m; increase the spacing or remove far-away particles");
        }
        h *= 1.1;
    }
    const int bs = options.blockSize;
    const std::array<int, 3> nb{(g.dims[0] + bs - 1) / bs, (g.dims[1] + bs - 1) / bs,
                                (g.dims[2] + bs - 1) / bs};
    std::vector<std::uint8_t> marked(static_cast<std::size_t>(nb[0]) * nb[1] * nb[2], 0);
    for (std::size_t p = 0; p < n; ++p) {
        const double reach = options.bandCores * particles.coreRadius[p];
        std::array<int, 3> b0{};
        std::array<int, 3> b1{};
        for (int a = 0; a < 3; ++a) {
            const double x = particles.position[p][a] - g.origin[a];
            const int i0 = std::max(0, static_cast<int>(std::floor((x - reach) / h)));
            const int i1 = std::min(g.dims[a] - 1, static_cast<int>(std::ceil((x + reach) / h)));
            b0[a] = i0 / bs;
            b1[a] = i1 / bs;
        }
        for (int k = b0[2]; k <= b1[2]; ++k) {
            for (int j = b0[1]; j <= b1[1]; ++j) {
                for (int i = b0[0]; i <= b1[0]; ++i) {
                    marked[static_cast<std::size_t>(i) +
                           nb[0] * (static_cast<std::size_t>(j) +
                                    nb[1] * static_cast<std::size_t>(k))] = 1;
                }
            }
        }
    }
    for (int k = 0; k < nb[2]; ++k) {
        for (int j = 0; j < nb[1]; ++j) {
            for (int i = 0; i < nb[0]; ++i) {
                if (marked[static_cast<std::size_t>(i) +
                           nb[0] * (static_cast<std::size_t>(j) +
                                    nb[1] * static_cast<std::size_t>(k))] == 0) {
                    continue;
                }
                GridBlock b;
                b.first = {i * bs, j * bs, k * bs};
                for (int a = 0; a < 3; ++a) {
                    b.count[a] = std::min(bs, g.dims[a] - b.first[a]);
                }
                band.blocks.push_back(b);
            }
        }
    }
    return band;
}

/// Samples Q and vorticity at every point of the band's blocks through gradient; the other
/// grid points hold 0 (far-field value). Returns the filled grid.
inline GridField sampleNarrowBand(const NarrowBand& band,
                                  const VelocityGradientFn& gradient,
                                  std::size_t batchPoints = 16384) {
    GridField out = band.grid;
    out.q.assign(out.pointCount(), 0.0);
    out.vorticity.assign(out.pointCount(), Vec3{});
    std::vector<Vec3> points;
    std::vector<std::size_t> where;
    std::vector<double> grads;
    auto flush = [&]() {
        if (points.empty()) {
            return;
        }
        grads.assign(9 * points.size(), 0.0);
        gradient(std::span<const Vec3>(points), std::span<double>(grads));
        for (std::size_t m = 0; m < points.size(); ++m) {
            out.q[where[m]] = qCriterion(&grads[9 * m]);
            out.vorticity[where[m]] = vorticityFromGradient(&grads[9 * m]);
        }
        points.clear();
        where.clear();
    };
    for (const GridBlock& b : band.blocks) {
        for (int k = b.first[2]; k < b.first[2] + b.count[2]; ++k) {
            for (int j = b.first[1]; j < b.first[1] + b.count[1]; ++j) {
                for (int i = b.first[0]; i < b.first[0] + b.count[0]; ++i) {
                    points.push_back(out.point(i, j, k));
                    where.push_back(out.index(i, j, k));
                }
            }
        }
        if (points.size() >= batchPoints) {
            flush();
        }
    }
    flush();
    return out;
}

/// Plans the band around the particles and samples Q and vorticity in it (see planNarrowBand
/// and sampleNarrowBand); the usual entry point.
inline GridField sampleQCriterion(const ParticleField& particles,
                                  const VelocityGradientFn& gradient,
                                  const NarrowBandOptions& options = {}) {
    return sampleNarrowBand(planNarrowBand(particles, options), gradient, options.batchPoints);
}

}  // namespace mantafsi::snapshot
