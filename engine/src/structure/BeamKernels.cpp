// ANCF cable and co-rotational beam energies (see Kernels.hpp for the differentiation scheme; the
// beam's Newton tangent comes from a second-order jet in 9 local coordinates, beamEnergy below).
#include <cmath>

#include "Kernels.hpp"

namespace mantafsi::structure::detail {
namespace {

using ad::V3;

// 5-point Gauss-Legendre on [0, 1]: exact to degree 9, so the axial energy (degree 8 in x for
// a cubic r) and the consistent mass (degree 6) are integrated exactly.
constexpr std::array<double, 5> kGx{0.046910077030668, 0.230765344947158, 0.5, 0.769234655052842,
                                    0.953089922969332};
constexpr std::array<double, 5> kGw{0.118463442528095, 0.239314335249683, 0.284444444444444,
                                    0.239314335249683, 0.118463442528095};

// Cubic Hermite shape functions on xi in [0, 1] for coordinates [r1, d1, r2, d2], x = xi l.
void hermite(double s, double l, double* S, double* Sx, double* Sxx) {
    S[0] = 1.0 - 3.0 * s * s + 2.0 * s * s * s;
    S[1] = l * (s - 2.0 * s * s + s * s * s);
    S[2] = 3.0 * s * s - 2.0 * s * s * s;
    S[3] = l * (-s * s + s * s * s);
    Sx[0] = (-6.0 * s + 6.0 * s * s) / l;
    Sx[1] = 1.0 - 4.0 * s + 3.0 * s * s;
    Sx[2] = (6.0 * s - 6.0 * s * s) / l;
    Sx[3] = -2.0 * s + 3.0 * s * s;
    Sxx[0] = (-6.0 + 12.0 * s) / (l * l);
    Sxx[1] = (-4.0 + 6.0 * s) / l;
    Sxx[2] = (6.0 - 12.0 * s) / (l * l);
    Sxx[3] = (-2.0 + 6.0 * s) / l;
}

// Gerstmayr-Irschik ANCF cable: Phi = int 1/2 EA eps^2 + 1/2 EI kappa^2 dx with the axial
// Green-Lagrange strain eps = (r_x.r_x - 1)/2 and kappa^2 = |r_x x r_xx|^2 / |r_x|^6 (straight,
// unit-slope reference; the sqrt-free form keeps the energy smooth at kappa = 0).
template <class T>
T cableEnergyT(const CableData& c, const LocalNode<T>* n) {
    T e(0.0);
    for (int g = 0; g < 5; ++g) {
        double S[4], Sx[4], Sxx[4];
        hermite(kGx[g], c.l, S, Sx, Sxx);
        const V3<T> rx = n[0].r * Sx[0] + n[0].d * Sx[1] + n[1].r * Sx[2] + n[1].d * Sx[3];
        const V3<T> rxx = n[0].r * Sxx[0] + n[0].d * Sxx[1] + n[1].r * Sxx[2] + n[1].d * Sxx[3];
        const T a2 = dot(rx, rx);
        const T eps = 0.5 * (a2 - 1.0);
        const V3<T> cr = cross(rx, rxx);
        const T k2 = dot(cr, cr) / (a2 * a2 * a2);
        e += (kGw[g] * c.l) * (0.5 * c.EA * eps * eps + 0.5 * c.EI * k2);
    }
    return e;
}

// Co-rotational beam after Battini & Pacoste (2002): element frame e1 along the chord, e2/e3
// from the mean of the nodes' carried section y axes; local deformational rotations
// theta_i = log(E^T R_i R0_i); local linear Euler-Bernoulli energy with axial, torsion and two
// bending stiffnesses. Geometric stiffness follows from differentiating through the frame.
template <class T>
T beamEnergyT(const BeamData& b, const LocalNode<T>* n) {
    const V3<T> chord = n[1].r - n[0].r;
    const T l = sqrt(dot(chord, chord));
    const V3<T> e1 = chord * (1.0 / l);
    // Section frames of the nodes, t_k = q_k q0k, as rotation-matrix columns.
    const auto a1 = ad::rotationColumns(ad::mul(n[0].q, b.q01));
    const auto a2 = ad::rotationColumns(ad::mul(n[1].q, b.q02));
    const V3<T> p = (a1[1] + a2[1]) * 0.5;
    const V3<T> c = cross(e1, p);
    const V3<T> e3 = c * (1.0 / sqrt(dot(c, c)));
    const V3<T> e2 = cross(e3, e1);
    auto localRotation = [&](const std::array<V3<T>, 3>& a) {
        return ad::logMatrix(V3<T>{dot(e1, a[0]), dot(e2, a[0]), dot(e3, a[0])},
                             V3<T>{dot(e1, a[1]), dot(e2, a[1]), dot(e3, a[1])},
                             V3<T>{dot(e1, a[2]), dot(e2, a[2]), dot(e3, a[2])});
    };
    const V3<T> th1 = localRotation(a1);
    const V3<T> th2 = localRotation(a2);
    const T u = l - b.l0;
    const T tw = th2.x - th1.x;
    // Euler-Bernoulli bending: K = EI/l [[4, 2], [2, 4]] on the end rotations of each plane.
    const T by = th1.y * th1.y + th1.y * th2.y + th2.y * th2.y;
    const T bz = th1.z * th1.z + th1.z * th2.z + th2.z * th2.z;
    return (0.5 * b.EA / b.l0) * u * u + (0.5 * b.GJ / b.l0) * tw * tw + (2.0 * b.EIy / b.l0) * by +
           (2.0 * b.EIz / b.l0) * bz;
}

// The beam energy depends on the positions only through the chord, so it is differentiated in
// 9 local coordinates x = [chord shift (3), rotation of node 0 (3), rotation of node 1 (3)]: node
// 1 is shifted by x[0..2] and node k's rotation is R_k exp(w_k), with the quaternion of exp(w)
// to second order, (1 - |w|^2 / 8, w / 2), so that second derivatives in w are exact at w = 0.
template <class T>
std::array<LocalNode<T>, 2> beamLocal(const NodeConfig* cfg, const T* x) {
    std::array<LocalNode<T>, 2> out;
    for (int k = 0; k < 2; ++k) {
        LocalNode<T>& n = out[k];
        n.r = ad::lift<T>(cfg[k].r);
        const T* w = x + 3 + 3 * k;
        const T w0 = T(1.0) - (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]) * 0.125;
        n.q = ad::mul(cfg[k].q, ad::Q4<T>{w0, w[0] * 0.5, w[1] * 0.5, w[2] * 0.5});
        n.d = V3<T>{T(0.0), T(0.0), T(0.0)};
    }
    out[1].r = out[1].r + V3<T>{x[0], x[1], x[2]};
    return out;
}

// Row/column of the 12 nodal coordinates [r0, w0, r1, w1] in the 9 local ones, and its sign.
constexpr std::array<int, 12> kBeamLocal{0, 1, 2, 3, 4, 5, 0, 1, 2, 6, 7, 8};
constexpr std::array<double, 12> kBeamSign{-1, -1, -1, 1, 1, 1, 1, 1, 1, 1, 1, 1};

}  // namespace

double cableEnergy(const CableData& c, const NodeConfig* n, double* f, double* Kt) {
    return evalEnergy<2>(n, [&](const auto* loc) { return cableEnergyT(c, loc); }, f, Kt);
}

std::array<double, 16> cableMass(double l, double rhoA) {
    std::array<double, 16> m{};
    for (int g = 0; g < 5; ++g) {
        double S[4], Sx[4], Sxx[4];
        hermite(kGx[g], l, S, Sx, Sxx);
        for (int a = 0; a < 4; ++a)
            for (int b = 0; b < 4; ++b) m[a * 4 + b] += kGw[g] * l * rhoA * S[a] * S[b];
    }
    return m;
}

double beamEnergy(const BeamData& b, const NodeConfig* n, double* f, double* Kt) {
    constexpr int L = 9;
    if (!f) {
        const auto loc = makeLocal<double, 2>(n, nullptr, nullptr);
        return beamEnergyT(b, loc.data());
    }
    if (!Kt) {
        using D = ad::Dual<double, L>;
        std::array<D, L> x{};
        for (int i = 0; i < L; ++i) x[i].d[i] = 1.0;
        const D e = beamEnergyT(b, beamLocal(n, x.data()).data());
        for (int i = 0; i < 12; ++i) f[i] = kBeamSign[i] * e.d[kBeamLocal[i]];
        return e.v;
    }
    using J = ad::Jet2<L>;
    std::array<J, L> x{};
    for (int i = 0; i < L; ++i) x[i] = J::variable(i, 0.0);
    const J e = beamEnergyT(b, beamLocal(n, x.data()).data());
    std::array<double, L * L> H{};
    for (int i = 0, k = 0; i < L; ++i)
        for (int j = i; j < L; ++j, ++k) H[i * L + j] = H[j * L + i] = e.h[k];
    for (int i = 0; i < 12; ++i) {
        f[i] = kBeamSign[i] * e.g[kBeamLocal[i]];
        for (int j = 0; j < 12; ++j)
            Kt[i * 12 + j] = kBeamSign[i] * kBeamSign[j] * H[kBeamLocal[i] * L + kBeamLocal[j]];
    }
    // The Newton update composes rotations, R exp(dx') exp(x): by Baker-Campbell-Hausdorff the
    // mixed derivative in x and x' adds (1/2) g . (e_j x e_i) to each node's rotation block, i.e.
    // (1/2) skew(g) with g that node's rotational gradient.
    for (int k = 0; k < 2; ++k) {
        const double* g = e.g.data() + 3 + 3 * k;
        const int o = 6 * k + 3;
        Kt[(o + 0) * 12 + o + 1] -= 0.5 * g[2];
        Kt[(o + 1) * 12 + o + 0] += 0.5 * g[2];
        Kt[(o + 0) * 12 + o + 2] += 0.5 * g[1];
        Kt[(o + 2) * 12 + o + 0] -= 0.5 * g[1];
        Kt[(o + 1) * 12 + o + 2] -= 0.5 * g[0];
        Kt[(o + 2) * 12 + o + 1] += 0.5 * g[0];
    }
    return e.v;
}

double beamEnergyAD(const BeamData& b, const NodeConfig* n, double* f, double* Kt) {
    return evalEnergy<2>(n, [&](const auto* loc) { return beamEnergyT(b, loc); }, f, Kt);
}

}  // namespace mantafsi::structure::detail
