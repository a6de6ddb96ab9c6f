#include "mantafsi/vortex/Remesh.hpp"

#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "mantafsi/core/Error.hpp"

namespace mantafsi::vortex {

Real m4Prime(Real s) {
    const Real a = std::fabs(s);
    if (a < 1.0) {
        return 1.0 - 2.5 * a * a + 1.5 * a * a * a;
    }
    if (a < 2.0) {
        return 0.5 * (2.0 - a) * (2.0 - a) * (1.0 - a);
    }
    return 0.0;
}

namespace {

/// Lattice index triple packed into one key (21 bits an axis, offset to be non-negative).
std::uint64_t nodeKey(long i, long j, long k) {
    constexpr long kOffset = 1L << 20;
    return (static_cast<std::uint64_t>(i + kOffset) << 42) |
           (static_cast<std::uint64_t>(j + kOffset) << 21) |
           static_cast<std::uint64_t>(k + kOffset);
}

struct Node {
    long i, j, k;
    Vec3 alpha;
    Real coreWeight = 0.0;  // sum of |alpha| W
    Real coreSum = 0.0;     // sum of |alpha| W eps
};

bool inside(const Vec3& p, const Vec3& lo, const Vec3& hi) {
    return p.x >= lo.x && p.y >= lo.y && p.z >= lo.z && p.x <= hi.x && p.y <= hi.y && p.z <= hi.z;
}

}  // namespace

RemeshReport remesh(ParticleSet& particles, const RemeshOptions& options) {
    MANTAFSI_ASSERT(options.spacing > 0.0, "spacing = " << options.spacing);
    MANTAFSI_ASSERT(options.threshold >= 0.0, "threshold = " << options.threshold);
    const Real h = options.spacing;
    // The lattice has 2^21 nodes an axis about the origin.
    constexpr Real kReach = static_cast<Real>((1L << 20) - 4);
    RemeshReport report;
    const std::size_t n = particles.size();
    std::vector<char> keep(n, 1);
    std::unordered_map<std::uint64_t, std::size_t> index;
    std::vector<Node> nodes;
    for (std::size_t p = 0; p < n; ++p) {
        const Vec3 x = particles.position(p);
        if (inside(x, options.keepMin, options.keepMax)) {
            continue;
        }
        const Real s[3] = {x.x / h, x.y / h, x.z / h};
        if (std::fabs(s[0]) > kReach || std::fabs(s[1]) > kReach || std::fabs(s[2]) > kReach) {
            continue;  // beyond the lattice: left as it is (the removal box takes such particles)
        }
        keep[p] = 0;
        ++report.moved;
        long first[3];
        Real w[3][4];
        for (int d = 0; d < 3; ++d) {
            first[d] = static_cast<long>(std::floor(s[d])) - 1;
            for (int q = 0; q < 4; ++q) {
                w[d][q] = m4Prime(s[d] - static_cast<Real>(first[d] + q));
            }
        }
        const Vec3 a = particles.strength(p);
        const Real an = norm(a);
        const Real eps = particles.eps()[p];
        for (int qi = 0; qi < 4; ++qi) {
            for (int qj = 0; qj < 4; ++qj) {
                for (int qk = 0; qk < 4; ++qk) {
                    const Real weight = w[0][qi] * w[1][qj] * w[2][qk];
                    if (weight == 0.0) {
                        continue;  // a particle on a node plane reaches only 3 nodes that way
                    }
                    const long i = first[0] + qi, j = first[1] + qj, k = first[2] + qk;
                    const auto [it, fresh] = index.try_emplace(nodeKey(i, j, k), nodes.size());
                    if (fresh) {
                        nodes.push_back({i, j, k, {}, 0.0, 0.0});
                    }
                    Node& node = nodes[it->second];
                    node.alpha += weight * a;
                    // M4' weights go negative beyond one spacing; the core average uses |W|.
                    node.coreWeight += std::fabs(weight) * an;
                    node.coreSum += std::fabs(weight) * an * eps;
                }
            }
        }
    }
    if (report.moved == 0) {
        return report;
    }
    particles.keepIf(keep);
    Real largest = 0.0;
    Real coreSum = 0.0;
    Real coreWeight = 0.0;
    for (const Node& node : nodes) {
        largest = std::fmax(largest, norm(node.alpha));
        coreSum += node.coreSum;
        coreWeight += node.coreWeight;
    }
    // Cores of nodes no strength reached (all-zero particles): the mean of all moved cores.
    const Real fallbackCore = coreWeight > 0.0 ? coreSum / coreWeight : h;
    const Real floor = options.threshold * largest;
    particles.reserve(particles.size() + nodes.size());
    for (const Node& node : nodes) {
        if (norm(node.alpha) <= floor) {
            ++report.dropped;
            report.droppedStrength += node.alpha;
            continue;
        }
        const Real eps = node.coreWeight > 0.0 ? node.coreSum / node.coreWeight : fallbackCore;
        particles.add({static_cast<Real>(node.i) * h, static_cast<Real>(node.j) * h,
                       static_cast<Real>(node.k) * h},
                      node.alpha, eps, h * h * h);
        ++report.created;
    }
    return report;
}

}  // namespace mantafsi::vortex
