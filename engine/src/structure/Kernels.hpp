#pragma once
// Element and constraint kernels of the structure module (private). Each kernel is an energy
// (elements) or a constraint vector (joints) written once as a template on the scalar and
// differentiated by nested forward-mode AD (AutoDiff.hpp):
//  * local coordinates are perturbations x of the current configuration: positions and ANCF
//    slopes are shifted by x, frame-node rotations are right-multiplied by exp(x) (body frame);
//  * the force is f_i = dPhi/dx_i and the tangent K_ij = d f_i / d x'_j with the configuration
//    taken as R exp(x') exp(x), i.e. the exact Newton tangent for the update R <- R exp(dx).

#include <array>
#include <functional>

#include "AutoDiff.hpp"

namespace mantafsi::structure::detail {

/// Current configuration of one node as seen by a kernel.
struct NodeConfig {
    bool frame = true;                  ///< Frame node (position + rotation) or ANCF node.
    std::array<double, 3> r{};          ///< Position, m.
    ad::Q4<double> q{1.0, 0.0, 0.0, 0.0};  ///< Orientation (frame nodes).
    std::array<double, 3> d{};          ///< Slope (ANCF nodes).
};

/// A node with the perturbations applied, in scalar type T.
template <class T>
struct LocalNode {
    ad::V3<T> r;
    ad::Q4<T> q;
    ad::V3<T> d;
};

template <class T>
ad::Q4<T> liftQ(const ad::Q4<double>& q) { return {T(q.w), T(q.x), T(q.y), T(q.z)}; }

/// Builds perturbed local nodes; xo / xi may be null (no perturbation).
template <class T, int K>
std::array<LocalNode<T>, K> makeLocal(const NodeConfig* cfg, const T* xo, const T* xi) {
    std::array<LocalNode<T>, K> out;
    for (int k = 0; k < K; ++k) {
        const int b = 6 * k;
        LocalNode<T>& n = out[k];
        n.r = ad::lift<T>(cfg[k].r);
        if (cfg[k].frame) {
            n.q = liftQ<T>(cfg[k].q);
            n.d = ad::V3<T>{T(0.0), T(0.0), T(0.0)};
        } else {
            n.q = ad::Q4<T>{T(1.0), T(0.0), T(0.0), T(0.0)};
            n.d = ad::lift<T>(cfg[k].d);
        }
        for (const T* x : {xo, xi}) {
            if (!x) continue;
            n.r = n.r + ad::V3<T>{x[b], x[b + 1], x[b + 2]};
            if (cfg[k].frame) {
                // First-order exp(x) = (1, x/2): enough for the value, gradient and mixed second
                // derivative at x = 0, which are all the kernels need.
                n.q = ad::mul(n.q, ad::Q4<T>{T(1.0), x[b + 3] * 0.5, x[b + 4] * 0.5, x[b + 5] * 0.5});
            } else {
                n.d = n.d + ad::V3<T>{x[b + 3], x[b + 4], x[b + 5]};
            }
        }
    }
    return out;
}

/// Energy, force f (N = 6K, may be null) and tangent Kt (row-major N x N, may be null).
template <int K, class Fn>
double evalEnergy(const NodeConfig* cfg, Fn&& fn, double* f, double* Kt) {
    constexpr int N = 6 * K;
    if (!f) {
        const auto loc = makeLocal<double, K>(cfg, nullptr, nullptr);
        return fn(loc.data());
    }
    using D1 = ad::Dual<double, N>;
    if (!Kt) {
        // The force alone needs one level of duals: N + 1 values per operation instead of
        // (N + 1)^2 for the nested tangent, which is what a Newton iteration with a reused
        // tangent asks for.
        std::array<D1, N> x{};
        for (int i = 0; i < N; ++i) x[i].d[i] = 1.0;
        const auto loc = makeLocal<D1, K>(cfg, nullptr, x.data());
        const D1 e = fn(loc.data());
        for (int i = 0; i < N; ++i) f[i] = e.d[i];
        return e.v;
    }
    using D2 = ad::Dual<D1, N>;
    std::array<D2, N> xo{};
    std::array<D2, N> xi{};
    for (int i = 0; i < N; ++i) {
        xo[i].d[i] = D1(1.0);
        xi[i].v.d[i] = 1.0;
    }
    const auto loc = makeLocal<D2, K>(cfg, xo.data(), xi.data());
    const D2 e = fn(loc.data());
    for (int i = 0; i < N; ++i) f[i] = e.v.d[i];
    if (Kt) {
        for (int i = 0; i < N; ++i)
            for (int j = 0; j < N; ++j) Kt[i * N + j] = e.d[j].d[i];
    }
    return e.v.v;
}

// ---- cable ----------------------------------------------------------------------------
struct CableData {
    double l = 0.0;   ///< Reference length, m.
    double EA = 0.0;  ///< N.
    double EI = 0.0;  ///< N m^2.
};
double cableEnergy(const CableData& c, const NodeConfig* n, double* f, double* Kt);
/// Consistent mass 4x4 (scalar shape-function block, row-major) of a cable of mass/length rhoA.
std::array<double, 16> cableMass(double l, double rhoA);

// ---- co-rotational beam ---------------------------------------------------------------
struct BeamData {
    double l0 = 0.0, EA = 0.0, GJ = 0.0, EIy = 0.0, EIz = 0.0;
    ad::Q4<double> q01, q02;  ///< Element frame at t = 0 in each node's body frame.
};
double beamEnergy(const BeamData& b, const NodeConfig* n, double* f, double* Kt);
/// The same energy, force and tangent from nested AD in all 12 coordinates (reference for tests).
double beamEnergyAD(const BeamData& b, const NodeConfig* n, double* f, double* Kt);

// ---- ANCF shell -----------------------------------------------------------------------
/// A strain that is a quadratic form of the 8 nodal vectors p = [r_0, d_0, ..., r_3, d_3]:
/// eps = sum_ab C_ab p_a . p_b + c0 (C symmetric).
struct QuadStrain {
    std::array<double, 64> C{};
    double c0 = 0.0;
};
struct ShellData {
    std::array<std::array<double, 2>, 4> X{};  ///< Reference in-plane coordinates of the nodes, m.
    std::array<double, 3> e1{}, e2{};          ///< Reference plane axes (inertial).
    double E = 0.0, nu = 0.3, h = 0.0;
    /// Per Gauss point: the 9 strains (3 membrane, 3 bending, 2 shear, 1 thickness) and the
    /// 9 x 9 material matrix times the quadrature weight; filled by prepareShell().
    std::array<std::array<QuadStrain, 9>, 4> strain{};
    std::array<std::array<double, 81>, 4> D{};
};
/// Precomputes the strain forms and material matrices of an element from X, E, nu, h.
void prepareShell(ShellData& s);
/// Fast evaluation from the precomputed quadratic strain forms (exact energy, force, tangent).
double shellEnergy(const ShellData& s, const NodeConfig* n, double* f, double* Kt);
/// The same energy written directly and differentiated by nested AD (reference for tests).
double shellEnergyAD(const ShellData& s, const NodeConfig* n, double* f, double* Kt);
/// Consistent mass 8x8 (shape blocks for [r_k, d_k] coordinates, row-major).
std::array<double, 64> shellMass(const ShellData& s, double rho);

// ---- constraints ----------------------------------------------------------------------
enum class ConstraintType { Clamp, Pin, Spherical, Revolute, Weld, Motor, Prismatic, PointLink, SlopeLink };

struct ConstraintData {
    ConstraintType type = ConstraintType::Clamp;
    bool bFrame = true;                      ///< Node b is a frame node (else ANCF).
    std::array<double, 3> r0{};              ///< Clamp/pin/prismatic reference position; ANCF slope in d0.
    std::array<double, 3> d0{};
    ad::Q4<double> q0{1.0, 0.0, 0.0, 0.0};   ///< Reference / relative orientation.
    std::array<double, 3> sa{}, sb{};        ///< Joint point in a's and b's body frames.
    std::array<double, 3> axisA{};           ///< Joint axis in a's body frame.
    std::array<double, 3> u{}, w{};          ///< Two unit vectors normal to the axis / slope (b or inertial).
    std::function<double(double)> phi;       ///< Motor angle law (rad) or clamp drive s(t) (m).
    std::array<double, 3> drive{};           ///< Driven clamp: r0 moves by phi(t) drive.
};
/// Constraint values g (rows), Jacobian G (rows x 12, row-major) and the tangent of
/// G^T lambda (12 x 12) for nodes n[0] (a, or ground) and n[1] (b). G, H may be null.
int constraintEval(const ConstraintData& c, const NodeConfig* n, double t, const double* lambda,
                   double* g, double* G, double* H);

}  // namespace mantafsi::structure::detail
