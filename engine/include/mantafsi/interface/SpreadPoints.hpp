#pragma once
// A subset of points spread evenly over a set (structural interface points from a plate's nodes,
// when the case asks for fewer than it has).

#include <cstddef>
#include <span>
#include <vector>

#include "mantafsi/snapshot/Vec3.hpp"

namespace mantafsi::coupling {

/// Indices, ascending, of `count` of `points` spread over them by farthest-point sampling
/// (Gonzalez 1985): the first is the point nearest `start`, each next the one farthest from those
/// taken (ties to the lower index), so the set's extremes come early and the largest gap left
/// is at most twice the smallest possible. Every index when count >= points.size().
std::vector<std::size_t> spreadSubset(std::span<const Vec3> points,
                                      std::size_t count,
                                      const Vec3& start);

}  // namespace mantafsi::coupling
