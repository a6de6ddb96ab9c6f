#pragma once

#include <cstddef>

#include "mantafsi/core/Real.hpp"
#include "mantafsi/snapshot/Vec3.hpp"
#include "mantafsi/vortex/ParticleSet.hpp"

namespace mantafsi::vortex {

/// Where and how finely particles are redistributed (units SI).
struct RemeshOptions {
    Real spacing = 0.0;  ///< Lattice spacing h [m] (> 0); the nodes are h (i, j, k).
    /// Lattice particles with |alpha| at or below this fraction of the largest node's are dropped
    /// (the strength they carried is reported).
    Real threshold = 1e-4;
    /// Particles inside [keepMin, keepMax] stay as they are (inertial frame); empty by default.
    Vec3 keepMin{1e300, 1e300, 1e300};
    Vec3 keepMax{-1e300, -1e300, -1e300};
};

/// What one redistribution did.
struct RemeshReport {
    std::size_t moved = 0;    ///< Particles interpolated onto the lattice (removed).
    std::size_t created = 0;  ///< Lattice particles added.
    std::size_t dropped = 0;  ///< Lattice nodes below the threshold (not added).
    Vec3 droppedStrength{};   ///< Sum of the dropped nodes' alpha [m^3/s].
};

/// Redistributes every particle outside the keep box onto a lattice with the M4' kernel of
/// Monaghan (1985), W(s) = 1 - 5/2 s^2 + 3/2 |s|^3 (|s| < 1), (2 - |s|)^2 (1 - |s|)/2 (|s| < 2),
/// per axis, 4 x 4 x 4 nodes a particle. M4' reproduces polynomials up to degree 2, so the total
/// strength sum alpha, the linear impulse 1/2 sum x x alpha and the second moments are kept to
/// round-off (before the threshold drops nodes), and particles already on lattice nodes are
/// reproduced exactly. The new particles' core is the |alpha| W-weighted mean of the cores
/// moved onto them, their volume h^3. A Lagrangian particle field loses its order as the flow
/// strains it: particles cluster and spread and the regularised field's stretching can then grow
/// without bound (Cottet & Koumoutsakos, Vortex Methods, 2000); redistribution restores the
/// overlap. Deterministic: nodes are created in the order the particles reach them.
RemeshReport remesh(ParticleSet& particles, const RemeshOptions& options);

/// The M4' interpolation kernel (above) at s (in lattice spacings).
Real m4Prime(Real s);

}  // namespace mantafsi::vortex
