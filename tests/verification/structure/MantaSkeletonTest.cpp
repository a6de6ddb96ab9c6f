// The SPEC 8.1 manta skeleton builds: fin mass equals the table sum, the motor drives the fins,
// and rib pitch is resisted (torsion + rigid rib-spar joints: no mechanism).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "mantafsi/structure/MantaSkeleton.hpp"

namespace mantafsi::structure {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(MantaSkeleton, BaselineFinMassMatchesTable) {
    MantaSkeletonParams p;
    MantaSkeleton m = buildMantaSkeleton(p);
    const double table = 2.0 * (6.442 + 1.137 + 0.152 + 2.187 + 0.135 + 0.054);
    const double fins = m.system.totalMass() - p.bodyMass;
    std::printf("manta: fin mass %.5f kg, table %.5f kg (rel err %.2e), %d nodes, %d dofs, %d constraint rows\n", fins,
                table, fins / table - 1.0, m.system.nodeCount(), m.system.dofCount(),
                m.system.constraintEquationCount());
    EXPECT_NEAR(fins / table, 1.0, 1e-3);  // issue 4: within 0.1 %
    EXPECT_EQ(m.fins.size(), 2u);
    EXPECT_EQ(m.fins[0].nodes.size(), 34u);
    EXPECT_NEAR(m.tableFinMass, table, 1e-12);
}

TEST(MantaSkeleton, RibPitchIsResistedUnderStaticTipLoad) {
    MantaSkeletonParams p;
    MantaSkeleton m = buildMantaSkeleton(p);
    // 20 N up at the trailing-edge node of every rib of both fins: pitches the ribs about the spar.
    for (const auto& fin : m.fins)
        for (int k : {27, 32, 34}) m.system.setNodalForce(fin.nodes[k - 1], {0.0, 0.0, 20.0});
    const SolveReport r = m.system.solveStatic({});
    const auto& right = m.fins[0].nodes;
    for (int rib = 0; rib < 3; ++rib) {
        const int root = std::array<int, 3>{2, 7, 12}[rib], te = std::array<int, 3>{27, 32, 34}[rib];
        const Vec3 a = m.system.motion(right[root - 1]).position, b = m.system.motion(right[te - 1]).position;
        const double pitch = std::atan2(b.z - a.z, b.x - a.x);
        std::printf("manta: rib at spar node %d pitch %.4f deg under 20 N trailing-edge loads\n", root, pitch * 180.0 / kPi);
        EXPECT_TRUE(std::isfinite(pitch));
        EXPECT_LT(std::abs(pitch), 0.5);  // finite, small: resisted, not a mechanism
    }
    std::printf("manta static: %d Newton iterations, constraint violation %.2e\n", r.iterations, r.constraintViolation);
    const auto f = m.system.naturalFrequencies(4);
    std::printf("manta: first natural frequencies %.3f %.3f %.3f %.3f Hz\n", f[0], f[1], f[2], f[3]);
    EXPECT_GT(f[0], 1e-3);  // no zero-frequency mechanism
}

TEST(MantaSkeleton, MotorDrivesTheFinsAndFreeBodyHeaves) {
    MantaSkeletonParams p;
    const double phi0 = 30.0 * kPi / 180.0, f = 0.5, C = 6.0 * f;
    p.phi = [=](double t) { return phi0 * std::sin(2.0 * kPi * f * t) / (1.0 + std::exp(-C * t)); };
    p.bodyFreeInZ = true;
    MantaSkeleton m = buildMantaSkeleton(p);
    m.system.setIntegrator({});
    const double dt = 0.01;
    for (int k = 1; k <= 50; ++k) m.system.step(k * dt);
    const double t = 50 * dt;
    std::printf("manta: motor angle %.6f rad (law %.6f), torque %.2f N m, body z %.3e m, tip z %.3f m\n",
                m.system.motorAngle(m.fins[0].motor), p.phi(t), m.system.motorTorque(m.fins[0].motor),
                m.system.motion(m.body).position.z, m.system.motion(m.tracked[3]).position.z);
    EXPECT_NEAR(m.system.motorAngle(m.fins[0].motor), p.phi(t), 1e-10);
    EXPECT_NEAR(m.system.motorAngle(m.fins[1].motor), -p.phi(t), 1e-10);
    EXPECT_GT(m.system.motion(m.tracked[3]).position.z, 0.0);
}

}  // namespace
}  // namespace mantafsi::structure
