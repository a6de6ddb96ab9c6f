#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "mantafsi/model/Case.hpp"
#include "mantafsi/structure/StructuralSystem.hpp"

namespace mantafsi::coupling {

/// A structural node seen by the fluid: the handle, its kind and its section half-sizes, from
/// which interface points offset along the section axes are generated.
struct InterfaceNode {
    structure::NodeId node;       ///< Handle in the structural system.
    int caseNodeId = 0;           ///< Id in the case (0 for generated plate nodes).
    int beamId = 0;               ///< Case beam the node was first met on (0 for plate nodes).
    bool frame = true;            ///< 6-DOF frame node (beam) rather than an ANCF node.
    Vec3 heightAxis{0, 0, 1};     ///< Frame nodes: unit section height axis at t = 0 (inertial).
    Vec3 widthAxis{0, 1, 0};      ///< Frame nodes: unit section width axis at t = 0 (inertial).
    double halfHeight = 0.0;      ///< m; offset of the height-axis interface points.
    double halfWidth = 0.0;       ///< m; offset of the width-axis interface points.
};

/// A rib: its root node on the spar and its trailing-edge end, for pitch-angle output.
struct RibInfo {
    int beamId = 0;
    structure::NodeId root;
    structure::NodeId tip;
};

/// The structural model built from a case, with the bookkeeping the coupling needs.
///
/// Conventions (documented for users in the schema): with a symmetry plane the case describes
/// the right half (y ≥ 0) and the body's given mass and inertia are the whole robot's; the half
/// model carries half of them and the body cannot roll, so the half system moves exactly like
/// the symmetric whole. A heaving plate (validation wing) is solved in the frame that moves
/// with its root: root nodes clamped, the d'Alembert load −m s̈(t) ẑ applied as a uniform
/// acceleration field each step (exact for a translating frame).
struct BuiltStructure {
    structure::StructuralSystem system;
    std::map<int, structure::NodeId> nodeOf;   ///< Case node id → handle.
    std::vector<InterfaceNode> interfaceNodes; ///< Flexible nodes that carry fluid loads.
    bool hasBody = false;
    structure::NodeId body;                    ///< The (first) rigid body, when there is one.
    Vec3 bodyPosition0;                        ///< Body centre of mass at t = 0, m.
    bool hasMotor = false;
    structure::ConstraintId motor;
    std::vector<RibInfo> ribs;                 ///< Beams starting on another beam's node (chordwise ribs).
    std::vector<structure::NodeId> plateLeadingEdge; ///< Plate nodes on the leading edge, root to tip.
    bool heaveFrame = false;                   ///< Solved in the heaving root frame (see above).
    double halfModelFactor = 1.0;              ///< 0.5 for a half model, applied to rigid-body mass.
};

/// Builds the structural model of a case. `phi` is the prescribed motor angle φ(t), rad.
BuiltStructure buildStructure(const model::Case& c, std::function<double(double)> phi);

}  // namespace mantafsi::coupling
