// The AD tangents of every kernel equal finite differences of the AD forces under the same
// manifold update the Newton solver uses (positions/slopes shifted, rotations R <- R exp(dx)).
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include "Kernels.hpp"

namespace mantafsi::structure::detail {
namespace {

ad::Q4<double> randomQuat(std::mt19937& rng) {
    std::normal_distribution<double> n(0.0, 1.0);
    ad::Q4<double> q{n(rng), n(rng), n(rng), n(rng)};
    const double s = std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
    return {q.w / s, q.x / s, q.y / s, q.z / s};
}

ad::Q4<double> expQ(double x, double y, double z) {
    const double th = std::sqrt(x * x + y * y + z * z);
    if (th == 0.0) return {1.0, 0.0, 0.0, 0.0};
    const double s = std::sin(0.5 * th) / th;
    return {std::cos(0.5 * th), s * x, s * y, s * z};
}

void perturb(std::vector<NodeConfig>& cfg, int i, double eps) {
    NodeConfig& c = cfg[i / 6];
    const int j = i % 6;
    if (j < 3) {
        c.r[j] += eps;
    } else if (c.frame) {
        double v[3] = {0.0, 0.0, 0.0};
        v[j - 3] = eps;
        c.q = ad::mul(c.q, expQ(v[0], v[1], v[2]));
    } else {
        c.d[j - 3] += eps;
    }
}

// Max |K_ad - K_fd| relative to max(max |K_ad|, 1), central differences of the force.
double tangentError(std::vector<NodeConfig> cfg,
                    const std::function<void(const NodeConfig*, double*, double*)>& eval) {
    const int N = 6 * static_cast<int>(cfg.size());
    std::vector<double> f(N), K(N * N), fp(N), fm(N), dummy(N * N);
    eval(cfg.data(), f.data(), K.data());
    const double h = 1e-6;
    double err = 0.0, kmax = 0.0;
    for (int j = 0; j < N; ++j) {
        auto cp = cfg, cm = cfg;
        perturb(cp, j, h);
        perturb(cm, j, -h);
        eval(cp.data(), fp.data(), dummy.data());
        eval(cm.data(), fm.data(), dummy.data());
        for (int i = 0; i < N; ++i) {
            err = std::max(err, std::abs((fp[i] - fm[i]) / (2.0 * h) - K[i * N + j]));
            kmax = std::max(kmax, std::abs(K[i * N + j]));
        }
    }
    return err / std::max(kmax, 1.0);  // linear constraints have K = 0: absolute error then
}

// Central differences with h = 1e-6 on O(1) data: truncation ~h^2, round-off ~1e-16/h.
constexpr double kFdTol = 1e-6;

TEST(StructureKernels, CableTangentMatchesFiniteDifferences) {
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(-0.2, 0.2);
    std::vector<NodeConfig> cfg(2);
    for (int k = 0; k < 2; ++k) {
        cfg[k].frame = false;
        cfg[k].r = {k * 0.5 + u(rng), u(rng), u(rng)};
        cfg[k].d = {1.0 + u(rng), u(rng), u(rng)};
    }
    const CableData c{0.5, 3.0, 0.7};
    EXPECT_LT(tangentError(cfg, [&](const NodeConfig* n, double* f, double* K) { cableEnergy(c, n, f, K); }),
              kFdTol);
}

TEST(StructureKernels, BeamTangentMatchesFiniteDifferences) {
    std::mt19937 rng(2);
    std::uniform_real_distribution<double> u(-0.1, 0.1);
    std::vector<NodeConfig> cfg(2);
    for (int k = 0; k < 2; ++k) {
        cfg[k].frame = true;
        cfg[k].r = {k * 0.5 + u(rng), u(rng), u(rng)};
        cfg[k].q = expQ(u(rng), u(rng), u(rng));
    }
    BeamData b;
    b.l0 = 0.48;
    b.EA = 5.0;
    b.GJ = 0.8;
    b.EIy = 1.3;
    b.EIz = 0.6;
    b.q01 = expQ(0.1, -0.2, 0.05);
    b.q02 = expQ(0.05, 0.1, -0.1);
    EXPECT_LT(tangentError(cfg, [&](const NodeConfig* n, double* f, double* K) { beamEnergy(b, n, f, K); }),
              kFdTol);
    // The 9-coordinate jet gives the same energy, force (also without the tangent) and tangent as
    // nested AD in all 12 coordinates, here and at larger rotations.
    for (double scale : {1.0, 8.0}) {
        std::vector<NodeConfig> c = cfg;
        for (auto& node : c) node.q = ad::mul(node.q, expQ(scale * u(rng), scale * u(rng), scale * u(rng)));
        std::vector<double> f1(12), K1(144), f2(12), K2(144), f3(12);
        const double e1 = beamEnergy(b, c.data(), f1.data(), K1.data());
        const double e2 = beamEnergyAD(b, c.data(), f2.data(), K2.data());
        const double e3 = beamEnergy(b, c.data(), f3.data(), nullptr);
        EXPECT_NEAR(e1, e2, 1e-13 * std::abs(e2));
        EXPECT_NEAR(e3, e2, 1e-13 * std::abs(e2));
        double fmax = 0.0, kmax = 0.0, df = 0.0, dk = 0.0;
        for (int i = 0; i < 12; ++i) {
            fmax = std::max(fmax, std::abs(f2[i]));
            df = std::max({df, std::abs(f1[i] - f2[i]), std::abs(f3[i] - f2[i])});
        }
        for (int i = 0; i < 144; ++i) {
            kmax = std::max(kmax, std::abs(K2[i]));
            dk = std::max(dk, std::abs(K1[i] - K2[i]));
        }
        EXPECT_LT(df / fmax, 1e-12) << "rotation scale " << scale;
        EXPECT_LT(dk / kmax, 1e-12) << "rotation scale " << scale;
    }
}

TEST(StructureKernels, ShellTangentMatchesFiniteDifferences) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-0.05, 0.05);
    ShellData s;
    s.X = {{{0.0, 0.0}, {0.4, 0.0}, {0.45, 0.3}, {0.0, 0.3}}};
    s.e1 = {1.0, 0.0, 0.0};
    s.e2 = {0.0, 1.0, 0.0};
    s.E = 10.0;
    s.nu = 0.3;
    s.h = 0.05;
    std::vector<NodeConfig> cfg(4);
    for (int k = 0; k < 4; ++k) {
        cfg[k].frame = false;
        cfg[k].r = {s.X[k][0] + u(rng), s.X[k][1] + u(rng), u(rng)};
        cfg[k].d = {u(rng), u(rng), 1.0 + u(rng)};
    }
    prepareShell(s);
    EXPECT_LT(tangentError(cfg, [&](const NodeConfig* n, double* f, double* K) { shellEnergy(s, n, f, K); }),
              kFdTol);
    // The fast quadratic-strain evaluation equals the directly written, AD-differentiated energy.
    std::vector<double> f1(24), K1(576), f2(24), K2(576);
    const double e1 = shellEnergy(s, cfg.data(), f1.data(), K1.data());
    const double e2 = shellEnergyAD(s, cfg.data(), f2.data(), K2.data());
    EXPECT_NEAR(e1, e2, 1e-12 * std::abs(e2));
    double fmax = 0.0, kmax = 0.0, df = 0.0, dk = 0.0;
    for (int i = 0; i < 24; ++i) {
        fmax = std::max(fmax, std::abs(f2[i]));
        df = std::max(df, std::abs(f1[i] - f2[i]));
    }
    for (int i = 0; i < 576; ++i) {
        kmax = std::max(kmax, std::abs(K2[i]));
        dk = std::max(dk, std::abs(K1[i] - K2[i]));
    }
    EXPECT_LT(df / fmax, 1e-12);  // same arithmetic up to round-off
    EXPECT_LT(dk / kmax, 1e-12);
}

TEST(StructureKernels, ConstraintTangentsMatchFiniteDifferences) {
    std::mt19937 rng(4);
    std::uniform_real_distribution<double> u(-0.3, 0.3);
    const std::vector<ConstraintType> types{ConstraintType::Spherical, ConstraintType::Revolute,
                                            ConstraintType::Weld, ConstraintType::Motor,
                                            ConstraintType::Prismatic, ConstraintType::Clamp};
    for (ConstraintType t : types) {
        ConstraintData c;
        c.type = t;
        c.sa = {0.3, -0.1, 0.2};
        c.sb = {-0.2, 0.1, 0.05};
        c.axisA = {0.0, 0.6, 0.8};
        c.u = {1.0, 0.0, 0.0};
        c.w = {0.0, 0.8, -0.6};
        c.q0 = randomQuat(rng);
        c.r0 = {0.1, 0.2, 0.3};
        c.phi = [](double tt) { return 0.3 * tt; };
        std::vector<NodeConfig> cfg(2);
        for (int k = 0; k < 2; ++k) {
            cfg[k].r = {u(rng), u(rng), u(rng)};
            cfg[k].q = randomQuat(rng);
        }
        const double lam[6] = {0.7, -1.1, 0.4, 2.0, -0.5, 0.9};
        // The tangent of G^T lambda is checked against differences of G^T lambda.
        auto eval = [&](const NodeConfig* n, double* f, double* K) {
            double g[6], G[72];
            const int m = constraintEval(c, n, 0.7, lam, g, G, K);
            for (int i = 0; i < 12; ++i) {
                f[i] = 0.0;
                for (int k = 0; k < m; ++k) f[i] += G[k * 12 + i] * lam[k];
            }
        };
        EXPECT_LT(tangentError(cfg, eval), kFdTol) << "constraint type " << static_cast<int>(t);
    }
    // Links of an ANCF node b to a frame node a, and the ANCF clamp.
    for (ConstraintType t : {ConstraintType::PointLink, ConstraintType::SlopeLink, ConstraintType::Clamp}) {
        ConstraintData c;
        c.type = t;
        c.bFrame = false;
        c.sa = {0.3, -0.1, 0.2};
        c.u = {1.0, 0.0, 0.0};
        c.w = {0.0, 0.8, -0.6};
        c.r0 = {0.1, 0.2, 0.3};
        std::vector<NodeConfig> cfg(2);
        cfg[0].r = {u(rng), u(rng), u(rng)};
        cfg[0].q = randomQuat(rng);
        cfg[1].frame = false;
        cfg[1].r = {u(rng), u(rng), u(rng)};
        cfg[1].d = {u(rng), 1.0 + u(rng), u(rng)};
        const double lam[6] = {0.7, -1.1, 0.4, 2.0, -0.5, 0.9};
        auto eval = [&](const NodeConfig* n, double* f, double* K) {
            double g[6], G[72];
            const int m = constraintEval(c, n, 0.0, lam, g, G, K);
            for (int i = 0; i < 12; ++i) {
                f[i] = 0.0;
                for (int k = 0; k < m; ++k) f[i] += G[k * 12 + i] * lam[k];
            }
        };
        EXPECT_LT(tangentError(cfg, eval), kFdTol) << "ANCF constraint type " << static_cast<int>(t);
    }
}

}  // namespace
}  // namespace mantafsi::structure::detail
