#pragma once
// Builder of the manta-bot structural model of SPEC section 8.1 from plain parameters.

#include <array>
#include <functional>
#include <vector>

#include "mantafsi/structure/StructuralSystem.hpp"

namespace mantafsi::structure {

/// One beam of the skeleton table: a chain of nodes [firstNode, lastNode] in the 1-based
/// numbering of SPEC 8.1 (spar 1-18; a rib chain starts at its spar node), rectangular section.
struct SkeletonBeam {
    int firstNode = 0;   ///< 1-based node where the beam starts.
    int lastNode = 0;    ///< 1-based node where it ends (spar: inclusive range; rib: its last node).
    double w = 0.0;      ///< Section width (in the fin plane), m.
    double h = 0.0;      ///< Section height (normal to the fin plane), m.
    double E = 0.0;      ///< Young's modulus before the stiffness factor, Pa.
    double mass = 0.0;   ///< Mass of the whole beam before the fin-mass scale, kg.
};

/// A rib: from spar node `sparNode` in +x to the trailing edge, `newNodes` further nodes.
struct SkeletonRib {
    int sparNode = 0;  ///< 1-based spar node where the rib is rigidly joined.
    int newNodes = 0;  ///< Nodes added along the rib (the last at the trailing edge).
};

/// Plain parameters of the manta skeleton; defaults are the SPEC 8.1 baseline.
struct MantaSkeletonParams {
    double span = 3.2;        ///< Tip-to-tip span S, m (semi-span b = S/2).
    double rootChord = 1.6;   ///< Root chord c, m.
    double junction = 0.176;  ///< Body-fin junction y / b.
    /// Planform x/c as quadratics a y^2 + b y + c of eta = y/b, inner (eta < junction) and outer.
    std::array<double, 3> leadingEdgeInner{3.62023, 0.23784, 0.0};
    std::array<double, 3> leadingEdgeOuter{0.332543, 0.329804, 0.085654};
    std::array<double, 3> trailingEdgeInner{-1.451844, 0.050979, 1.0};
    std::array<double, 3> trailingEdgeOuter{0.696544, -1.036369, 1.124825};
    int sparNodes = 18;       ///< Spar nodes, equally spaced in y from the junction to the tip.
    std::vector<SkeletonRib> ribs{{2, 9}, {7, 5}, {12, 2}};
    /// The beam table of SPEC 8.1 (beams 1-3 spar ranges, 4-6 ribs by their spar node).
    std::vector<SkeletonBeam> beams{{1, 7, 0.05, 0.085, 150e9, 6.442}, {7, 12, 0.03, 0.03, 70e9, 1.137},
                                    {12, 18, 0.01, 0.01, 50e9, 0.152}, {2, 27, 0.03, 0.03, 100e9, 2.187},
                                    {7, 32, 0.01, 0.01, 50e9, 0.135},  {12, 34, 0.01, 0.01, 50e9, 0.054}};
    double nu = 0.3;               ///< Poisson's ratio of every beam.
    double stiffnessFactor = 1.0;  ///< K_e: multiplies every Young's modulus.
    double finMassScale = 1.0;     ///< Multiplies every beam density (mass-distribution study).
    double bodyMass = 1000.0;      ///< kg.
    /// About its centre, kg m^2 (SPEC gives none; default: a uniform 1000 kg box c x 2 junction b
    /// x 0.22 c, the NACA0022 body section).
    Mat3 bodyInertia{36.7, 0.0, 0.0, 0.0, 223.6, 0.0, 0.0, 0.0, 239.7};
    double bodyCentreX = 0.5;      ///< Body centre x / c on the symmetry plane (z = 0).
    bool bodyFreeInZ = false;      ///< false: body clamped; true: body free to heave in z only.
    bool bothFins = true;          ///< Right fin (y > 0) and its mirror image; false: right only.
    /// Motor angle law phi(t), rad (right fin; the left fin gets -phi so both flap symmetrically).
    std::function<double(double)> phi = [](double) { return 0.0; };
};

/// The built model and the handles the coupling and the metrics need.
struct MantaSkeleton {
    StructuralSystem system;
    NodeId body;                        ///< The rigid body (centre of mass).
    ConstraintId bodyConstraint;        ///< Clamp or z-prismatic of the body.
    struct Fin {
        std::vector<NodeId> nodes;      ///< nodes[k] is node k+1 of SPEC 8.1 (34 nodes).
        ConstraintId motor;             ///< Motor between body and spar node 1.
        double side = 1.0;              ///< +1 right fin (y > 0), -1 left fin.
    };
    std::vector<Fin> fins;              ///< Right fin first.
    double tableFinMass = 0.0;          ///< Sum of the table masses times the scale and fin count, kg.
    /// Tracked points of SPEC 7 on the right fin: R1 (node 2), R2 (7), R3 (12), Tip (18).
    std::array<NodeId, 4> tracked{};
};

/// Builds the skeleton: spar and ribs as co-rotational beams (6-DOF nodes, torsion), ribs sharing
/// their spar node (rigid joint), a motor about x at spar node 1 relative to the body, the body
/// clamped or free in z. Sets interfaceNodes() to the body and every fin node. Sets the initial
/// fin angular velocity to phi'(0) (phi of SPEC 6 starts with phi'(0) != 0).
/// Throws std::invalid_argument naming the offending field.
MantaSkeleton buildMantaSkeleton(const MantaSkeletonParams& params);

}  // namespace mantafsi::structure
