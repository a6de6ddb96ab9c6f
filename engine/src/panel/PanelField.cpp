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
    const int axis =
        extent.x >= extent.y && extent.x >= extent.z ? 0 : (extent.y >= extent.z ? 1 : 2);
    // Split on a multiple of the block size so that only the last block can be partial.
    const int half = begin + ((end - begin + 1) / 2 + kBlockSize - 1) / kBlockSize * kBlockSize;
    const int mid = std::min(half, end);
    std::nth_element(index.begin() + begin, index.begin() + mid, index.begin() + end,
                     [&](int a, int b) {
                         return centroids[static_cast<std::size_t>(a)][axis] <
                                centroids[static_cast<std::size_t>(b)][axis];
                     });
    bisect(index, begin, mid, centroids);
    bisect(index, mid, end, centroids);
}

/// 4π × (velocity, symmetric gradient [xx, xy, xz, yy, yz, zz]) of a point source q and point
/// doublet m at offset r: u as pointSourceDoublet4Pi, ∇u = s I + b r rᵀ + c (m rᵀ + r mᵀ) with
/// s = (q − 3 m·r / r²) / r³, b = −3 (q − 5 m·r / r²) / r⁵, c = −3 / r⁵. Inline and branch-free
/// for the vectorised far-field loop.
struct PointGradient {
    Real u[3];
    Real g[6];
};
inline PointGradient
pointSourceDoubletGradient4Pi(Real rx, Real ry, Real rz, Real q, Real mx, Real my, Real mz) {
    const Real inv = 1.0 / std::sqrt(rx * rx + ry * ry + rz * rz);
    const Real inv2 = inv * inv;
    const Real inv3 = inv * inv2;
    const Real mr = (mx * rx + my * ry + mz * rz) * inv2;
    const Real sv = (q - 3.0 * mr) * inv3;
    const Real b = -3.0 * (q - 5.0 * mr) * inv3 * inv2;
    const Real c = -3.0 * inv3 * inv2;
    return {{sv * rx + mx * inv3, sv * ry + my * inv3, sv * rz + mz * inv3},
            {sv + b * rx * rx + 2.0 * c * mx * rx, b * rx * ry + c * (mx * ry + my * rx),
             b * rx * rz + c * (mx * rz + mz * rx), sv + b * ry * ry + 2.0 * c * my * ry,
             b * ry * rz + c * (my * rz + mz * ry), sv + b * rz * rz + 2.0 * c * mz * rz}};
}

}  // namespace

PanelField::PanelField(std::vector<Element> elements,
                       bool mirrorImage,
                       Real farFieldRatio,
                       Real coreRadius)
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
        const Real rq = kQuadratureFraction * farFieldRatio * s.diameter;
        quad2_.push_back(rq * rq);
        for (std::size_t p = 0; p < 4; ++p) {
            const Real w = s.gaussWeight[p];
            gaussSource_.push_back(e.sigma * w);
            gaussMoment_.push_back(
                {e.mu * w * s.normal.x, e.mu * w * s.normal.y, e.mu * w * s.normal.z});
        }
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

/// Adds panel j's point-formula velocity (and with kGradient its gradient's six sums) at
/// offset (rx, ry, rz).
template <bool kGradient>
inline void addPointTerm(Real rx,
                         Real ry,
                         Real rz,
                         Real q,
                         Real mx,
                         Real my,
                         Real mz,
                         Real& ux,
                         Real& uy,
                         Real& uz,
                         Real& g00,
                         Real& g01,
                         Real& g02,
                         Real& g11,
                         Real& g12,
                         Real& g22) {
    if constexpr (kGradient) {
        const PointGradient t = pointSourceDoubletGradient4Pi(rx, ry, rz, q, mx, my, mz);
        ux += t.u[0];
        uy += t.u[1];
        uz += t.u[2];
        g00 += t.g[0];
        g01 += t.g[1];
        g02 += t.g[2];
        g11 += t.g[3];
        g12 += t.g[4];
        g22 += t.g[5];
    } else {
        const Vec3 u = pointSourceDoublet4Pi({rx, ry, rz}, q, {mx, my, mz});
        ux += u.x;
        uy += u.y;
        uz += u.z;
    }
}

template <bool kGradient>
Vec3 PanelField::sum(const Vec3& x, VelocityGradient& g) const {
    Real ux = 0.0;
    Real uy = 0.0;
    Real uz = 0.0;
    // The point formulas' gradient is symmetric and traceless: six sums.
    Real g00 = 0.0;
    Real g01 = 0.0;
    Real g02 = 0.0;
    Real g11 = 0.0;
    Real g12 = 0.0;
    Real g22 = 0.0;
    const Real* cx = cx_.data();
    const Real* cy = cy_.data();
    const Real* cz = cz_.data();
    const Real* q = q_.data();
    const Real* mx = mx_.data();
    const Real* my = my_.data();
    const Real* mz = mz_.data();
    Vec3 exact{};
    VelocityGradient ge{};
    for (const Block& block : blocks_) {
        if (norm2(x - block.centre) > block.reach2) {
            // Every panel of the block is in its far field: one vectorised loop.
#pragma omp simd reduction(+ : ux, uy, uz, g00, g01, g02, g11, g12, g22)
            for (int j = block.begin; j < block.end; ++j) {
                addPointTerm<kGradient>(x.x - cx[j], x.y - cy[j], x.z - cz[j], q[j], mx[j], my[j],
                                        mz[j], ux, uy, uz, g00, g01, g02, g11, g12, g22);
            }
            continue;
        }
        for (int j = block.begin; j < block.end; ++j) {
            const auto k = static_cast<std::size_t>(j);
            const Vec3 r{x.x - cx[j], x.y - cy[j], x.z - cz[j]};
            const Real d2 = norm2(r);
            if (d2 > near2_[k]) {
                addPointTerm<kGradient>(r.x, r.y, r.z, q[j], mx[j], my[j], mz[j], ux, uy, uz, g00,
                                        g01, g02, g11, g12, g22);
                continue;
            }
            if (d2 > quad2_[k]) {
                for (std::size_t p = 0; p < 4; ++p) {
                    const Vec3 rg = x - shapes_[k].gaussPoint[p];
                    const Vec3& m = gaussMoment_[4 * k + p];
                    addPointTerm<kGradient>(rg.x, rg.y, rg.z, gaussSource_[4 * k + p], m.x, m.y,
                                            m.z, ux, uy, uz, g00, g01, g02, g11, g12, g22);
                }
                continue;
            }
            // The source's velocity is log-singular on its edges: doublet-only (wake) panels skip
            // it, so a point on a wake edge stays finite.
            if constexpr (kGradient) {
                Vec3 up{};
                VelocityGradient gp{};
                doubletVelocityGradient(shapes_[k], x, coreRadius_, up, gp);
                exact += up * mu_[k];
                for (std::size_t i = 0; i < 9; ++i) {
                    ge[i] += gp[i] * mu_[k];
                }
                if (sigma_[k] != 0.0) {
                    sourceVelocityGradient(shapes_[k], x, up, gp);
                    exact += up * sigma_[k];
                    for (std::size_t i = 0; i < 9; ++i) {
                        ge[i] += gp[i] * sigma_[k];
                    }
                }
            } else {
                if (sigma_[k] != 0.0) {
                    exact += sourceVelocity(shapes_[k], x, farFieldRatio_) * sigma_[k];
                }
                exact += doubletVelocity(shapes_[k], x, farFieldRatio_, coreRadius_) * mu_[k];
            }
        }
    }
    if constexpr (kGradient) {
        const VelocityGradient gf{g00, g01, g02, g01, g11, g12, g02, g12, g22};
        for (std::size_t i = 0; i < 9; ++i) {
            g[i] = gf[i] * kInv4Pi + ge[i];
        }
    }
    return Vec3{ux, uy, uz} * kInv4Pi + exact;
}

void PanelField::velocityGradientAt(const Vec3& x,
                                    Vec3& velocity,
                                    VelocityGradient& gradient) const {
    velocity = sum<true>(x, gradient);
    if (mirror_) {
        // The image field M u(M x), M = diag(1, -1, 1): its gradient is M G(M x) M.
        VelocityGradient gi{};
        velocity += mirrorY(sum<true>(mirrorY(x), gi));
        for (int i = 0; i < 3; ++i) {
            for (int k = 0; k < 3; ++k) {
                const Real sign = (i == 1) != (k == 1) ? -1.0 : 1.0;
                gradient[static_cast<std::size_t>(3 * i + k)] +=
                    sign * gi[static_cast<std::size_t>(3 * i + k)];
            }
        }
    }
}

void PanelField::velocityGradient(std::span<const Vec3> points,
                                  std::span<Vec3> velocity,
                                  std::span<VelocityGradient> gradient) const {
    MANTAFSI_ASSERT(points.size() == velocity.size() && points.size() == gradient.size(),
                    "points " << points.size() << " velocity " << velocity.size() << " gradient "
                              << gradient.size());
    const auto np = static_cast<long>(points.size());
#pragma omp parallel for schedule(dynamic, 16)
    for (long k = 0; k < np; ++k) {
        const auto i = static_cast<std::size_t>(k);
        velocityGradientAt(points[i], velocity[i], gradient[i]);
    }
}

Vec3 PanelField::velocityAt(const Vec3& x) const {
    VelocityGradient unused;
    Vec3 u = sum<false>(x, unused);
    if (mirror_) {
        u += mirrorY(sum<false>(mirrorY(x), unused));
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
