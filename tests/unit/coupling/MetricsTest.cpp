#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mantafsi/coupling/Metrics.hpp"

using mantafsi::coupling::RunReference;
using mantafsi::coupling::StepRecord;
using mantafsi::coupling::summarize;

namespace {
// Steps of 0.025 s at 0.5 Hz (80 a cycle) with a constant thrust of 100 N and 50 W of input
// power; the last `blowUp` steps carry the forces of a diverging coupling.
std::vector<StepRecord> steps(int count, int blowUp) {
    std::vector<StepRecord> s;
    for (int n = 1; n <= count; ++n) {
        StepRecord r;
        r.step = n;
        r.time = n * 0.025;
        const bool diverging = n > count - blowUp;
        r.force = {diverging ? -1e6 : -100.0, 0.0, 0.0};
        r.inputPower = diverging ? -1e7 : 50.0;
        s.push_back(r);
    }
    return s;
}

RunReference reference() {
    RunReference ref;
    ref.speed = 1.0;
    ref.density = 1000.0;
    ref.span = 2.0;
    ref.meanChord = 0.5;
    ref.frequency = 0.5;
    return ref;
}
}  // namespace

TEST(RunSummary, CompleteRunAveragesItsLastCycleAndAllCycles) {
    const auto sum = summarize(steps(160, 0), reference(), false);
    ASSERT_TRUE(sum.lastCycle && sum.allCycles);
    EXPECT_NEAR(sum.lastCycle->t0, 2.0, 1e-12);
    EXPECT_NEAR(sum.lastCycle->t1, 4.0, 1e-12);
    EXPECT_EQ(sum.allCycles->cycles, 2);
    EXPECT_NEAR(sum.allCycles->t0, 0.0, 1e-12);
    // C_T = 2 T / (rho U^2 c S) = 200 / 1000.
    EXPECT_NEAR(sum.lastCycle->thrustCoefficient, 0.2, 1e-12);
    EXPECT_NEAR(sum.lastCycle->efficiency.value_or(0.0), 2.0, 1e-12);
}

TEST(RunSummary, RunStoppedMidCycleReportsTheCyclesItFinishedNotItsDivergingSteps) {
    // Failed in its 108th step (t = 2.7 s), the last four steps diverging: one whole cycle, [0, 2].
    const auto sum = summarize(steps(108, 4), reference(), false);
    ASSERT_TRUE(sum.lastCycle && sum.allCycles);
    EXPECT_EQ(sum.lastCycle->cycles, 1);
    EXPECT_NEAR(sum.lastCycle->t0, 0.0, 1e-12);
    EXPECT_NEAR(sum.lastCycle->t1, 2.0, 1e-12);
    EXPECT_NEAR(sum.lastCycle->thrustCoefficient, 0.2, 1e-12);
    EXPECT_NEAR(sum.allCycles->thrustCoefficient, 0.2, 1e-12);
    EXPECT_NEAR(sum.endTime, 2.7, 1e-12);
}

TEST(RunSummary, RunShorterThanACycleHasNoCycleAverages) {
    const auto sum = summarize(steps(39, 0), reference(), false);
    EXPECT_FALSE(sum.lastCycle.has_value());
    EXPECT_FALSE(sum.allCycles.has_value());
}

TEST(RunSummary, ListsEveryStepAcceptedWithAWarning) {
    auto s = steps(80, 0);
    for (const std::size_t k : {std::size_t{6}, std::size_t{41}}) {
        s[k].fsiConverged = false;
        s[k].fsiWarning = "coupling did not converge in step " + std::to_string(s[k].step);
    }
    const auto sum = summarize(s, reference(), false);
    EXPECT_EQ(sum.fsiUnconvergedSteps, 2);
    ASSERT_EQ(sum.fsiWarnings.size(), 2u);
    EXPECT_EQ(sum.fsiWarnings[0].step, 7);
    EXPECT_NEAR(sum.fsiWarnings[0].time, 0.175, 1e-12);
    EXPECT_EQ(sum.fsiWarnings[0].message, "coupling did not converge in step 7");
    EXPECT_EQ(sum.fsiWarnings[1].step, 42);
}

TEST(RunSummary, ReportsTheLowestPressureAndTheThrustOfPanelsBelowTheVapourPressure) {
    // Second cycle: steps 81–120 each have two panels below the vapour pressure carrying 30 N of
    // the 100 N thrust, the rest none; the lowest pressure is −2e6 Pa in step 95.
    auto s = steps(160, 0);
    for (auto& r : s) r.minimumPressure = -1e3;
    for (std::size_t k = 80; k < 120; ++k) {
        s[k].panelsBelowVapour = 2;
        s[k].forceBelowVapour = {-30.0, 0.0, 5.0};
        s[k].minimumPressure = -1.5e5;
    }
    s[94].minimumPressure = -2e6;
    const auto sum = summarize(s, reference(), false);
    EXPECT_EQ(sum.stepsBelowVapour, 40);
    EXPECT_EQ(sum.lowestPressure, -2e6);
    EXPECT_EQ(sum.lowestPressureStep, 95);
    EXPECT_NEAR(sum.lowestPressureTime, 2.375, 1e-12);
    ASSERT_TRUE(sum.lastCycle.has_value());
    // Trapezoids over [2, 4]: the 40 loaded samples from t = 2.025 to 3.0 and the ramps at either
    // end (from 0 at t = 2.0, to 0 at t = 3.025) make 40 intervals of the full load.
    EXPECT_NEAR(sum.lastCycle->meanForceBelowVapour.x, -30.0 * 40.0 / 80.0, 1e-9);
    EXPECT_NEAR(sum.lastCycle->meanForceBelowVapour.z, 5.0 * 40.0 / 80.0, 1e-9);
    EXPECT_NEAR(sum.lastCycle->meanForceBelowVapour.x / sum.lastCycle->meanForce.x, 0.15, 1e-9);
}

TEST(Periodicity, ComparesTheLastTwoWholeCyclesThrustAndPower) {
    // Thrust 100 N in the first two cycles (80 steps each), 110 N in the third; 50 W throughout.
    auto s = steps(240, 0);
    for (std::size_t k = 160; k < s.size(); ++k) s[k].force.x = -110.0;
    EXPECT_FALSE(mantafsi::coupling::periodicity(s, reference(), 1).has_value()) << "needs two cycles";
    EXPECT_FALSE(mantafsi::coupling::periodicity(steps(120, 0), reference(), 2).has_value()) << "cycle 2 unfinished";
    const auto two = mantafsi::coupling::periodicity(s, reference(), 2);
    ASSERT_TRUE(two.has_value());
    EXPECT_NEAR(two->thrustChange, 0.0, 1e-12);
    EXPECT_NEAR(two->powerChange, 0.0, 1e-12);
    EXPECT_TRUE(two->reached(1e-6));
    const auto three = mantafsi::coupling::periodicity(s, reference(), 3);
    ASSERT_TRUE(three.has_value());
    // The third cycle's trapezoid starts from the second's last sample (100 N): its mean thrust
    // is 110 − 5 / 80 N, against the second's 100 N.
    const double third = 110.0 - 5.0 / 80.0;
    EXPECT_NEAR(three->thrustChange, (third - 100.0) / third, 1e-12);
    EXPECT_NEAR(three->powerChange, 0.0, 1e-12);
    EXPECT_FALSE(three->reached(0.05));
    EXPECT_TRUE(three->reached(0.1));
}

TEST(RunSummary, AStaticBodyHasNoEfficiency) {
    auto ref = reference();
    ref.driven = false;
    const auto sum = summarize(steps(160, 0), ref, false);
    ASSERT_TRUE(sum.lastCycle && sum.allCycles);
    EXPECT_NEAR(sum.lastCycle->thrustCoefficient, 0.2, 1e-12) << "its forces are still averaged";
    EXPECT_FALSE(sum.lastCycle->efficiency.has_value());
    EXPECT_FALSE(sum.allCycles->efficiency.has_value());
}

namespace {
// Two cycles of steady thrust T (N) taking in power P (W), with the reference above (U = 1 m/s,
// ½ρU³c̄S = 500 W).
std::vector<StepRecord> steadyCycles(double thrust, double power) {
    std::vector<StepRecord> s = steps(160, 0);
    for (auto& r : s) {
        r.force = {-thrust, 0.0, 0.0};
        r.inputPower = power;
    }
    return s;
}

bool violates(double thrust, double power, bool driven = true) {
    RunReference ref = reference();
    ref.driven = driven;
    const auto cycle = mantafsi::coupling::wholeCycle(steadyCycles(thrust, power), ref, 2);
    EXPECT_TRUE(cycle.has_value());
    return mantafsi::coupling::energyBalanceViolation(*cycle, ref).has_value();
}
}  // namespace

TEST(EnergyBalance, ACycleCannotThrustWithMoreUsefulPowerThanItTakesIn) {
    EXPECT_FALSE(violates(100.0, 150.0));   // η 0.67
    EXPECT_FALSE(violates(100.0, 100.0));   // η 1: all the input power is useful
    EXPECT_FALSE(violates(100.0, 97.0));    // η 1.03, within the discretisation margin
    EXPECT_TRUE(violates(100.0, 50.0));     // η 2
    EXPECT_TRUE(violates(100.0, -20.0));    // thrust while the water drives the fins
    EXPECT_TRUE(violates(100.0, 0.0));      // thrust for nothing
    EXPECT_FALSE(violates(-100.0, 50.0));   // drag: η < 0 is a plain result
    EXPECT_FALSE(violates(-100.0, -50.0));  // drag while the water drives the fins (harvesting)
    EXPECT_FALSE(violates(1e-3, 0.0));      // round-off thrust of a settling run: 1e-3 W of 500 W
    EXPECT_FALSE(violates(100.0, 0.0, false));  // an undriven body has no energy budget to check
}

TEST(EnergyBalance, WholeCycleAveragesOneCycleFromTheStart) {
    const auto s = steadyCycles(100.0, 150.0);
    const auto second = mantafsi::coupling::wholeCycle(s, reference(), 2);
    ASSERT_TRUE(second.has_value());
    EXPECT_NEAR(second->t0, 2.0, 1e-12);
    EXPECT_NEAR(second->t1, 4.0, 1e-12);
    EXPECT_NEAR(second->meanInputPower, 150.0, 1e-9);
    EXPECT_FALSE(mantafsi::coupling::wholeCycle(s, reference(), 3).has_value());
}

// numerics.untilSteady's measure against the exact means of a force that settles exponentially,
// F(t) = F∞ (1 − e^(−t/τ)): over window k of length T, F̄_k = F∞ [1 − (τ/T) e^(−(k−1)T/τ) (1 − e^(−T/τ))].
// Sampled every 1 ms, the trapezoid rule leaves a relative error of order (dt/τ)² in the means.
TEST(Steadiness, WindowMeansAndChangesOfAnExponentialApproachMatchTheirExactValues) {
    const double fInf = 700.0, tau = 1.0, window = 0.5, dt = 1e-3;
    std::vector<StepRecord> s;
    for (int n = 1; n * dt <= 6.0 + 1e-12; ++n) {
        StepRecord r;
        r.step = n;
        r.time = n * dt;
        r.force = {0.0, 0.0, fInf * (1.0 - std::exp(-r.time / tau))};
        s.push_back(r);
    }
    // The first sample is at dt, so the first window starts there; give it t = 0 as well.
    StepRecord first;
    first.time = 0.0;
    s.insert(s.begin(), first);
    const auto exact = [&](int k) { return fInf * (1.0 - tau / window * std::exp(-(k - 1) * window / tau) * (1.0 - std::exp(-window / tau))); };
    EXPECT_FALSE(mantafsi::coupling::steadiness(std::vector<StepRecord>(s.begin(), s.begin() + 800), reference(), window).has_value())
        << "one whole window is not a comparison";
    const auto st = mantafsi::coupling::steadiness(s, reference(), window);
    ASSERT_TRUE(st.has_value());
    EXPECT_EQ(st->chords, 12);
    ASSERT_EQ(st->changes.size(), 11u);
    EXPECT_NEAR(st->meanForce.z, exact(12), 1e-6 * fInf);
    int firstPass = 0;
    for (int k = 2; k <= 12; ++k) {
        const double change = std::abs(exact(k) - exact(k - 1)) / exact(k);
        EXPECT_NEAR(st->changes[static_cast<std::size_t>(k - 2)], change, 1e-5 * change) << "window " << k;
        if (firstPass == 0 && change <= 0.006) firstPass = k;
    }
    // The changes fall by about e^(−T/τ) a window: 0.6 % is first met at window 10 (0.0095,
    // 0.0057, 0.0035, 0.0021 from window 9 on).
    EXPECT_EQ(firstPass, 10);
    EXPECT_TRUE(st->reached(0.006, 3)) << "windows 10, 11 and 12 pass";
    EXPECT_FALSE(st->reached(0.006, 4)) << "window 9 does not";
    EXPECT_FALSE(st->reached(0.001, 1));
}
