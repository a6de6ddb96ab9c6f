#include "mantafsi/interface/SpreadPoints.hpp"

#include <algorithm>
#include <numeric>

namespace mantafsi::coupling {

std::vector<std::size_t> spreadSubset(std::span<const Vec3> points,
                                      std::size_t count,
                                      const Vec3& start) {
    std::vector<std::size_t> out;
    if (count >= points.size()) {
        out.resize(points.size());
        std::iota(out.begin(), out.end(), std::size_t{0});
        return out;
    }
    if (count == 0) return out;
    // gap[i]: squared distance from point i to the nearest point taken (to `start` at first).
    std::vector<double> gap(points.size());
    for (std::size_t i = 0; i < points.size(); ++i)
        gap[i] = norm2(points[i] - start);
    std::size_t next =
        static_cast<std::size_t>(std::min_element(gap.begin(), gap.end()) - gap.begin());
    std::vector<char> taken(points.size(), 0);
    while (out.size() < count) {
        out.push_back(next);
        taken[next] = 1;
        // One pass: each untaken point's gap takes in the point just taken, and the farthest
        // of them is the next.
        const Vec3 newest = points[next];
        double farthest = -1.0;
        for (std::size_t i = 0; i < points.size(); ++i) {
            if (taken[i]) continue;
            gap[i] = std::min(gap[i], norm2(points[i] - newest));
            if (gap[i] > farthest) {
                farthest = gap[i];
                next = i;
            }
        }
    }
    std::sort(out.begin(), out.end());
    return out;
}

}  // namespace mantafsi::coupling
