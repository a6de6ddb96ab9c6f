#pragma once

#include <span>
#include <vector>

#include "mantafsi/snapshot/Snapshot.hpp"

namespace mantafsi::render {

/// Particles farther than this many core radii from a point are left out of the kernel sum
/// (the Gaussian has fallen to exp(−8) ≈ 3·10⁻⁴ of its peak there).
inline constexpr double kVorticityCutoffCores = 4.0;

/// Vorticity of the particle field at each point, ω(x) = Σ α_i ζ_ε_i(x − x_i) with the
/// Gaussian smoothing ζ_ε(ρ) = exp(−ρ²/2) / ((2π)^{3/2} ε³), ρ = |x − x_i| / ε (SPEC §3.2),
/// truncated at kVorticityCutoffCores·ε_i; 1/s, inertial frame. With mirrorAboutY0 the mirror
/// image of every particle (y → −y, α → (−α_x, α_y, −α_z)) is added, as for a half-domain
/// snapshot. Uses a uniform bucket grid, so the cost is about (points + particles) × neighbours.
std::vector<Vec3> vorticityFromParticles(const snapshot::ParticleField& particles,
                                         std::span<const Vec3> points,
                                         bool mirrorAboutY0 = false);

}  // namespace mantafsi::render
