#include "mantafsi/panel/PanelField.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "mantafsi/core/Error.hpp"

namespace mantafsi::panel {

namespace {

/// Panels per block: large enough for the vectorised loop to pay, small enough that a block's
/// sphere stays tight (the wing's panels are ~1/20 of the chord, the near field 5 diameters).
constexpr int kBlockSize = 32;

/// Orders `index[begin, end)` by recursive bisection along the longest side of the centroids'
/// bounding box, so that consecutive runs of kBlockSize panels are spatially compact.
void bisect(std::vector<int>& index, int begin, int end, const std::vector<Vec3>& centroids) {
    if (end - begin <= kBlockSize) {
        return;
    }
    Vec3 lo = centroids[static_cast<std::size_t>(index[static_cast<std::size_t>(begin)])];
    Vec3 hi = lo;
    for (int k = begin; k < end; ++k) {
        const Vec3& c = centroids[static_cast<std::size_t>(index[static_cast<std::size_t>(k)])];
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], c[a]);
            hi[a] = std::max(hi[a], c[a]);
        }
    }
    const Vec3 extent = hi - lo;
    const int axis = extent.x >= extent.y && extent.x >= extent.z ? 0 : (extent.y >= extent.z ? 1 : 2);
    // Split on a multiple of the block size so that only the last block can be partial.
    const int half = begin + ((end - begin + 1) / 2 + kBlockSize - 1) / kBlockSize * kBlockSize;
    const int mid = std::min(half, end);
    std::nth_element(index.begin() + begin, index.begin() + mid, index.begin() + end, [&](int a, int b) {
        return centroids[static_cast<std::size_t>(a)][axis] < centroids[static_cast<std::size_t>(b)][axis];
    });
    bisect(index, begin, mid, centroids);
    bisect(index, mid, end, centroids);
}

}  // namespace

PanelField::PanelField(std::vector<Element> elements, bool mirrorImage, Real farFieldRatio, Real coreRadius)
    : mirror_(mirrorImage), farFieldRatio_(farFieldRatio), coreRadius_(coreRadius) {
    MANTAFSI_ASSERT(farFieldRatio > 0.0, "farFieldRatio = " << farFieldRatio);
    const int n = static_cast<int>(elements.size());
    std::vector<Vec3> centroids(elements.size());
    for (std::size_t j = 0; j < elements.size(); ++j) {
        centroids[j] = elements[j].shape.centroid;
    }
    std::vector<int> order(elements.size());
    std::iota(order.begin(), order.end(), 0);
    bisect(order, 0, n, centroids);

    shapes_.reserve(elements.size());
    for (int j : order) {
        const Element& e = elements[static_cast<std::size_t>(j)];
        const PanelShape& s = e.shape;
        shapes_.push_back(s);
        sigma_.push_back(e.sigma);
        mu_.push_back(e.mu);
        cx_.push_back(s.centroid.x);
        cy_.push_back(s.centroid.y);
        cz_.push_back(s.centroid.z);
        q_.push_back(e.sigma * s.area);
        mx_.push_back(e.mu * s.area * s.normal.x);
        my_.push_back(e.mu * s.area * s.normal.y);
        mz_.push_back(e.mu * s.area * s.normal.z);
        const Real r = farFieldRatio * s.diameter;
        near2_.push_back(r * r);
    }
    for (int b = 0; b < n; b += kBlockSize) {
        Block block;
        block.begin = b;
        block.end = std::min(n, b + kBlockSize);
        for (int j = block.begin; j < block.end; ++j) {
            block.centre += shapes_[static_cast<std::size_t>(j)].centroid;
        }
        block.centre = block.centre / static_cast<Real>(block.end - block.begin);
        Real reach = 0.0;
        for (int j = block.begin; j < block.end; ++j) {
            const PanelShape& s = shapes_[static_cast<std::size_t>(j)];
            reach = std::max(reach, norm(s.centroid - block.centre) + farFieldRatio * s.diameter);
        }
        block.reach2 = reach * reach;
        blocks_.push_back(block);
    }
}

Vec3 PanelField::sumOnce(const Vec3& x) const {
    Real ux = 0.0;
    Real uy = 0.0;
    Real uz = 0.0;
    const Real* cx = cx_.data();
    const Real* cy = cy_.data();
    const Real* cz = cz_.data();
    const Real* q = q_.data();
    const Real* mx = mx_.data();
    const Real* my = my_.data();
    const Real* mz = mz_.data();
    Vec3 exact{};
    for (const Block& block : blocks_) {
        if (norm2(x - block.centre) > block.reach2) {
            // Every panel of the block is in its far field: one vectorised loop.
#pragma omp simd reduction(+ : ux, uy, uz)
            for (int j = block.begin; j < block.end; ++j) {
                const Vec3 u =
                    pointSourceDoublet4Pi({x.x - cx[j], x.y - cy[j], x.z - cz[j]}, q[j], {mx[j], my[j], mz[j]});
                ux += u.x;
                uy += u.y;
                uz += u.z;
            }
            continue;
        }
        for (int j = block.begin; j < block.end; ++j) {
            const auto k = static_cast<std::size_t>(j);
            const Vec3 r{x.x - cx[j], x.y - cy[j], x.z - cz[j]};
            if (norm2(r) > near2_[k]) {
                const Vec3 u = pointSourceDoublet4Pi(r, q[j], {mx[j], my[j], mz[j]});
                ux += u.x;
                uy += u.y;
                uz += u.z;
                continue;
            }
            // The source's velocity is log-singular on its edges: doublet-only (wake) panels skip
            // it, so a point on a wake edge stays finite.
            if (sigma_[k] != 0.0) {
                exact += sourceVelocity(shapes_[k], x, farFieldRatio_) * sigma_[k];
            }
            exact += doubletVelocity(shapes_[k], x, farFieldRatio_, coreRadius_) * mu_[k];
        }
    }
    return Vec3{ux, uy, uz} * kInv4Pi + exact;
}

Vec3 PanelField::velocityAt(const Vec3& x) const {
    Vec3 u = sumOnce(x);
    if (mirror_) {
        u += mirrorY(sumOnce(mirrorY(x)));
    }
    return u;
}

void PanelField::velocity(std::span<const Vec3> points, std::span<Vec3> velocity) const {
    MANTAFSI_ASSERT(points.size() == velocity.size(),
                    "points " << points.size() << " velocity " << velocity.size());
    const auto np = static_cast<long>(points.size());
#pragma omp parallel for schedule(dynamic, 16)
    for (long k = 0; k < np; ++k) {
        velocity[static_cast<std::size_t>(k)] = velocityAt(points[static_cast<std::size_t>(k)]);
    }
}

}  // namespace mantafsi::panel
