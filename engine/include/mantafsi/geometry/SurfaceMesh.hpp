#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "mantafsi/snapshot/Vec3.hpp"

namespace mantafsi::geometry {

/// A sharp trailing-edge segment where the Kutta condition applies: the edge (nodeA → nodeB)
/// is shared by an upper and a lower surface panel.
struct TrailingEdgeSegment {
    int upperPanel = -1;  ///< Panel on the upper (suction-side, +z) surface at the edge.
    int lowerPanel = -1;  ///< Panel on the lower surface at the edge.
    int nodeA = -1;       ///< First edge node (the segment runs nodeA → nodeB, increasing y).
    int nodeB = -1;       ///< Second edge node.
};

/// A closed surface of quadrilateral panels (a triangle repeats its last node: p[3] == p[2]).
///
/// Node order: the outward normal is (p2 − p0) × (p3 − p1) normalised, i.e. the nodes run
/// counter-clockwise seen from outside the body. When `symmetricAboutY0` is true, the mesh
/// describes the half y ≥ 0 only; the solver adds the mirror image y → −y.
struct SurfaceMesh {
    std::vector<Vec3> nodes;                      ///< Node positions, m, inertial frame.
    std::vector<std::array<int, 4>> panels;       ///< Node indices of each panel.
    std::vector<TrailingEdgeSegment> trailingEdge;///< Sharp trailing-edge segments (may be empty).
    std::vector<std::int8_t> panelPart;           ///< Per panel: 0 = rigid body part, 1 = flexible (fin/plate).
    bool symmetricAboutY0 = false;                ///< Mirror image about the plane y = 0.

    /// Number of panels.
    int panelCount() const { return static_cast<int>(panels.size()); }
};

}  // namespace mantafsi::geometry
