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
#include <algorithm>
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

double shellEnergyAD(const ShellData& s, const NodeConfig* n, double* f, double* Kt) {
    return evalEnergy<4>(n, [&](const auto* loc) { return shellEnergyT(s, loc); }, f, Kt);
}

namespace {

// Linear combination of the nodal vectors p_a and the quadratic forms built from them; the same
// strain definitions as shellEnergyT, assembled once per element.
using Coef = std::array<double, 8>;

Coef positions(const double* w) {
    Coef c{};
    for (int k = 0; k < 4; ++k) c[2 * k] = w[k];
    return c;
}
Coef slopes(const double* w) {
    Coef c{};
    for (int k = 0; k < 4; ++k) c[2 * k + 1] = w[k];
    return c;
}
QuadStrain dotForm(const Coef& a, const Coef& b, double scale = 1.0) {
    QuadStrain q;
    for (int i = 0; i < 8; ++i)
        for (int j = 0; j < 8; ++j) q.C[i * 8 + j] = 0.5 * scale * (a[i] * b[j] + b[i] * a[j]);
    return q;
}
QuadStrain lin(double a, const QuadStrain& x, double b, const QuadStrain& y) {
    QuadStrain q;
    for (int i = 0; i < 64; ++i) q.C[i] = a * x.C[i] + b * y.C[i];
    q.c0 = a * x.c0 + b * y.c0;
    return q;
}

}  // namespace

void prepareShell(ShellData& s) {
    const double E = s.E, nu = s.nu, h = s.h, G = E / (2.0 * (1.0 + nu));
    const double c = E / (1.0 - nu * nu);
    auto refDot = [&](const Shape& sh, bool xiA, bool xiB) {
        double ax[2] = {0.0, 0.0}, bx[2] = {0.0, 0.0};
        for (int k = 0; k < 4; ++k)
            for (int a = 0; a < 2; ++a) {
                ax[a] += (xiA ? sh.dxi[k] : sh.deta[k]) * s.X[k][a];
                bx[a] += (xiB ? sh.dxi[k] : sh.deta[k]) * s.X[k][a];
            }
        return ax[0] * bx[0] + ax[1] * bx[1];
    };
    QuadStrain exx[2], eyy[2], gx[2], gy[2];
    for (int p = 0; p < 2; ++p) {
        const double sgn = p == 0 ? -1.0 : 1.0;
        const Shape sa = shape(0.0, sgn);
        exx[p] = dotForm(positions(sa.dxi), positions(sa.dxi), 0.5);
        exx[p].c0 = -0.5 * refDot(sa, true, true);
        gx[p] = dotForm(positions(sa.dxi), slopes(sa.N));
        const Shape sb = shape(sgn, 0.0);
        eyy[p] = dotForm(positions(sb.deta), positions(sb.deta), 0.5);
        eyy[p].c0 = -0.5 * refDot(sb, false, false);
        gy[p] = dotForm(positions(sb.deta), slopes(sb.N));
    }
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
        const double iJ[2][2] = {{J[1][1] / det, -J[0][1] / det}, {-J[1][0] / det, J[0][0] / det}};
        double dNdX[2][4];
        for (int k = 0; k < 4; ++k)
            for (int a = 0; a < 2; ++a) dNdX[a][k] = sh.dxi[k] * iJ[0][a] + sh.deta[k] * iJ[1][a];
        const QuadStrain cxx = lin(0.5 * (1.0 - eta), exx[0], 0.5 * (1.0 + eta), exx[1]);
        const QuadStrain cyy = lin(0.5 * (1.0 - xi), eyy[0], 0.5 * (1.0 + xi), eyy[1]);
        QuadStrain cxy = dotForm(positions(sh.dxi), positions(sh.deta), 0.5);
        cxy.c0 = -0.5 * refDot(sh, true, false);
        auto cart = [&](int a, int b, double scale) {
            QuadStrain q = lin(iJ[0][a] * iJ[0][b], cxx, iJ[1][a] * iJ[1][b], cyy);
            return lin(scale, q, scale * (iJ[0][a] * iJ[1][b] + iJ[1][a] * iJ[0][b]), cxy);
        };
        auto& st = s.strain[gp];
        st[0] = cart(0, 0, 1.0);
        st[1] = cart(1, 1, 1.0);
        st[2] = cart(0, 1, 2.0);
        const Coef a1 = positions(dNdX[0]), a2 = positions(dNdX[1]);
        const Coef d1 = slopes(dNdX[0]), d2 = slopes(dNdX[1]);
        st[3] = dotForm(a1, d1);
        st[4] = dotForm(a2, d2);
        st[5] = lin(1.0, dotForm(a1, d2), 1.0, dotForm(a2, d1));
        const QuadStrain gxi = lin(0.5 * (1.0 - eta), gx[0], 0.5 * (1.0 + eta), gx[1]);
        const QuadStrain geta = lin(0.5 * (1.0 - xi), gy[0], 0.5 * (1.0 + xi), gy[1]);
        st[6] = lin(iJ[0][0], gxi, iJ[1][0], geta);
        st[7] = lin(iJ[0][1], gxi, iJ[1][1], geta);
        QuadStrain ezz;
        for (int k = 0; k < 4; ++k) {
            ezz.C[(2 * k + 1) * 8 + 2 * k + 1] = 0.5 * sh.N[k];
            ezz.c0 -= 0.5 * sh.N[k];
        }
        st[8] = ezz;
        auto& D = s.D[gp];
        D.fill(0.0);
        const double m = det * h * c, b = det * h * h * h / 12.0 * c;
        const double plane[3][3] = {{1.0, nu, 0.0}, {nu, 1.0, 0.0}, {0.0, 0.0, 0.5 * (1.0 - nu)}};
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) {
                D[i * 9 + j] = m * plane[i][j];
                D[(i + 3) * 9 + j + 3] = b * plane[i][j];
            }
        D[6 * 9 + 6] = D[7 * 9 + 7] = det * kShear * G * h;
        D[8 * 9 + 8] = det * E * h;
    }
}

double shellEnergy(const ShellData& s, const NodeConfig* n, double* f, double* Kt) {
    // Energy 1/2 eps^T D eps per Gauss point with eps_s = C^s : P + c0, P_ab = p_a . p_b:
    // grad_a eps_s = 2 sum_b C^s_ab p_b; K = sum B^T D B + sum_s sigma_s 2 C^s (x) I3.
    std::array<std::array<double, 3>, 8> p;
    for (int k = 0; k < 4; ++k) {
        p[2 * k] = n[k].r;
        p[2 * k + 1] = n[k].d;
    }
    double P[64];
    for (int a = 0; a < 8; ++a)
        for (int b = a; b < 8; ++b)
            P[a * 8 + b] = P[b * 8 + a] = p[a][0] * p[b][0] + p[a][1] * p[b][1] + p[a][2] * p[b][2];
    if (f) std::fill(f, f + 24, 0.0);
    if (Kt) std::fill(Kt, Kt + 576, 0.0);
    double energy = 0.0;
    for (int gp = 0; gp < 4; ++gp) {
        const auto& st = s.strain[gp];
        const auto& D = s.D[gp];
        double eps[9], sig[9];
        for (int q = 0; q < 9; ++q) {
            double e = st[q].c0;
            for (int i = 0; i < 64; ++i) e += st[q].C[i] * P[i];
            eps[q] = e;
        }
        for (int q = 0; q < 9; ++q) {
            double v = 0.0;
            for (int r = 0; r < 9; ++r) v += D[q * 9 + r] * eps[r];
            sig[q] = v;
            energy += 0.5 * eps[q] * v;
        }
        if (!f) continue;
        double B[9][24];
        for (int q = 0; q < 9; ++q)
            for (int a = 0; a < 8; ++a)
                for (int i = 0; i < 3; ++i) {
                    double g = 0.0;
                    for (int b = 0; b < 8; ++b) g += st[q].C[a * 8 + b] * p[b][i];
                    B[q][3 * a + i] = 2.0 * g;
                }
        // Local ordering of B columns is [p_a, component]; map to node dofs (r_k -> 6k, d_k -> 6k+3).
        auto dof = [](int col) { return 6 * (col / 6) + ((col / 3) % 2) * 3 + col % 3; };
        for (int c = 0; c < 24; ++c) {
            double v = 0.0;
            for (int q = 0; q < 9; ++q) v += sig[q] * B[q][c];
            f[dof(c)] += v;
        }
        if (!Kt) continue;
        double DB[9][24];
        for (int q = 0; q < 9; ++q)
            for (int c = 0; c < 24; ++c) {
                double v = 0.0;
                for (int r = 0; r < 9; ++r) v += D[q * 9 + r] * B[r][c];
                DB[q][c] = v;
            }
        for (int c1 = 0; c1 < 24; ++c1)
            for (int c2 = 0; c2 < 24; ++c2) {
                double v = 0.0;
                for (int q = 0; q < 9; ++q) v += B[q][c1] * DB[q][c2];
                Kt[dof(c1) * 24 + dof(c2)] += v;
            }
        for (int a = 0; a < 8; ++a)
            for (int b = 0; b < 8; ++b) {
                double v = 0.0;
                for (int q = 0; q < 9; ++q) v += sig[q] * st[q].C[a * 8 + b];
                for (int i = 0; i < 3; ++i) Kt[dof(3 * a + i) * 24 + dof(3 * b + i)] += 2.0 * v;
            }
    }
    return energy;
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
