#pragma once

#include <cstddef>
#include <vector>

#include "mantafsi/core/Real.hpp"
#include "mantafsi/vortex/BiotSavart.hpp"
#include "mantafsi/vortex/ParticleSet.hpp"

namespace mantafsi::vortex {

/// Accuracy and cost parameters of the fast summation (a case may set them).
struct FastSummationOptions {
    /// Cartesian expansion order p of the vector potential (2..12): the far field is exact to
    /// total degree p in the Taylor expansion of 1/(4 pi r). Velocity loses one order, gradient
    /// two.
    int order = 9;
    /// Opening criterion (dual-tree MAC): two cells interact by expansion only when
    /// r_A + r_B < theta |z_A - z_B| (r: cell radius about its expansion centre). In (0, 1).
    Real theta = 0.5;
    /// Largest number of particles (or targets) in a leaf cell.
    int leafSize = 64;
    /// The singular far-field kernel is used only where the Gaussian regularisation changes the
    /// kernel by less than this (relative): it sets the near-field radius in core sizes (5.55 eps
    /// at the default 1e-6). Cells closer than that to each other are summed with the exact kernel.
    Real regularisationTolerance = 1e-6;
    /// Below this many source-target pairs the direct sum (double, exact) is used. With the near
    /// field in double the break-even on one AVX2 core (velocity + gradient) was ~9e6 pairs
    /// (N ~ 3000) for volume-filling particles with cores of 1.5 spacings, ~4e6 for sheets; with
    /// it in single precision the fast summation is 2-5x cheaper from N = 250 on
    /// (`BM_BreakEven`), so this is no longer the break-even: small sets (a wake's first steps,
    /// at most ~0.1 s an evaluation) keep the exact sum.
    double directBelowPairs = 1.0e7;
    /// Sum the near field in single precision (engine/src/vortex/P2PKernelFloat.hpp: errors of a
    /// few 1e-6 a pair against the 1e-4 the summation promises, twice the SIMD width); false sums
    /// it in double, as the direct sum does.
    bool singlePrecisionNearField = true;
    /// When > 0, each evaluation also sums this many (evenly spaced) targets directly and reports
    /// the sampled relative RMS error of the fast result in stats().
    std::size_t errorSampleCount = 0;
};

/// What the last fast evaluation did (for diagnostics and benchmarks).
struct FastSummationStats {
    bool usedFast = false;        ///< False when the direct sum was used (below break-even).
    std::size_t sourceCells = 0;  ///< Cells of the source tree.
    std::size_t targetCells = 0;  ///< Cells of the target tree.
    std::size_t m2lCount = 0;     ///< Cell-cell expansion interactions.
    double nearPairs = 0.0;       ///< Particle pairs summed with the exact Gaussian kernel.
    double singlePrecisionPairs = 0.0;  ///< Of those, pairs summed in single precision.
    Real nearFieldRadius = 0.0;   ///< Near-field radius in core sizes (from the tolerance).
    Real sampledVelocityError =
        -1.0;  ///< Sampled relative RMS velocity error, or -1 if not sampled.
    Real sampledGradientError =
        -1.0;  ///< Sampled relative RMS gradient error, or -1 if not sampled.
};

/// Fast regularised Biot-Savart summation: a dual-tree Cartesian fast multipole method on adaptive
/// octrees (multipole-to-local translations between well-separated cells, Taylor local expansions
/// of the vector potential, O(N) for bounded depth). The far field uses the singular kernel, which
/// is legitimate only beyond the near-field radius; closer cells are summed with the exact
/// Gaussian kernel. Sources and targets may differ. Holds work buffers: not thread-safe, reuse one
/// object per thread. Internally OpenMP-parallel.
class FastSummation {
  public:
    /// A summation with the given accuracy options (checked: order 2..12, 0 < theta < 1).
    explicit FastSummation(const FastSummationOptions& options = {});

    /// Adds the requested fields induced by `sources` at `targets` into `out` (which must be
    /// reset() to targets.count). Uses the direct sum below the break-even size.
    void evaluate(const SourcesView& sources,
                  const PointsView& targets,
                  const FieldRequest& request,
                  FieldSamples& out);

    /// Same as evaluate() with the particles as their own targets; when nu > 0 also adds the PSE
    /// diffusion rates (see addPseDirect) into dax/day/daz, using the near-field lists of the tree.
    void evaluateSelf(const ParticleSet& particles,
                      const FieldRequest& request,
                      FieldSamples& out,
                      Real nu,
                      std::vector<Real>* dax,
                      std::vector<Real>* day,
                      std::vector<Real>* daz);

    /// Options in use.
    const FastSummationOptions& options() const { return options_; }
    /// What the last evaluation did.
    const FastSummationStats& stats() const { return stats_; }

    /// Distance (in core sizes) beyond which 1 - q(rho) < tolerance for the Gaussian core.
    static Real nearFieldRadius(Real tolerance);

  private:
    void run(const SourcesView& sources,
             const PointsView& targets,
             const FieldRequest& request,
             FieldSamples& out,
             const ParticleSet* self,
             Real nu,
             std::vector<Real>* dax,
             std::vector<Real>* day,
             std::vector<Real>* daz);

    FastSummationOptions options_;
    FastSummationStats stats_;
};

}  // namespace mantafsi::vortex
