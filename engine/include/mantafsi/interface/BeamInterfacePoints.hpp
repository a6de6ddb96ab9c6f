#pragma once
// Structural interface points generated from 6-DOF beam nodes (SPEC §5): points offset along the
// section axes, so that nodal rotations (fin pitch) reach the fluid mesh through the mapping, and
// the reduction of point forces back to nodal forces and moments.

#include <span>
#include <vector>

#include "mantafsi/snapshot/Vec3.hpp"

namespace mantafsi::coupling {

/// Position and section axes of a 6-DOF beam node (reference or current configuration).
struct NodeFrame {
    Vec3 position;  ///< Node position, inertial frame, m.
    Vec3 sectionY;  ///< Unit section axis y (e.g. chordwise for a spar), inertial frame.
    Vec3 sectionZ;  ///< Unit section axis z (orthogonal to sectionY and the beam), inertial frame.
};

/// Where the interface points sit around a node and how many there are. Use both offsets: with
/// only one the points of a straight beam are coplanar, the mapping then drops the normal
/// polynomial axis, and rotations out of that plane are no longer reproduced exactly.
/// Mapping these points: give RbfMappingOptions::supportRadius of the order of the span (e.g.
/// 0.45 m for a 0.6 m spar). A section carries only 4 points, so interpolating across it leaves
/// an error ~ (section size / support radius)^2 that more points do not remove; spacing-based
/// radii are too small here (tests/verification/interface/BeamPointsConvergenceTest.cpp:
/// 1.0e-3 m at 0.12 m support vs 5.6e-5 m at 0.6 m, 50 mm tip deflection, 0.3 rad pitch).
struct BeamPointOptions {
    /// Requested number of interface points (SPEC §5 baseline 80). The generator selects
    /// floor(targetPointCount / pointsPerNode) nodes; fewer points result when the beams have
    /// fewer nodes than that.
    int targetPointCount = 80;
    /// Distance of the pair of points at +-offsetY along the section y axis, m (0: no pair).
    double offsetY = 0.0;
    /// Distance of the pair of points at +-offsetZ along the section z axis, m (0: no pair).
    double offsetZ = 0.0;
    /// Also place a point at the node itself.
    bool includeNode = false;
};

/// Interface points attached to selected beam nodes; each point moves rigidly with its node.
struct BeamInterfacePoints {
    std::vector<Vec3> points;       ///< Reference positions, inertial frame, m.
    std::vector<int> node;          ///< Per point: index of its node in the node list.
    std::vector<double> localY;     ///< Per point: offset along the node's section y, m.
    std::vector<double> localZ;     ///< Per point: offset along the node's section z, m.
    std::vector<int> selectedNodes; ///< Indices of the nodes carrying points, ascending.
    int nodeCount = 0;              ///< Size of the node list the points were made from.
};

/// Points per selected node implied by the options (2 per non-zero offset, +1 for the node).
int pointsPerNode(const BeamPointOptions& options);

/// Generates interface points. nodes: reference frames of all beam nodes; beamOfNode: per node,
/// the id (any int) of the beam it belongs to, nodes of one beam listed in order along it.
/// Nodes are shared among beams in proportion to their arc length so that the node spacing is
/// as even as possible (each beam keeps its two end nodes when it gets two or more), and within a
/// beam the nodes nearest to evenly spaced arc-length stations are taken.
/// Throws std::invalid_argument for mismatched sizes, no nodes, no points per node, or a
/// targetPointCount below pointsPerNode.
BeamInterfacePoints makeBeamInterfacePoints(std::span<const NodeFrame> nodes,
                                            std::span<const int> beamOfNode,
                                            const BeamPointOptions& options);

/// Current positions of the interface points: x_p = r_n + localY e_y(n) + localZ e_z(n), m.
/// current: frames of all nodes (same indexing as at generation), current configuration.
std::vector<Vec3> interfacePointPositions(const BeamInterfacePoints& layout,
                                          std::span<const NodeFrame> current);

/// Displacements of the interface points from their reference positions, m (exact for finite
/// nodal rotations).
std::vector<Vec3> interfacePointDisplacements(const BeamInterfacePoints& layout,
                                              std::span<const NodeFrame> current);

/// Force and moment on a node.
struct NodalLoad {
    Vec3 force;   ///< N, inertial frame.
    Vec3 moment;  ///< N m about the node's current position, inertial frame.
};

/// Reduces point forces (N, inertial frame, one per interface point) to nodal loads, one per node
/// of the node list (zero for unselected nodes): F_n = sum F_p, M_n = sum (x_p - r_n) x F_p with
/// the current offsets. This is the virtual-work transpose of the point kinematics
/// du_p = dr_n + dtheta_n x (x_p - r_n).
std::vector<NodalLoad> reduceToNodalLoads(const BeamInterfacePoints& layout,
                                          std::span<const NodeFrame> current,
                                          std::span<const Vec3> pointForces);

/// Takes the in-plane part of point forces to one node, as a skin stiff in its own plane would
/// carry it: each point keeps its force's component along its node's section z axis (the fin's
/// normal for a fin skeleton); the rest is removed from pointForces and returned as one force and
/// its moment about node `root`'s current position (statically equivalent: total force and
/// moment about any point are unchanged once the result is applied at the root).
NodalLoad takeInPlaneLoads(const BeamInterfacePoints& layout,
                           std::span<const NodeFrame> current,
                           std::span<Vec3> pointForces,
                           int root);
/// Flattens 3-vectors to [x0, y0, z0, x1, ...] (interface vectors of the coupling schemes).
std::vector<double> flatten(std::span<const Vec3> v);
/// Inverse of flatten; the size must be a multiple of three.
std::vector<Vec3> unflatten(std::span<const double> v);

}  // namespace mantafsi::coupling
