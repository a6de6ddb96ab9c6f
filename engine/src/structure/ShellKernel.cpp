// 4-node ANCF shell: nodal coordinates [r_k, d_k] (position and transverse slope d = r_z),
// bilinear interpolation r(xi, eta) + z d(xi, eta). Instead of thickness integration of the
// continuum Green-Lagrange strain (Yamashita et al. 2015), the energy is written with the
// equivalent shell strain measures of that kinematics, each remedied for locking:
//   membrane   eps_ab = (a_a.a_b - delta_ab)/2         normal parts by ANS (tied at edge midpoints)
//   bending    kap_ab = (a_a.d_,b + a_b.d_,a)/2        full 2x2 Gauss
//   tr. shear  gam_a  = a_a . d                        ANS / MITC4 (Bathe-Dvorkin tying points)
//   thickness  eps_zz = (d.d - 1)/2                    ANS tied at the nodes (no chord error)
// W = h/2 eps:C:eps + h^3/24 kap:C:kap + k_s G h |gam|^2 / 2 + E h eps_zz^2 / 2, C plane stress,
// k_s = 5/6. The thickness stretch is a separate penalty, so there is no Poisson thickness
// locking; the ANS tying replaces EAS for membrane locking of warped elements.
#include <cmath>

#include "Kernels.hpp"

namespace mantafsi::structure::detail {
namespace {

using ad::V3;

constexpr double kGauss = 0.577350269189626;  // 1/sqrt(3)
constexpr double kShear = 5.0 / 6.0;          // Reissner shear correction factor

struct Shape {
    double N[4], dxi[4], deta[4];
};
Shape shape(double xi, double eta) {
    static constexpr double sx[4] = {-1.0, 1.0, 1.0, -1.0};
    static constexpr double sy[4] = {-1.0, -1.0, 1.0, 1.0};
    Shape s{};
    for (int k = 0; k < 4; ++k) {
        s.N[k] = 0.25 * (1.0 + sx[k] * xi) * (1.0 + sy[k] * eta);
        s.dxi[k] = 0.25 * sx[k] * (1.0 + sy[k] * eta);
        s.deta[k] = 0.25 * sy[k] * (1.0 + sx[k] * xi);
    }
    return s;
}

template <class T>
V3<T> combine(const LocalNode<T>* n, const double* w, bool slope) {
    V3<T> r = (slope ? n[0].d : n[0].r) * w[0];
    for (int k = 1; k < 4; ++k) r = r + (slope ? n[k].d : n[k].r) * w[k];
    return r;
}

template <class T>
T shellEnergyT(const ShellData& s, const LocalNode<T>* n) {
    const double E = s.E, nu = s.nu, h = s.h, G = E / (2.0 * (1.0 + nu));
    const double c = E / (1.0 - nu * nu);
    // Tying-point covariant strains: eps_xixi and gam_xi at (0, -1), (0, 1); eps_etaeta and
    // gam_eta at (-1, 0), (1, 0). Reference values from the flat reference geometry.
    auto refDot = [&](const Shape& sh, bool xiA, bool xiB) {
        double ax[2] = {0.0, 0.0}, bx[2] = {0.0, 0.0};
        for (int k = 0; k < 4; ++k)
            for (int a = 0; a < 2; ++a) {
                ax[a] += (xiA ? sh.dxi[k] : sh.deta[k]) * s.X[k][a];
                bx[a] += (xiB ? sh.dxi[k] : sh.deta[k]) * s.X[k][a];
            }
        return ax[0] * bx[0] + ax[1] * bx[1];
    };
    T exx[2], eyy[2], gx[2], gy[2];
    for (int p = 0; p < 2; ++p) {
        const double sgn = p == 0 ? -1.0 : 1.0;
        const Shape sa = shape(0.0, sgn);
        const V3<T> rxi = combine(n, sa.dxi, false);
        const V3<T> da = combine(n, sa.N, true);
        exx[p] = 0.5 * (dot(rxi, rxi) - refDot(sa, true, true));
        gx[p] = dot(rxi, da);
        const Shape sb = shape(sgn, 0.0);
        const V3<T> reta = combine(n, sb.deta, false);
        const V3<T> db = combine(n, sb.N, true);
        eyy[p] = 0.5 * (dot(reta, reta) - refDot(sb, false, false));
        gy[p] = dot(reta, db);
    }
    T ezzNode[4];
    for (int k = 0; k < 4; ++k) ezzNode[k] = 0.5 * (dot(n[k].d, n[k].d) - 1.0);

    T e(0.0);
    for (int gp = 0; gp < 4; ++gp) {
        const double xi = (gp == 0 || gp == 3) ? -kGauss : kGauss;
        const double eta = gp < 2 ? -kGauss : kGauss;
        const Shape sh = shape(xi, eta);
        // Jacobian J_ai = dX_a / dxi_i and its inverse.
        double J[2][2] = {{0.0, 0.0}, {0.0, 0.0}};
        for (int k = 0; k < 4; ++k)
            for (int a = 0; a < 2; ++a) {
                J[a][0] += s.X[k][a] * sh.dxi[k];
                J[a][1] += s.X[k][a] * sh.deta[k];
            }
        const double det = J[0][0] * J[1][1] - J[0][1] * J[1][0];
        const double iJ[2][2] = {{J[1][1] / det, -J[0][1] / det}, {-J[1][0] / det, J[0][0] / det}};  // dxi_i/dX_a
        double dNdX[2][4];
        for (int k = 0; k < 4; ++k)
            for (int a = 0; a < 2; ++a) dNdX[a][k] = sh.dxi[k] * iJ[0][a] + sh.deta[k] * iJ[1][a];
        const V3<T> rxi = combine(n, sh.dxi, false);
        const V3<T> reta = combine(n, sh.deta, false);
        const V3<T> a1 = combine(n, dNdX[0], false);
        const V3<T> a2 = combine(n, dNdX[1], false);
        const V3<T> d1 = combine(n, dNdX[0], true);
        const V3<T> d2 = combine(n, dNdX[1], true);
        // Covariant membrane strains (ANS normal parts), then Cartesian eps = iJ^T eps_cov iJ.
        const T cxx = 0.5 * (1.0 - eta) * exx[0] + 0.5 * (1.0 + eta) * exx[1];
        const T cyy = 0.5 * (1.0 - xi) * eyy[0] + 0.5 * (1.0 + xi) * eyy[1];
        const T cxy = 0.5 * (dot(rxi, reta) - refDot(sh, true, false));
        auto cart = [&](int a, int b) {
            return cxx * (iJ[0][a] * iJ[0][b]) + cyy * (iJ[1][a] * iJ[1][b]) +
                   cxy * (iJ[0][a] * iJ[1][b] + iJ[1][a] * iJ[0][b]);
        };
        const T e11 = cart(0, 0), e22 = cart(1, 1), g12 = 2.0 * cart(0, 1);
        const T k11 = dot(a1, d1), k22 = dot(a2, d2), k12 = dot(a1, d2) + dot(a2, d1);
        const T gxi = 0.5 * (1.0 - eta) * gx[0] + 0.5 * (1.0 + eta) * gx[1];
        const T geta = 0.5 * (1.0 - xi) * gy[0] + 0.5 * (1.0 + xi) * gy[1];
        const T gam1 = gxi * iJ[0][0] + geta * iJ[1][0];
        const T gam2 = gxi * iJ[0][1] + geta * iJ[1][1];
        T ezz = ezzNode[0] * sh.N[0];
        for (int k = 1; k < 4; ++k) ezz += ezzNode[k] * sh.N[k];
        const T mem = c * (e11 * e11 + e22 * e22 + 2.0 * nu * e11 * e22 + 0.5 * (1.0 - nu) * g12 * g12);
        const T ben = c * (k11 * k11 + k22 * k22 + 2.0 * nu * k11 * k22 + 0.5 * (1.0 - nu) * k12 * k12);
        const T w = (0.5 * h) * mem + (h * h * h / 24.0) * ben + (0.5 * kShear * G * h) * (gam1 * gam1 + gam2 * gam2) +
                    (0.5 * E * h) * ezz * ezz;
        e += det * w;
    }
    return e;
}

}  // namespace

double shellEnergy(const ShellData& s, const NodeConfig* n, double* f, double* Kt) {
    return evalEnergy<4>(n, [&](const auto* loc) { return shellEnergyT(s, loc); }, f, Kt);
}

std::array<double, 64> shellMass(const ShellData& s, double rho) {
    // rho int (r + z d)^T (r + z d) dV: rho h N_a N_b for r, rho h^3/12 N_a N_b for d.
    std::array<double, 64> m{};
    for (int gp = 0; gp < 4; ++gp) {
        const double xi = (gp == 0 || gp == 3) ? -kGauss : kGauss;
        const double eta = gp < 2 ? -kGauss : kGauss;
        const Shape sh = shape(xi, eta);
        double J[2][2] = {{0.0, 0.0}, {0.0, 0.0}};
        for (int k = 0; k < 4; ++k)
            for (int a = 0; a < 2; ++a) {
                J[a][0] += s.X[k][a] * sh.dxi[k];
                J[a][1] += s.X[k][a] * sh.deta[k];
            }
        const double det = J[0][0] * J[1][1] - J[0][1] * J[1][0];
        for (int a = 0; a < 4; ++a)
            for (int b = 0; b < 4; ++b) {
                const double nn = det * sh.N[a] * sh.N[b];
                m[(2 * a) * 8 + 2 * b] += rho * s.h * nn;
                m[(2 * a + 1) * 8 + 2 * b + 1] += rho * s.h * s.h * s.h / 12.0 * nn;
            }
    }
    return m;
}

}  // namespace mantafsi::structure::detail
