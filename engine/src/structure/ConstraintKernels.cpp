// Holonomic constraint kernels g(q, t) = 0 (index 3, position level); see Kernels.hpp.
// Node a is n[0] (the ground is an identity frame at the origin), node b is n[1].
#include <cmath>

#include "Kernels.hpp"

namespace mantafsi::structure::detail {
namespace {

using ad::Q4;
using ad::V3;

template <class T>
V3<T> point(const LocalNode<T>& n, const std::array<double, 3>& s) {
    return n.r + ad::rotate(n.q, ad::lift<T>(s));
}

// Orientation error: vector part of conj(target) * q = sin(angle/2) axis (3 rows, zero iff the
// orientations agree, non-singular near agreement).
template <class T>
V3<T> rotationError(const Q4<T>& target, const Q4<T>& q) {
    return ad::vecPart(ad::mul(ad::conj(target), q));
}

template <class T>
int residualT(const ConstraintData& c, const LocalNode<T>* n, double t, std::array<T, 6>& g) {
    const LocalNode<T>& a = n[0];
    const LocalNode<T>& b = n[1];
    auto put = [&](int i, const V3<T>& v) {
        g[i] = v.x;
        g[i + 1] = v.y;
        g[i + 2] = v.z;
    };
    switch (c.type) {
        case ConstraintType::Clamp:
            if (c.phi) {
                const double sd = c.phi(t);
                put(0, b.r - ad::lift<T>({c.r0[0] + sd * c.drive[0], c.r0[1] + sd * c.drive[1],
                                          c.r0[2] + sd * c.drive[2]}));
            } else {
                put(0, b.r - ad::lift<T>(c.r0));
            }
            if (c.bFrame) {
                put(3, rotationError(liftQ<T>(c.q0), b.q));
                return 6;
            }
            // ANCF: the slope direction is fixed, its length (axial stretch) stays free.
            g[3] = dot(b.d, ad::lift<T>(c.u));
            g[4] = dot(b.d, ad::lift<T>(c.w));
            return 5;
        case ConstraintType::Pin:
            put(0, b.r - ad::lift<T>(c.r0));
            return 3;
        case ConstraintType::Spherical:
            put(0, point(a, c.sa) - point(b, c.sb));
            return 3;
        case ConstraintType::Revolute: {
            put(0, point(a, c.sa) - point(b, c.sb));
            const V3<T> za = ad::rotate(a.q, ad::lift<T>(c.axisA));
            g[3] = dot(za, ad::rotate(b.q, ad::lift<T>(c.u)));
            g[4] = dot(za, ad::rotate(b.q, ad::lift<T>(c.w)));
            return 5;
        }
        case ConstraintType::Weld:
            put(0, point(a, c.sa) - point(b, c.sb));
            put(3, rotationError(ad::mul(a.q, liftQ<T>(c.q0)), b.q));
            return 6;
        case ConstraintType::Motor: {
            put(0, point(a, c.sa) - point(b, c.sb));
            const double half = 0.5 * c.phi(t);
            const double s = std::sin(half);
            const Q4<double> qphi{std::cos(half), s * c.axisA[0], s * c.axisA[1], s * c.axisA[2]};
            put(3, rotationError(ad::mul(ad::mul(a.q, liftQ<T>(qphi)), liftQ<T>(c.q0)), b.q));
            return 6;
        }
        case ConstraintType::Prismatic: {
            put(0, rotationError(liftQ<T>(c.q0), b.q));
            const V3<T> dr = b.r - ad::lift<T>(c.r0);
            g[3] = dot(dr, ad::lift<T>(c.u));
            g[4] = dot(dr, ad::lift<T>(c.w));
            return 5;
        }
        case ConstraintType::PointLink:
            put(0, b.r - point(a, c.sa));
            return 3;
        case ConstraintType::SlopeLink:
            g[0] = dot(b.d, ad::rotate(a.q, ad::lift<T>(c.u)));
            g[1] = dot(b.d, ad::rotate(a.q, ad::lift<T>(c.w)));
            return 2;
    }
    return 0;
}

}  // namespace

int constraintEval(const ConstraintData& c, const NodeConfig* n, double t, const double* lambda,
                   double* g, double* G, double* H) {
    constexpr int N = 12;
    if (!G) {
        const auto loc = makeLocal<double, 2>(n, nullptr, nullptr);
        std::array<double, 6> out{};
        const int m = residualT(c, loc.data(), t, out);
        for (int k = 0; k < m; ++k) g[k] = out[k];
        return m;
    }
    using D1 = ad::Dual<double, N>;
    using D2 = ad::Dual<D1, N>;
    std::array<D2, N> xo{};
    std::array<D2, N> xi{};
    for (int i = 0; i < N; ++i) {
        xo[i].d[i] = D1(1.0);
        xi[i].v.d[i] = 1.0;
    }
    const auto loc = makeLocal<D2, 2>(n, xo.data(), xi.data());
    std::array<D2, 6> out{};
    const int m = residualT(c, loc.data(), t, out);
    for (int k = 0; k < m; ++k) {
        g[k] = out[k].v.v;
        for (int i = 0; i < N; ++i) G[k * N + i] = out[k].v.d[i];
    }
    if (H) {
        // Tangent of G^T lambda: sum_k lambda_k d^2 g_k / dx dx' (manifold mixed derivative).
        for (int i = 0; i < N * N; ++i) H[i] = 0.0;
        for (int k = 0; k < m; ++k)
            for (int i = 0; i < N; ++i)
                for (int j = 0; j < N; ++j) H[i * N + j] += lambda[k] * out[k].d[j].d[i];
    }
    return m;
}

}  // namespace mantafsi::structure::detail
