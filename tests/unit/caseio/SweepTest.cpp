#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "mantafsi/caseio/Presets.hpp"
#include "mantafsi/caseio/Sweep.hpp"

using nlohmann::json;

namespace {
json smoke() { return json::parse(mantafsi::caseio::findPreset("smoke")->text); }
}  // namespace

TEST(Sweep, VaryExpandsTheProductFirstAxisSlowest) {
    const json sweep = {{"base", smoke()},
                        {"vary", {{"/structure/bodyFreedom", {"fixed", "free-z"}}, {"/structure/stiffnessFactor", {1, 2, 4}}}}};
    const auto e = mantafsi::caseio::expandSweep(sweep, 100);
    ASSERT_TRUE(e.errors.empty());
    ASSERT_EQ(e.cases.size(), 6u);
    EXPECT_EQ(e.cases[1].document["structure"]["bodyFreedom"], "fixed");
    EXPECT_EQ(e.cases[1].document["structure"]["stiffnessFactor"], 2);
    EXPECT_EQ(e.cases[3].document["structure"]["bodyFreedom"], "free-z");
    EXPECT_EQ(e.cases[3].document["structure"]["stiffnessFactor"], 1);
}

TEST(Sweep, CasesListSetsParametersTogetherAndAddsAbsentFields) {
    const json sweep = {{"base", smoke()},
                        {"cases", {{{"/structure/finMassScale", 2.0}, {"/structure/bodyMassScale", 0.5}},
                                   {{"/structure/finMassScale", 3.0}, {"/structure/bodyMassScale", 0.25}}}}};
    const auto e = mantafsi::caseio::expandSweep(sweep, 100);
    ASSERT_TRUE(e.errors.empty());
    ASSERT_EQ(e.cases.size(), 2u);
    EXPECT_EQ(e.cases[1].document["structure"]["bodyMassScale"], 0.25);
}

TEST(Sweep, PointersTheSchemaDoesNotKnowAreRejected) {
    for (const char* pointer : {"/structure/bogus", "/", "/structure/beams/x/width", "nope"}) {
        const json sweep = {{"base", smoke()}, {"vary", {{pointer, {1, 2}}}}};
        const auto e = mantafsi::caseio::expandSweep(sweep, 100);
        ASSERT_EQ(e.errors.size(), 1u) << pointer;
    }
    const json indexed = {{"base", smoke()}, {"vary", {{"/structure/beams/0/width", {0.01, 0.02}}}}};
    EXPECT_TRUE(mantafsi::caseio::expandSweep(indexed, 100).errors.empty());
}

TEST(Sweep, MoreCasesThanTheLimitAreRejected) {
    const json sweep = {{"base", smoke()}, {"vary", {{"/motion/waveform", {0, 1, 2}}, {"/structure/stiffnessFactor", {1, 2}}}}};
    EXPECT_EQ(mantafsi::caseio::expandSweep(sweep, 5).errors.size(), 1u);
}
