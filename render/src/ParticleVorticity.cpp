#include "mantafsi/render/ParticleVorticity.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <unordered_map>

#include "mantafsi/render/RenderError.hpp"

namespace mantafsi::render {

namespace {

struct Source {
    Vec3 x;
    Vec3 alpha;
    double eps;
};

std::int64_t cellKey(std::int64_t i, std::int64_t j, std::int64_t k) {
    // 21 bits per axis (offset to be non-negative) pack into one 64-bit key.
    constexpr std::int64_t kOffset = 1 << 20;
    return ((i + kOffset) << 42) | ((j + kOffset) << 21) | (k + kOffset);
}

}  // namespace

std::vector<Vec3> vorticityFromParticles(const snapshot::ParticleField& particles,
                                         std::span<const Vec3> points,
                                         bool mirrorAboutY0) {
    const std::size_t n = particles.particleCount();
    if (particles.alpha.size() != n || particles.coreRadius.size() != n) {
        throw RenderError("particles: position, alpha and coreRadius must have the same length");
    }
    std::vector<Vec3> omega(points.size());
    if (n == 0 || points.empty()) {
        return omega;
    }
    std::vector<Source> src;
    src.reserve(mirrorAboutY0 ? 2 * n : n);
    double epsMax = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        const double eps = particles.coreRadius[i];
        if (!(eps > 0.0)) {
            throw RenderError("particles.coreRadius[" + std::to_string(i) + "] must be positive");
        }
        epsMax = std::max(epsMax, eps);
        src.push_back({particles.position[i], particles.alpha[i], eps});
        if (mirrorAboutY0) {
            const Vec3& p = particles.position[i];
            const Vec3& a = particles.alpha[i];
            src.push_back({{p.x, -p.y, p.z}, {-a.x, a.y, -a.z}, eps});
        }
    }
    // Buckets one cutoff radius (of the largest core) wide: all contributors of a point lie in
    // its own bucket and the 26 around it.
    const double cell = kVorticityCutoffCores * epsMax;
    auto index = [cell](double v) { return static_cast<std::int64_t>(std::floor(v / cell)); };
    std::unordered_map<std::int64_t, std::vector<std::uint32_t>> buckets;
    for (std::size_t s = 0; s < src.size(); ++s) {
        buckets[cellKey(index(src[s].x.x), index(src[s].x.y), index(src[s].x.z))].push_back(
            static_cast<std::uint32_t>(s));
    }
    const double norm3 = std::pow(2.0 * std::numbers::pi, 1.5);
    const double cut2 = kVorticityCutoffCores * kVorticityCutoffCores;
    for (std::size_t p = 0; p < points.size(); ++p) {
        const Vec3& x = points[p];
        const std::int64_t ci = index(x.x), cj = index(x.y), ck = index(x.z);
        Vec3 w;
        for (std::int64_t dk = -1; dk <= 1; ++dk) {
            for (std::int64_t dj = -1; dj <= 1; ++dj) {
                for (std::int64_t di = -1; di <= 1; ++di) {
                    const auto it = buckets.find(cellKey(ci + di, cj + dj, ck + dk));
                    if (it == buckets.end()) {
                        continue;
                    }
                    for (std::uint32_t s : it->second) {
                        const Source& q = src[s];
                        const double rho2 = norm2(x - q.x) / (q.eps * q.eps);
                        if (rho2 < cut2) {
                            w +=
                                (std::exp(-0.5 * rho2) / (norm3 * q.eps * q.eps * q.eps)) * q.alpha;
                        }
                    }
                }
            }
        }
        omega[p] = w;
    }
    return omega;
}

}  // namespace mantafsi::render
