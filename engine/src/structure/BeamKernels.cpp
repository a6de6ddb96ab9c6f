// ANCF cable and co-rotational beam energies (see Kernels.hpp for the differentiation scheme).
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
    const ad::Q4<T> t1 = ad::mul(n[0].q, liftQ<T>(b.q01));
    const ad::Q4<T> t2 = ad::mul(n[1].q, liftQ<T>(b.q02));
    const V3<T> ex{T(1.0), T(0.0), T(0.0)}, ey{T(0.0), T(1.0), T(0.0)}, ez{T(0.0), T(0.0), T(1.0)};
    const V3<T> p = (ad::rotate(t1, ey) + ad::rotate(t2, ey)) * 0.5;
    const V3<T> c = cross(e1, p);
    const V3<T> e3 = c * (1.0 / sqrt(dot(c, c)));
    const V3<T> e2 = cross(e3, e1);
    auto localRotation = [&](const ad::Q4<T>& tq) {
        const V3<T> a0 = ad::rotate(tq, ex), a1 = ad::rotate(tq, ey), a2 = ad::rotate(tq, ez);
        return ad::logMatrix(V3<T>{dot(e1, a0), dot(e2, a0), dot(e3, a0)},
                             V3<T>{dot(e1, a1), dot(e2, a1), dot(e3, a1)},
                             V3<T>{dot(e1, a2), dot(e2, a2), dot(e3, a2)});
    };
    const V3<T> th1 = localRotation(t1);
    const V3<T> th2 = localRotation(t2);
    const T u = l - b.l0;
    const T tw = th2.x - th1.x;
    // Euler-Bernoulli bending: K = EI/l [[4, 2], [2, 4]] on the end rotations of each plane.
    const T by = th1.y * th1.y + th1.y * th2.y + th2.y * th2.y;
    const T bz = th1.z * th1.z + th1.z * th2.z + th2.z * th2.z;
    return (0.5 * b.EA / b.l0) * u * u + (0.5 * b.GJ / b.l0) * tw * tw + (2.0 * b.EIy / b.l0) * by +
           (2.0 * b.EIz / b.l0) * bz;
}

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
    return evalEnergy<2>(n, [&](const auto* loc) { return beamEnergyT(b, loc); }, f, Kt);
}

}  // namespace mantafsi::structure::detail
