#include <cmath>

#include <gtest/gtest.h>

#include "mantafsi/coupling/MotionLaws.hpp"

using mantafsi::coupling::MotionLaws;
using mantafsi::model::Motion;

namespace {
Motion flap(double Ks, Motion::Startup startup) {
    Motion m;
    m.kind = Motion::Kind::Flap;
    m.amplitude = 0.5;
    m.frequency = 0.5;
    m.waveform = Ks;
    m.startup = startup;
    return m;
}

// Central differences with h = 1e-5 s: truncation ~h² |φ'''| ≈ 1e-9, round-off ~1e-16/h² ≈ 1e-6 for φ''.
constexpr double kH = 1e-5;
constexpr double kRateTol = 1e-7;
constexpr double kAccelerationTol = 1e-4;
}  // namespace

TEST(MotionLaws, ReferenceStartupIsHalfAtTimeZeroAsWrittenInSpec6) {
    const MotionLaws laws(flap(0.0, Motion::Startup::Reference));
    const auto s = laws.flapping(0.0);
    EXPECT_DOUBLE_EQ(s.value, 0.0);
    // φ'(0) = ½ φ₀ ω for the sine.
    EXPECT_NEAR(s.rate, 0.5 * 0.5 * 2.0 * M_PI * 0.5, 1e-12);
}

TEST(MotionLaws, FromRestVariantStartsWithZeroRate) {
    const MotionLaws laws(flap(0.0, Motion::Startup::FromRest));
    EXPECT_DOUBLE_EQ(laws.flapping(0.0).value, 0.0);
    EXPECT_NEAR(laws.flapping(0.0).rate, 0.0, 1e-15);
    EXPECT_NEAR(laws.flapping(20.0).value, 0.5 * std::sin(2.0 * M_PI * 0.5 * 20.0), 1e-9) << "factor reaches 1";
}

TEST(MotionLaws, DerivativesMatchFiniteDifferencesForEveryWaveform) {
    for (double Ks : {-0.9, -0.5, 0.0, 0.5, 1.0, 2.0, 4.0}) {
        for (auto startup : {Motion::Startup::Reference, Motion::Startup::FromRest, Motion::Startup::None}) {
            const MotionLaws laws(flap(Ks, startup));
            for (double t : {0.13, 0.71, 1.37, 2.9}) {
                const auto s = laws.flapping(t);
                const double fd1 = (laws.flapping(t + kH).value - laws.flapping(t - kH).value) / (2 * kH);
                const double fd2 = (laws.flapping(t + kH).value - 2 * s.value + laws.flapping(t - kH).value) / (kH * kH);
                EXPECT_NEAR(s.rate, fd1, kRateTol) << "Ks " << Ks << " t " << t;
                EXPECT_NEAR(s.acceleration, fd2, kAccelerationTol) << "Ks " << Ks << " t " << t;
            }
        }
    }
}

TEST(MotionLaws, WaveformsKeepTheAmplitude) {
    for (double Ks : {-0.9, -0.5, 0.5, 2.0, 4.0}) {
        const MotionLaws laws(flap(Ks, Motion::Startup::None));
        EXPECT_NEAR(laws.flapping(0.5).value, 0.5, 1e-12) << "peak at a quarter period, Ks " << Ks;
        EXPECT_NEAR(laws.flapping(1.5).value, -0.5, 1e-12) << Ks;
    }
    // Square-like waveforms spend longer near the peak than the sine, triangle-like ones less.
    const double sine = MotionLaws(flap(0.0, Motion::Startup::None)).flapping(0.25).value;
    EXPECT_GT(MotionLaws(flap(2.0, Motion::Startup::None)).flapping(0.25).value, sine);
    EXPECT_LT(MotionLaws(flap(-0.9, Motion::Startup::None)).flapping(0.25).value, sine);
}

TEST(MotionLaws, HeaveIsACosineOfTheRootAmplitude) {
    Motion m;
    m.kind = Motion::Kind::Heave;
    m.frequency = 1.74;
    m.heaveAmplitude = 0.0175;
    m.startup = Motion::Startup::None;
    const MotionLaws laws(m);
    EXPECT_NEAR(laws.heave(0.0).value, 0.0175, 1e-15);
    const double w = 2 * M_PI * 1.74;
    EXPECT_NEAR(laws.heave(0.1).acceleration, -w * w * 0.0175 * std::cos(w * 0.1), 1e-12);
    EXPECT_DOUBLE_EQ(laws.flapping(0.1).value, 0.0) << "a heaving case does not flap";
}
