#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "mantafsi/snapshot/Snapshot.hpp"
#include "mantafsi/snapshot/Vec3.hpp"

namespace mantafsi::render {

/// A triangle mesh with per-vertex normals, in the frame and units of the field it came from.
struct TriangleMesh {
    std::vector<Vec3> positions;  ///< Vertex positions, m.
    std::vector<Vec3> normals;    ///< Unit vertex normals (shading), one per position.
    std::vector<std::array<int, 3>>
        triangles;  ///< Vertex indices, counter-clockwise seen from the normal side.

    /// Sum of the triangle areas, m².
    double area() const;
    /// Signed enclosed volume ⅙ Σ p0 · (p1 × p2), m³ (positive for a closed, outward-wound mesh).
    double signedVolume() const;
};

/// A read-only view of a scalar field on a uniform grid (layout of snapshot::GridField).
struct ScalarGridView {
    Vec3 origin;                       ///< Position of point (0, 0, 0), m.
    Vec3 spacing{1.0, 1.0, 1.0};       ///< Point spacing per axis, m (positive).
    std::array<int, 3> dims{0, 0, 0};  ///< Points per axis.
    const double* values = nullptr;    ///< dims[0]·dims[1]·dims[2] values, i fastest.
};

/// The Q values of a sampled grid as a scalar view (the grid must outlive the view).
ScalarGridView qView(const snapshot::GridField& grid);

/// Extracts the isosurface f = iso of a gridded field.
///
/// Each grid cell is split into six tetrahedra around its main diagonal (Kuhn / Freudenthal
/// split, identical in every cell, so neighbouring cells split shared faces the same way) and
/// the piecewise-linear interpolant's level set is extracted tetrahedron by tetrahedron. This
/// marching-tetrahedra form of marching cubes has no ambiguous cases: the result is a
/// consistently oriented 2-manifold, closed wherever the surface does not reach the grid
/// boundary. Vertices on shared grid edges are shared. Points with f > iso are "inside";
/// triangles wind counter-clockwise seen from outside, and normals are −∇f/|∇f| (central
/// differences interpolated along the edge), pointing towards decreasing f.
TriangleMesh extractIsosurface(const ScalarGridView& field, double iso);

}  // namespace mantafsi::render
