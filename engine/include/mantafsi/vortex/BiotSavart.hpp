#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "mantafsi/core/Real.hpp"
#include "mantafsi/vortex/ParticleSet.hpp"

namespace mantafsi::vortex {

/// Which fields an evaluation computes at the targets.
struct FieldRequest {
    bool velocity = true;   ///< Regularised Biot-Savart velocity u [m/s].
    bool gradient = false;  ///< Velocity-gradient tensor du_i/dx_j [1/s], analytic from the kernel.
    bool vorticity = false;  ///< Smoothed vorticity omega = sum_j alpha_j zeta_eps(x - x_j) [1/s].
};

/// Field values at a set of target points, SoA (inertial frame). Arrays that were not requested
/// are empty.
struct FieldSamples {
    std::array<std::vector<Real>, 3> velocity;   ///< u_i [m/s], i = x, y, z.
    std::array<std::vector<Real>, 9> gradient;   ///< du_i/dx_j [1/s] at index 3 i + j.
    std::array<std::vector<Real>, 3> vorticity;  ///< omega_i [1/s].

    /// Size the requested arrays to n and fill them with zeros; unrequested arrays are emptied.
    void reset(std::size_t n, const FieldRequest& request);
    /// Number of target points (size of the first non-empty array).
    std::size_t size() const;
};

/// Direct O(N_s N_t) regularised Biot-Savart sum (the reference): adds the requested fields
/// induced by `sources` at `targets` into `out` (which must be reset() to targets.count).
/// OpenMP-parallel over targets, SIMD over sources; exact Gaussian kernel for every pair.
void addDirect(const SourcesView& sources,
               const PointsView& targets,
               const FieldRequest& request,
               FieldSamples& out);

/// Rate of change of particle strengths by particle strength exchange (PSE), direct O(N^2):
/// dalpha_i/dt += (2 nu / eps_ij^2) sum_j (V_i alpha_j - V_j alpha_i) zeta_{eps_ij}(x_i - x_j),
/// eps_ij^2 = (eps_i^2 + eps_j^2)/2 (symmetric, so sum_i alpha_i is conserved). nu [m^2/s];
/// rates [m^3/s^2] are added into dax, day, daz (size particles.size()).
void addPseDirect(const ParticleSet& particles,
                  Real nu,
                  std::vector<Real>& dax,
                  std::vector<Real>& day,
                  std::vector<Real>& daz);

/// Q-criterion Q = 1/2 (|Omega|^2 - |S|^2) = -1/2 G_ij G_ji [1/s^2] at each sample, from the
/// velocity gradient of `field` (which must hold the gradient; SPEC §3.3).
std::vector<Real> qCriterion(const FieldSamples& field);

/// Relative RMS difference sqrt(sum |a - b|^2 / sum |b|^2) over a group of arrays (b = reference).
Real relativeRms(const std::vector<const std::vector<Real>*>& a,
                 const std::vector<const std::vector<Real>*>& b);

}  // namespace mantafsi::vortex
