#include "mantafsi/panel/MeshTopology.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <tuple>
#include <utility>

#include "mantafsi/panel/Influence.hpp"

namespace mantafsi::panel {
namespace {

using EdgeKey = std::pair<int, int>;

EdgeKey makeKey(int a, int b) {
    return a < b ? EdgeKey{a, b} : EdgeKey{b, a};
}

// Merges nodes whose quantised coordinates coincide (cell = tolerance). Two nodes that straddle
// a cell boundary are also merged by checking the neighbouring cells.
std::vector<int> mergeNodes(const std::vector<Vec3>& nodes, Real tol) {
    using Cell = std::tuple<long long, long long, long long>;
    std::map<Cell, std::vector<int>> grid;
    std::vector<int> rep(nodes.size());
    const Real h = tol > 0.0 ? tol : 1e-300;
    for (std::size_t i = 0; i < nodes.size(); ++i) {
        const Vec3& p = nodes[i];
        const auto cx = static_cast<long long>(std::floor(p.x / h));
        const auto cy = static_cast<long long>(std::floor(p.y / h));
        const auto cz = static_cast<long long>(std::floor(p.z / h));
        int found = -1;
        for (long long dx = -1; dx <= 1 && found < 0; ++dx) {
            for (long long dy = -1; dy <= 1 && found < 0; ++dy) {
                for (long long dz = -1; dz <= 1 && found < 0; ++dz) {
                    auto it = grid.find(Cell{cx + dx, cy + dy, cz + dz});
                    if (it == grid.end()) {
                        continue;
                    }
                    for (int j : it->second) {
                        if (norm(nodes[static_cast<std::size_t>(j)] - p) <= tol) {
                            found = j;
                            break;
                        }
                    }
                }
            }
        }
        rep[i] = found >= 0 ? rep[static_cast<std::size_t>(found)] : static_cast<int>(i);
        grid[Cell{cx, cy, cz}].push_back(static_cast<int>(i));
    }
    return rep;
}

bool onSymmetryPlane(const Vec3& a, const Vec3& b, Real tol) {
    return std::abs(a.y) <= tol && std::abs(b.y) <= tol;
}

}  // namespace

Real defaultMergeTolerance(const geometry::SurfaceMesh& mesh) {
    if (mesh.nodes.empty()) {
        return 0.0;
    }
    Vec3 lo = mesh.nodes.front();
    Vec3 hi = lo;
    for (const Vec3& p : mesh.nodes) {
        lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
        hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
    }
    return 1e-9 * norm(hi - lo);
}

EdgeAdjacency buildEdgeAdjacency(const geometry::SurfaceMesh& mesh, Real mergeTolerance) {
    EdgeAdjacency adj;
    adj.mergedNode = mergeNodes(mesh.nodes, mergeTolerance);
    const int np = mesh.panelCount();
    adj.neighbour.assign(static_cast<std::size_t>(np),
                         {kNoNeighbour, kNoNeighbour, kNoNeighbour, kNoNeighbour});
    std::map<EdgeKey, std::vector<std::pair<int, int>>> edges;
    for (int i = 0; i < np; ++i) {
        const auto& pn = mesh.panels[static_cast<std::size_t>(i)];
        for (int e = 0; e < 4; ++e) {
            const int a = adj.mergedNode[static_cast<std::size_t>(pn[e])];
            const int b = adj.mergedNode[static_cast<std::size_t>(pn[(e + 1) % 4])];
            if (a == b) {
                continue;  // collapsed side of a triangle
            }
            edges[makeKey(a, b)].emplace_back(i, e);
        }
    }
    for (const auto& [key, users] : edges) {
        if (users.size() == 2) {
            adj.neighbour[users[0].first][users[0].second] = users[1].first;
            adj.neighbour[users[1].first][users[1].second] = users[0].first;
        } else if (users.size() == 1 && mesh.symmetricAboutY0 &&
                   onSymmetryPlane(mesh.nodes[key.first], mesh.nodes[key.second],
                                   std::max(mergeTolerance, 0.0))) {
            adj.neighbour[users[0].first][users[0].second] = kMirrorNeighbour;
        }
    }
    return adj;
}

std::vector<geometry::TrailingEdgeSegment> detectTrailingEdge(const geometry::SurfaceMesh& mesh,
                                                              Real maxWedgeAngle,
                                                              const Vec3& wakeDirection) {
    const Real tol = defaultMergeTolerance(mesh);
    const EdgeAdjacency adj = buildEdgeAdjacency(mesh, tol);
    const Vec3 d = normalized(wakeDirection);
    const int np = mesh.panelCount();
    std::vector<Vec3> normals(static_cast<std::size_t>(np));
    for (int i = 0; i < np; ++i) {
        const auto& p = mesh.panels[static_cast<std::size_t>(i)];
        normals[i] =
            makePanelShape(mesh.nodes[p[0]], mesh.nodes[p[1]], mesh.nodes[p[2]], mesh.nodes[p[3]])
                .normal;
    }
    const Real cosAligned = std::cos(std::numbers::pi / 4.0);
    std::vector<geometry::TrailingEdgeSegment> out;
    for (int i = 0; i < np; ++i) {
        for (int e = 0; e < 4; ++e) {
            const int j = adj.neighbour[i][e];
            if (j <= i) {
                continue;  // each pair once; markers are negative
            }
            const Vec3& na = normals[i];
            const Vec3& nb = normals[j];
            if (dot(na, nb) >= -std::cos(maxWedgeAngle) || dot(na + nb, d) <= 0.0) {
                continue;
            }
            const auto& pn = mesh.panels[static_cast<std::size_t>(i)];
            int a = pn[e];
            int b = pn[(e + 1) % 4];
            const Vec3 t = normalized(mesh.nodes[b] - mesh.nodes[a]);
            if (std::abs(dot(t, d)) >= cosAligned) {
                continue;
            }
            const Vec3& A = mesh.nodes[a];
            const Vec3& B = mesh.nodes[b];
            if (B.y < A.y || (B.y == A.y && B.x < A.x)) {
                std::swap(a, b);
            }
            geometry::TrailingEdgeSegment seg;
            const bool iUpper = na.z >= nb.z;
            seg.upperPanel = iUpper ? i : j;
            seg.lowerPanel = iUpper ? j : i;
            seg.nodeA = a;
            seg.nodeB = b;
            out.push_back(seg);
        }
    }
    return out;
}

}  // namespace mantafsi::panel
