#pragma once

#include <cstddef>
#include <vector>

#include "mantafsi/core/Real.hpp"
#include "mantafsi/snapshot/Vec3.hpp"

namespace mantafsi::vortex {

/// Read-only view of a set of points in structure-of-arrays layout (inertial frame, [m]).
/// Non-owning: the arrays must outlive the view.
struct PointsView {
    const Real* x = nullptr;  ///< x coordinates [m], inertial frame.
    const Real* y = nullptr;  ///< y coordinates [m], inertial frame.
    const Real* z = nullptr;  ///< z coordinates [m], inertial frame.
    std::size_t count = 0;    ///< Number of points.
};

/// Read-only view of vortex particles (sources of the regularised Biot-Savart law), SoA layout.
/// Non-owning: the arrays must outlive the view.
struct SourcesView {
    const Real* x = nullptr;    ///< Positions [m], inertial frame.
    const Real* y = nullptr;    ///< Positions [m].
    const Real* z = nullptr;    ///< Positions [m].
    const Real* ax = nullptr;   ///< Vector strength alpha = omega * volume [m^3/s].
    const Real* ay = nullptr;   ///< Vector strength [m^3/s].
    const Real* az = nullptr;   ///< Vector strength [m^3/s].
    const Real* eps = nullptr;  ///< Gaussian core size (standard deviation) epsilon [m], > 0.
    std::size_t count = 0;      ///< Number of particles.
};

/// Vortex particles in structure-of-arrays layout: position x_i [m], vector strength alpha_i
/// [m^3/s], core size eps_i [m] (the standard deviation of the Gaussian of SPEC §3.2) and volume
/// V_i [m^3] (used only by the PSE diffusion scheme). Owns its storage; capacity grows
/// geometrically.
class ParticleSet {
  public:
    /// An empty set.
    ParticleSet() = default;

    /// Number of particles.
    std::size_t size() const { return x_.size(); }
    /// True when there are no particles.
    bool empty() const { return x_.empty(); }
    /// Reserve storage for at least n particles (no change of size).
    void reserve(std::size_t n);
    /// Storage currently reserved, in particles.
    std::size_t capacity() const { return x_.capacity(); }
    /// Remove all particles (capacity kept).
    void clear();

    /// Append one particle: position [m], strength [m^3/s], core size eps > 0 [m] and volume
    /// V > 0 [m^3]; a non-positive volume selects the default V = eps^3 (core overlap ~1).
    void add(const Vec3& position, const Vec3& strength, Real eps, Real volume = 0.0);

    /// Keep the particles whose flag is true, preserving order; returns the number removed.
    std::size_t keepIf(const std::vector<char>& keep);

    /// Position of particle i [m].
    Vec3 position(std::size_t i) const { return {x_[i], y_[i], z_[i]}; }
    /// Strength of particle i [m^3/s].
    Vec3 strength(std::size_t i) const { return {ax_[i], ay_[i], az_[i]}; }
    /// Overwrite the position of particle i [m].
    void setPosition(std::size_t i, const Vec3& p) {
        x_[i] = p.x;
        y_[i] = p.y;
        z_[i] = p.z;
    }
    /// Overwrite the strength of particle i [m^3/s].
    void setStrength(std::size_t i, const Vec3& a) {
        ax_[i] = a.x;
        ay_[i] = a.y;
        az_[i] = a.z;
    }

    /// View of the particles as Biot-Savart sources (valid until the set is modified).
    SourcesView sources() const {
        return {x_.data(),  y_.data(),  z_.data(),   ax_.data(),
                ay_.data(), az_.data(), eps_.data(), size()};
    }
    /// View of the particle positions as evaluation points (valid until the set is modified).
    PointsView points() const { return {x_.data(), y_.data(), z_.data(), size()}; }

    /// Total vorticity sum_i alpha_i [m^3/s] (SPEC §3.3).
    Vec3 totalVorticity() const;
    /// Linear impulse 1/2 sum_i x_i x alpha_i [m^4/s] (per unit density, SPEC §3.3).
    Vec3 linearImpulse() const;
    /// Median core size eps [m] (the upper median for an even count); 0 when empty.
    Real medianCore() const;

    /// Raw SoA arrays (mutable); the integrator updates them in place.
    std::vector<Real>& x() { return x_; }
    /// Raw array of y coordinates [m].
    std::vector<Real>& y() { return y_; }
    /// Raw array of z coordinates [m].
    std::vector<Real>& z() { return z_; }
    /// Raw array of alpha_x [m^3/s].
    std::vector<Real>& ax() { return ax_; }
    /// Raw array of alpha_y [m^3/s].
    std::vector<Real>& ay() { return ay_; }
    /// Raw array of alpha_z [m^3/s].
    std::vector<Real>& az() { return az_; }
    /// Raw array of core sizes [m].
    std::vector<Real>& eps() { return eps_; }
    /// Raw array of volumes [m^3].
    std::vector<Real>& volume() { return vol_; }
    /// Read-only raw arrays.
    const std::vector<Real>& x() const { return x_; }
    /// Read-only y [m].
    const std::vector<Real>& y() const { return y_; }
    /// Read-only z [m].
    const std::vector<Real>& z() const { return z_; }
    /// Read-only alpha_x [m^3/s].
    const std::vector<Real>& ax() const { return ax_; }
    /// Read-only alpha_y [m^3/s].
    const std::vector<Real>& ay() const { return ay_; }
    /// Read-only alpha_z [m^3/s].
    const std::vector<Real>& az() const { return az_; }
    /// Read-only core sizes [m].
    const std::vector<Real>& eps() const { return eps_; }
    /// Read-only volumes [m^3].
    const std::vector<Real>& volume() const { return vol_; }

  private:
    std::vector<Real> x_, y_, z_;
    std::vector<Real> ax_, ay_, az_;
    std::vector<Real> eps_, vol_;
};

}  // namespace mantafsi::vortex
