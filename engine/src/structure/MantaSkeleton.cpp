// Manta skeleton of SPEC 8.1.
#include "mantafsi/structure/MantaSkeleton.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace mantafsi::structure {
namespace {

double quad(const std::array<double, 3>& p, double y) { return (p[0] * y + p[1]) * y + p[2]; }

Vec3 node(const MantaSkeletonParams& p, double eta, double xOverC, double side) {
    return {p.rootChord * xOverC, side * 0.5 * p.span * eta, 0.0};
}

}  // namespace

MantaSkeleton buildMantaSkeleton(const MantaSkeletonParams& p) {
    auto bad = [](const std::string& field, double v, const char* fix) {
        throw std::invalid_argument("MantaSkeletonParams." + field + " = " + std::to_string(v) + ": " + fix);
    };
    if (!(p.span > 0.0)) bad("span", p.span, "must be > 0");
    if (!(p.rootChord > 0.0)) bad("rootChord", p.rootChord, "must be > 0");
    if (!(p.junction > 0.0 && p.junction < 1.0)) bad("junction", p.junction, "must lie in (0, 1)");
    if (p.sparNodes < 2) bad("sparNodes", p.sparNodes, "must be >= 2");
    if (!(p.stiffnessFactor > 0.0)) bad("stiffnessFactor", p.stiffnessFactor, "must be > 0");
    if (!(p.finMassScale > 0.0)) bad("finMassScale", p.finMassScale, "must be > 0");
    if (!(p.bodyMass > 0.0)) bad("bodyMass", p.bodyMass, "must be > 0");
    if (!p.phi) throw std::invalid_argument("MantaSkeletonParams.phi: a motor angle law is required");

    auto le = [&](double eta) { return eta < p.junction ? quad(p.leadingEdgeInner, eta) : quad(p.leadingEdgeOuter, eta); };
    auto te = [&](double eta) { return eta < p.junction ? quad(p.trailingEdgeInner, eta) : quad(p.trailingEdgeOuter, eta); };

    MantaSkeleton out;
    StructuralSystem& s = out.system;
    out.body = s.addRigidBody({{p.bodyCentreX * p.rootChord, 0.0, 0.0}, {}, p.bodyMass, p.bodyInertia});
    out.bodyConstraint = p.bodyFreeInZ ? s.addPrismatic(out.body, {0.0, 0.0, 1.0}) : s.addClamp(out.body);
    s.interfaceNodes().push_back(out.body);

    // Node coordinates (1-based numbering of SPEC 8.1) of the right fin, y / b and x / c.
    std::vector<std::array<double, 2>> coords;
    std::vector<int> ribOf;  // 0 spar, else 1-based rib index
    for (int k = 0; k < p.sparNodes; ++k) {
        const double eta = p.junction + (1.0 - p.junction) * k / (p.sparNodes - 1);
        coords.push_back({eta, le(eta)});
        ribOf.push_back(0);
    }
    for (std::size_t r = 0; r < p.ribs.size(); ++r) {
        const SkeletonRib& rib = p.ribs[r];
        if (rib.sparNode < 1 || rib.sparNode > p.sparNodes || rib.newNodes < 1)
            bad("ribs[" + std::to_string(r) + "].sparNode", rib.sparNode, "must name a spar node, newNodes >= 1");
        const double eta = coords[rib.sparNode - 1][0];
        const double x0 = le(eta), x1 = te(eta);
        for (int k = 1; k <= rib.newNodes; ++k) {
            coords.push_back({eta, x0 + (x1 - x0) * k / rib.newNodes});
            ribOf.push_back(static_cast<int>(r) + 1);
        }
    }
    const int nNodes = static_cast<int>(coords.size());
    // Chain of a table beam: spar range [first, last], or rib from its spar node to `last`.
    auto chain = [&](const SkeletonBeam& b) {
        std::vector<int> c;
        if (b.firstNode < 1 || b.lastNode > nNodes || b.lastNode <= b.firstNode)
            bad("beams.firstNode/lastNode", b.firstNode, "must be a valid node range of the skeleton");
        if (ribOf[b.lastNode - 1] == 0) {
            for (int k = b.firstNode; k <= b.lastNode; ++k) c.push_back(k);
        } else {
            c.push_back(b.firstNode);
            for (int k = 1; k <= nNodes; ++k)
                if (ribOf[k - 1] == ribOf[b.lastNode - 1] && k <= b.lastNode) c.push_back(k);
        }
        return c;
    };

    const int nFins = p.bothFins ? 2 : 1;
    for (int f = 0; f < nFins; ++f) {
        const double side = f == 0 ? 1.0 : -1.0;
        MantaSkeleton::Fin fin;
        fin.side = side;
        for (const auto& c : coords) fin.nodes.push_back(s.addFrameNode(node(p, c[0], c[1], side)));
        for (const SkeletonBeam& b : p.beams) {
            const std::vector<int> c = chain(b);
            double length = 0.0;
            for (std::size_t k = 0; k + 1 < c.size(); ++k) {
                const Vec3 d = node(p, coords[c[k + 1] - 1][0], coords[c[k + 1] - 1][1], side) -
                               node(p, coords[c[k] - 1][0], coords[c[k] - 1][1], side);
                length += norm(d);
            }
            const double rho = p.finMassScale * b.mass / (b.w * b.h * length);
            const BeamSection sec = BeamSection::rectangle(b.w, b.h, p.stiffnessFactor * b.E, p.nu, rho);
            const bool rib = ribOf[b.lastNode - 1] != 0;
            // Section y (width w) lies in the fin plane, z (height h) is normal to it.
            const Vec3 ref = rib ? Vec3{0.0, 1.0, 0.0} : Vec3{1.0, 0.0, 0.0};
            for (std::size_t k = 0; k + 1 < c.size(); ++k)
                s.addBeam(fin.nodes[c[k] - 1], fin.nodes[c[k + 1] - 1], sec, ref);
            if (f == 0) out.tableFinMass += p.finMassScale * b.mass * nFins;
        }
        const Vec3 root = s.motion(fin.nodes[0]).position;
        const double sgn = side;
        auto phi = p.phi;
        fin.motor = s.addMotor(out.body, fin.nodes[0], root, {1.0, 0.0, 0.0}, [phi, sgn](double t) { return sgn * phi(t); });
        // Consistent start: the fin rotates with phi'(0) about the motor axis.
        const double dphi = sgn * (phi(1e-6) - phi(-1e-6)) / 2e-6;
        for (NodeId id : fin.nodes) {
            const Vec3 r = s.motion(id).position - root;
            s.setVelocity(id, cross(Vec3{dphi, 0.0, 0.0}, r), {dphi, 0.0, 0.0});
            s.interfaceNodes().push_back(id);
        }
        out.fins.push_back(std::move(fin));
    }
    const auto& right = out.fins.front().nodes;
    auto at = [&](int k) { return k <= static_cast<int>(right.size()) ? right[k - 1] : right.back(); };
    out.tracked = {at(2), at(7), at(12), at(p.sparNodes)};
    return out;
}

}  // namespace mantafsi::structure
