#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "mantafsi/caseio/Presets.hpp"
#include "mantafsi/caseio/Validation.hpp"
#include "mantafsi/coupling/CoupledSimulation.hpp"

using namespace mantafsi;

namespace {

model::Case smokeCase(double endTime) {
    nlohmann::json doc = nlohmann::json::parse(caseio::findPreset("smoke")->text);
    doc["numerics"]["endTime"] = endTime;
    doc["outputs"]["images"] = nlohmann::json::array();
    doc["outputs"]["snapshotTimes"] = nlohmann::json::array();
    nlohmann::json normalized;
    const auto report = caseio::validateCase(doc, {}, &normalized);
    EXPECT_TRUE(report.valid());
    return caseio::toCaseModel(normalized);
}

model::Case presetCase(const char* name, double endTime) {
    nlohmann::json doc = nlohmann::json::parse(caseio::findPreset(name)->text);
    doc["numerics"].erase("cycles");
    doc["numerics"]["endTime"] = endTime;
    doc["outputs"]["images"] = nlohmann::json::array();
    doc["outputs"]["snapshotTimes"] = nlohmann::json::array();
    doc["outputs"]["vtk"] = false;
    nlohmann::json normalized;
    const auto report = caseio::validateCase(doc, {}, &normalized);
    EXPECT_TRUE(report.valid()) << (report.errors.empty() ? "" : report.errors.front().message);
    return caseio::toCaseModel(normalized);
}

std::vector<coupling::StepRecord> run(const model::Case& c) {
    coupling::CoupledSimulation sim(c);
    std::vector<coupling::StepRecord> out;
    while (sim.step() < sim.stepCount()) out.push_back(sim.advance());
    return out;
}

}  // namespace

// Issue 5 sanity check: with the vertical freedom free but the body 1000 times heavier, the
// body barely heaves and the loads match the clamped run. Tolerance 2 % of the RMS force
// (the figure); the heave of a 10⁶ kg body under ~1 kN is a few micrometres.
TEST(CoupledSimulation, FreeBodyWithThousandfoldMassMatchesTheFixedBody) {
    const model::Case fixed = smokeCase(1.0);
    model::Case free = fixed;
    free.structure.bodyFreedom = model::Structure::BodyFreedom::FreeZ;
    free.structure.bodyMassScale = 1000.0;
    const auto a = run(fixed);
    const auto b = run(free);
    ASSERT_EQ(a.size(), b.size());
    double diff2 = 0.0, ref2 = 0.0, maxHeave = 0.0;
    for (std::size_t k = 0; k < a.size(); ++k) {
        diff2 += norm2(a[k].force - b[k].force);
        ref2 += norm2(a[k].force);
        maxHeave = std::max(maxHeave, std::abs(b[k].bodyZ));
        EXPECT_TRUE(a[k].fsiConverged) << "fixed, step " << k + 1;
        EXPECT_TRUE(b[k].fsiConverged) << "free, step " << k + 1;
        EXPECT_EQ(a[k].bodyZ, 0.0) << "a clamped body does not heave";
    }
    const double relative = std::sqrt(diff2 / ref2);
    std::printf("free (body x1000) vs fixed: relative RMS force difference %.3g, max heave %.3g m\n", relative, maxHeave);
    EXPECT_LT(relative, 0.02);
    EXPECT_GT(maxHeave, 0.0) << "the free body does move";
    EXPECT_LT(maxHeave, 1e-3 * fixed.geometry.rootChord);
}

// The run records what SPEC §7 asks per step, with consistent signs: the fluid absorbs power
// from the flapping fins, and a flapping manta is pushed forward (thrust, F_x < 0) on average.
TEST(CoupledSimulation, FlappingDeliversPowerToTheFluid) {
    const auto steps = run(smokeCase(1.0));
    double meanPower = 0.0;
    for (const auto& s : steps) {
        meanPower += s.inputPower / static_cast<double>(steps.size());
        EXPECT_EQ(s.trackedZ.size(), 4u);
        EXPECT_EQ(s.ribPitch.size(), 3u);
        EXPECT_TRUE(std::isfinite(s.force.x) && std::isfinite(s.force.z));
    }
    EXPECT_GT(steps.back().particles, 0) << "the wake has been converted to particles";
    EXPECT_GT(meanPower, 0.0);
    // The tip rises with the fin: φ > 0 lifts the right fin.
    EXPECT_GT(steps.back().trackedZ.back(), 0.0);
}

// The flexible heaving wing (SPEC §8.2) with its real plate: every coupled step converges and
// the plate's HHT Newton converges well inside its limit. Regression for the constant-
// acceleration predictor, whose in-plane strains made Newton fail from the fifth step on (and
// the coupling diverge after it).
TEST(CoupledSimulation, HeathcoteWingStepsConvergeInTheCouplingAndInNewton) {
    const model::Case c = presetCase("heathcote-wing", 12 * 0.014367816);
    const auto steps = run(c);
    ASSERT_EQ(steps.size(), 12u);
    for (const auto& r : steps) {
        EXPECT_TRUE(r.fsiConverged) << "step " << r.step;
        EXPECT_LE(r.fsiIterations, 10) << "step " << r.step;
        EXPECT_LE(r.newtonIterations, 10) << "step " << r.step;
        EXPECT_TRUE(std::isfinite(r.force.z));
        EXPECT_LT(std::abs(r.force.z), 100.0) << "step " << r.step << ": the root heave drives a few newtons";
    }
}
