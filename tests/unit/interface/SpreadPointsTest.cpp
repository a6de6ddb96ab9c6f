#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

#include "mantafsi/interface/SpreadPoints.hpp"

namespace mantafsi::coupling {
namespace {

// The nodes of a 4 x 8-element plate (5 x 9 nodes, 0.1 m x 0.3 m), as the validation wing's.
std::vector<Vec3> plateNodes() {
    std::vector<Vec3> p;
    for (int j = 0; j <= 8; ++j)
        for (int i = 0; i <= 4; ++i)
            p.push_back({0.025 * i, 0.0375 * j, 0.0});
    return p;
}

double distanceToSet(const Vec3& x, const std::vector<Vec3>& set) {
    double best = INFINITY;
    for (const Vec3& s : set)
        best = std::min(best, norm(x - s));
    return best;
}

}  // namespace

TEST(SpreadSubset, AsManyAsThePointsOrMoreGivesEveryIndexInOrder) {
    const auto p = plateNodes();
    for (const std::size_t count : {p.size(), p.size() + 10}) {
        const auto k = spreadSubset(p, count, p.front());
        ASSERT_EQ(k.size(), p.size());
        for (std::size_t i = 0; i < k.size(); ++i)
            EXPECT_EQ(k[i], i);
    }
    EXPECT_TRUE(spreadSubset(p, 0, p.front()).empty());
}

// Farthest-point sampling's guarantee: no point of the set is farther from the chosen ones than
// the closest two chosen ones are from each other (so the cover is within twice the best).
TEST(SpreadSubset, CoversTheSetWithinTheSpacingOfWhatItTakes) {
    const auto p = plateNodes();
    for (const std::size_t count :
         {std::size_t{4}, std::size_t{9}, std::size_t{20}, std::size_t{30}}) {
        const auto k = spreadSubset(p, count, p.front());
        ASSERT_EQ(k.size(), count);
        EXPECT_TRUE(std::is_sorted(k.begin(), k.end()));
        EXPECT_EQ(std::set<std::size_t>(k.begin(), k.end()).size(), count) << "no index twice";
        EXPECT_EQ(k.front(), 0u) << "starts at the point nearest the start";
        std::vector<Vec3> chosen;
        for (std::size_t i : k)
            chosen.push_back(p[i]);
        double separation = INFINITY, cover = 0.0;
        for (std::size_t a = 0; a < chosen.size(); ++a)
            for (std::size_t b = a + 1; b < chosen.size(); ++b)
                separation = std::min(separation, norm(chosen[a] - chosen[b]));
        for (const Vec3& x : p)
            cover = std::max(cover, distanceToSet(x, chosen));
        EXPECT_LE(cover, separation + 1e-15) << count << " points";
    }
    // The second point is the far corner.
    const auto two = spreadSubset(p, 2, p.front());
    EXPECT_EQ(two.back(), p.size() - 1);
}

}  // namespace mantafsi::coupling
