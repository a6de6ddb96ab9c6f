#pragma once

#include <array>
#include <vector>

#include "mantafsi/core/Real.hpp"
#include "mantafsi/geometry/SurfaceMesh.hpp"

/// Edge adjacency and sharp-trailing-edge detection on a panel mesh.
namespace mantafsi::panel {

/// Neighbour marker: the edge is on the symmetry plane y = 0; across it lies the panel's own
/// mirror image.
inline constexpr int kMirrorNeighbour = -2;
/// Neighbour marker: boundary edge (open mesh) or the collapsed side of a triangle.
inline constexpr int kNoNeighbour = -1;

/// Panels across each edge. Local edge e of panel i runs from node e to node (e + 1) % 4.
/// Nodes closer than `mergeTolerance` (m) count as one node, so meshes with duplicated nodes
/// along seams (e.g. a trailing edge split into upper and lower copies) are stitched.
struct EdgeAdjacency {
    std::vector<std::array<int, 4>> neighbour;  ///< Panel index, kNoNeighbour or kMirrorNeighbour.
    std::vector<int> mergedNode;                ///< Per node: id of its merged representative.
};

/// Builds the adjacency of `mesh`; an edge shared by more than two panels is treated as a
/// boundary (non-manifold meshes are not supported by the gradient stencil).
EdgeAdjacency buildEdgeAdjacency(const geometry::SurfaceMesh& mesh, Real mergeTolerance);

/// Default merge tolerance for `mesh`: 1e-9 × the diagonal of its bounding box, m.
Real defaultMergeTolerance(const geometry::SurfaceMesh& mesh);

/// Detects sharp trailing edges from the geometry alone:
/// an edge shared by two panels (after merging coincident nodes, which also pairs the boundary
/// edges of meshes whose upper and lower surfaces do not share trailing-edge nodes) is a
/// trailing edge when the wedge angle between the two surfaces is below `maxWedgeAngle` (rad),
/// i.e. n_a·n_b < −cos(maxWedgeAngle), the wedge opens upstream ((n_a + n_b)·d > 0 with d the
/// wake direction) and the edge is not nearly aligned with d (|t·d| < cos 45°), which excludes
/// pinched wing tips. Unpaired boundary edges and edges on the symmetry plane are ignored.
/// The panel whose normal has the larger z component is the upper one; nodeA → nodeB runs in
/// increasing y (in increasing x when the edge lies along x).
std::vector<geometry::TrailingEdgeSegment> detectTrailingEdge(const geometry::SurfaceMesh& mesh,
                                                              Real maxWedgeAngle,
                                                              const Vec3& wakeDirection);

}  // namespace mantafsi::panel
