#pragma once
// Compactly supported RBF mapping between non-matching interface point sets (SPEC §5).

#include <memory>
#include <span>
#include <vector>

#include "mantafsi/snapshot/Vec3.hpp"

namespace mantafsi::coupling {

/// Wendland C4 function phi(R) = (1 - R)_+^6 (35 R^2 + 18 R + 3), R = r / r_support
/// (positive definite in up to three dimensions; phi(0) = 3, phi(R >= 1) = 0).
double wendlandC4(double R);

/// How the RBF mapping is set up. Defaults suit interface clouds of tens to a few thousand points.
struct RbfMappingOptions {
    /// Support radius, m. Zero selects the automatic rule below; a positive value is used as given.
    double supportRadius = 0.0;
    /// Automatic rule, part 1: r_support >= supportFactor * (mean nearest-neighbour spacing of the
    /// source points). With the support a fixed multiple of the spacing the interpolation is
    /// "stationary": interior errors fall like h^2 but errors next to the cloud's edges level off
    /// at a size that shrinks as the factor grows (about 4x from 4 to 8 spacings on a plate, see
    /// tests/verification/interface); 8 keeps the edge error small and, for the O(100) structural
    /// points of a case, costs nothing.
    double supportFactor = 8.0;
    /// Automatic rule, part 2: r_support is enlarged until every target point has at least this
    /// many source points strictly inside its support (so no target relies on the polynomial only).
    /// 16 covers the points of about four beam nodes with four offset points each: the mean
    /// spacing of offset points measures the section, not the node spacing along the beam.
    int minSourcesPerTarget = 16;
    /// A principal axis of the centred source coordinates whose singular value is below
    /// flatnessTolerance * (largest singular value) is dropped from the linear polynomial
    /// (coplanar or collinear interfaces). Relative, dimensionless.
    double flatnessTolerance = 1e-6;
};

/// Consistent/conservative RBF mapping from a source cloud (structure interface points) to a
/// target cloud (fluid surface points), both in their fixed reference configurations.
///
/// Formulation ("separate polynomial", as preCICE): a linear polynomial p(x) = b0 + b.(x - c)
/// in the retained principal axes is fitted to the source values by least squares, and the
/// remainder is interpolated by Wendland C4 RBFs centred at the sources (sparse symmetric
/// positive-definite system, factorised once by SimplicialLDLT). The whole chain is linear in
/// the source values, so it is assembled once into the evaluation matrix Phi (targets x
/// sources), stored dense: the polynomial projection couples every source to every target.
/// Memory: 8 * targetCount * sourceCount bytes (1200 x 80: 0.77 MB). A final consistency
/// correction keeps Phi Qs = Qt to round-off however ill-conditioned the RBF system is (large
/// support radii); it does not change Phi in exact arithmetic.
///
/// Limitation: the automatic radius is one global value, so a target far from every source
/// (e.g. a body panel when only the fin is flexible) enlarges it for all; map only the points that
/// follow the structure, or give supportRadius.
///
/// Guarantees: Phi reproduces constants exactly, and linear fields in the retained axes exactly
/// (so rigid translations and rotations, which are linear in x, are reproduced to round-off when
/// the source cloud is not flat). Displacements map as h = Phi x (consistent), forces as
/// F_s = Phi^T F_f (conservative); hence the virtual work is equal, dh.F_f = dx.F_s, and the
/// total force is conserved (and the total moment for a non-flat source cloud).
class RbfMapping {
public:
    /// Builds Phi. sources: structure interface points, targets: fluid points, inertial frame, m.
    /// Throws std::invalid_argument for an empty source cloud or coincident source points, and
    /// NumericalError(LinearSolveFailed) when the RBF system cannot be factorised.
    RbfMapping(std::span<const Vec3> sources, std::span<const Vec3> targets,
               const RbfMappingOptions& options = {});
    ~RbfMapping();
    RbfMapping(RbfMapping&&) noexcept;
    RbfMapping& operator=(RbfMapping&&) noexcept;
    RbfMapping(const RbfMapping&) = delete;
    RbfMapping& operator=(const RbfMapping&) = delete;

    /// h = Phi x: a field given at the sources (e.g. displacements, m) evaluated at the targets.
    std::vector<Vec3> mapConsistent(std::span<const Vec3> sourceValues) const;
    /// F_s = Phi^T F_f: loads at the targets (e.g. forces, N) gathered onto the sources.
    std::vector<Vec3> mapConservative(std::span<const Vec3> targetValues) const;
    /// Scalar version of mapConsistent (one value per source).
    std::vector<double> mapConsistent(std::span<const double> sourceValues) const;
    /// Scalar version of mapConservative (one value per target).
    std::vector<double> mapConservative(std::span<const double> targetValues) const;

    /// Entry Phi(target, source), dimensionless.
    double weight(int target, int source) const;
    /// Number of source (structure) points.
    int sourceCount() const;
    /// Number of target (fluid) points.
    int targetCount() const;
    /// The support radius used, m.
    double supportRadius() const;
    /// Number of linear polynomial axes kept: 3 (volume), 2 (coplanar), 1 (collinear), 0 (one point).
    int polynomialAxes() const;
    /// Non-zeros of the sparse RBF system matrix (sources x sources).
    long systemNonZeros() const;
    /// Smallest number of sources inside the support of any target.
    int minSourcesSeenByTarget() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace mantafsi::coupling
