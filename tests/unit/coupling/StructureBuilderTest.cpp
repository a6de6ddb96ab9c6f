#include <cmath>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "mantafsi/caseio/Presets.hpp"
#include "mantafsi/caseio/Validation.hpp"
#include "mantafsi/coupling/MotionLaws.hpp"
#include "mantafsi/coupling/StructureBuilder.hpp"

using namespace mantafsi;

namespace {
model::Case loadPreset(const char* name) {
    nlohmann::json normalized;
    const auto report = caseio::validateCaseText(caseio::findPreset(name)->text, {}, &normalized);
    EXPECT_TRUE(report.valid());
    return caseio::toCaseModel(normalized);
}

Vec3 rotateX(const Vec3& p, const Vec3& about, double angle) {
    const Vec3 r = p - about;
    return about + Vec3{r.x, std::cos(angle) * r.y - std::sin(angle) * r.z, std::sin(angle) * r.y + std::cos(angle) * r.z};
}
}  // namespace

TEST(StructureBuilder, MantaSkeletonHasTheTableFinMassAndHalfTheBody) {
    const auto c = loadPreset("manta-baseline");
    auto built = coupling::buildStructure(c, [](double) { return 0.0; });
    // SPEC §8.1 table sum 10.107 kg for one fin, plus half of the 1000 kg body (half model).
    EXPECT_NEAR(built.system.totalMass(), 10.107 + 500.0, 1e-3 * 10.107);
    EXPECT_EQ(built.ribs.size(), 3u);
    EXPECT_TRUE(built.hasMotor);
}

TEST(StructureBuilder, StiffSkeletonFollowsTheMotorAsARigidRotation) {
    auto c = loadPreset("smoke");
    c.structure.stiffnessFactor = 100.0;
    c.structure.finMassScale = 1.0;  // the table masses (smoke makes its fins heavier)
    const coupling::MotionLaws laws(c.motion);
    auto built = coupling::buildStructure(c, [&](double t) { return laws.flapping(t).value; });
    const Vec3 hinge = c.structure.nodes[0].position;
    const Vec3 tip0 = built.system.motion(built.nodeOf.at(18)).position;
    const Vec3 rib0 = built.system.motion(built.nodeOf.at(27)).position;
    const double dt = c.numerics.timeStep;
    for (int n = 1; n <= 6; ++n) {
        const auto report = built.system.step(n * dt);
        ASSERT_TRUE(report.converged) << "step " << n << ": " << report.iterations << " iterations, residual "
                                      << report.residualNorm << ", increment " << report.incrementNorm;
        const double phi = laws.flapping(n * dt).value;
        const Vec3 tip = built.system.motion(built.nodeOf.at(18)).position;
        const Vec3 rib = built.system.motion(built.nodeOf.at(27)).position;
        // A 100 times stiffer skeleton deflects under its own inertia by less than 1 mm.
        EXPECT_LT(norm(tip - rotateX(tip0, hinge, phi)), 1e-3) << "step " << n << " phi " << phi;
        EXPECT_LT(norm(rib - rotateX(rib0, hinge, phi)), 1e-3) << "step " << n;
    }
}
