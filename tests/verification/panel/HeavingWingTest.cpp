// Unsteady panel wake: a large-aspect-ratio wing in pure heave against Theodorsen's lift and
// Garrick's mean thrust and input power (issue 3, test 4).
//
// Set-up: rectangular wing, chord c = 1 m, semi-span 6 c (AR 12) on the symmetry plane y = 0,
// NACA 0006 section, U = 1 m/s, root-to-tip rigid heave h(t) = h₀ cos ωt (h₀ = 0.05 c, so
// h₀/b = 0.1), k = ωc / 2U = 0.5 and 1; 40 steps per period, four periods, loads averaged
// (thrust) or Fourier-projected (lift) over the last period. The wake is a pure panel wake
// whose rows are convected with the free stream (linear theory's flat wake is replaced by the
// trailing-edge path, a second-order difference at these amplitudes).
//
// The comparison uses the sectional loads of the strip next to the symmetry plane, the most
// two-dimensional section. What is left of the difference is expected from:
// - finite span: the trailing (streamwise) vorticity of a wing of AR 12 induces an upwash /
//   downwash that lowers the circulatory lift a few per cent at the root at k = 0.5 (less at
//   k = 1, where the shed vorticity dominates the wake's induction), and slightly shifts the
//   phase;
// - thickness: a 6 % section raises the circulatory lift slope by roughly 5 % in 2-D and carries
//   the leading-edge suction as pressure on the rounded nose, which the panels resolve only
//   approximately (cosine spacing, 24 panels per surface);
// - the wake geometry and time discretisation: the first wake row is 0.3 U Δt long and the
//   shed vorticity lags by about half a step (≈ 4.5° at 40 steps per period).

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <numbers>
#include <vector>

#include "PanelTestMeshes.hpp"
#include "mantafsi/panel/PanelSolver.hpp"

namespace mantafsi::panel {
namespace {

using Complex = std::complex<double>;

// Theodorsen's function C(k) = H₁⁽²⁾(k) / (H₁⁽²⁾(k) + i H₀⁽²⁾(k)), H⁽²⁾ = J − iY.
Complex theodorsen(double k) {
    const Complex h1(std::cyl_bessel_j(1.0, k), -std::cyl_neumann(1.0, k));
    const Complex h0(std::cyl_bessel_j(0.0, k), -std::cyl_neumann(0.0, k));
    return h1 / (h1 + Complex(0.0, 1.0) * h0);
}

struct HeaveLoads {
    Complex lift;   // complex amplitude of the sectional C_l, C_l(t) = Re(Ĉ e^{iωt})
    double thrust;  // mean sectional C_t = −F̄x / (½ρU²c)
    double power;   // mean sectional C_p = −(F·v)‾ / (½ρU³c)
};

HeaveLoads simulateHeave(double k) {
    constexpr double kChord = 1.0, kSemiSpan = 6.0, kThickness = 0.06, kU = 1.0;
    constexpr double kH0 = 0.05;
    constexpr int kStepsPerPeriod = 40, kPeriods = 4;
    const auto mesh = testing::rectangularWing(kChord, kSemiSpan, kThickness, 24, 12, true);
    PanelOptions opt;
    PanelSolver solver(mesh, opt);
    const double omega = 2.0 * k * kU / kChord;
    const double period = 2.0 * std::numbers::pi / omega;
    const double dt = period / kStepsPerPeriod;
    const WakeVelocityFunction convect = [&](std::span<const Vec3> p, std::span<Vec3> u) {
        for (std::size_t q = 0; q < p.size(); ++q) {
            u[q] = {kU, 0.0, 0.0};
        }
    };
    // Root strip: the panels whose centroids lie in the first spanwise strip.
    const double stripWidth = kSemiSpan * std::sin(0.5 * std::numbers::pi / 12.0);
    const double q = 0.5 * opt.density * kU * kU;
    std::vector<Vec3> nodes = mesh.nodes;
    Complex lift = 0.0;
    double thrust = 0.0;
    double power = 0.0;
    for (int n = 1; n <= kStepsPerPeriod * kPeriods; ++n) {
        const double t = n * dt;
        const double h = kH0 * std::cos(omega * t);
        const double hdot = -kH0 * omega * std::sin(omega * t);
        for (std::size_t i = 0; i < nodes.size(); ++i) {
            nodes[i] = mesh.nodes[i] + Vec3{0.0, 0.0, h};
        }
        solver.setNodePositions(nodes);
        std::vector<Vec3> vb(static_cast<std::size_t>(solver.panelCount()), Vec3{0.0, 0.0, hdot});
        StepInput in;
        in.dt = dt;
        in.freeStream = {kU, 0.0, 0.0};
        in.panelVelocity = vb;
        const StepResult r = solver.solve(in);
        if (n > kStepsPerPeriod * (kPeriods - 1)) {
            Vec3 f{};
            double work = 0.0;
            for (int i = 0; i < solver.panelCount(); ++i) {
                if (solver.centroid(i).y < stripWidth) {
                    f += r.panelForce[i];
                    work -= dot(r.panelForce[i], vb[static_cast<std::size_t>(i)]);
                }
            }
            power += work / (q * kU * kChord * stripWidth) / kStepsPerPeriod;
            const double cl = f.z / (q * kChord * stripWidth);
            const double ct = -f.x / (q * kChord * stripWidth);
            // Rectangle rule over one period: exact for the harmonics of a periodic signal.
            lift += cl * std::exp(Complex(0.0, -omega * t)) * (2.0 / kStepsPerPeriod);
            thrust += ct / kStepsPerPeriod;
        }
        solver.acceptStep(r, dt, convect);
    }
    EXPECT_EQ(solver.factorizationCount(), 1) << "rigid heave must reuse the LU";
    return {lift, thrust, power};
}

void checkAgainstTheory(double k) {
    constexpr double kH0OverB = 0.1;
    const Complex C = theodorsen(k);
    const Complex i(0.0, 1.0);
    // Theodorsen for h = h₀ e^{iωt} (up): C_l = π k² h₀/b − 2π i k C(k) h₀/b.
    const Complex clTheory =
        std::numbers::pi * k * k * kH0OverB - 2.0 * std::numbers::pi * i * k * C * kH0OverB;
    // Garrick: C_t = π k² (h₀/b)² (F² + G²).
    const double ctTheory = std::numbers::pi * k * k * kH0OverB * kH0OverB * std::norm(C);
    const HeaveLoads sim = simulateHeave(k);
    const double ampRatio = std::abs(sim.lift) / std::abs(clTheory);
    const double phaseDeg = std::arg(sim.lift / clTheory) * 180.0 / std::numbers::pi;
    std::printf(
        "heave k = %.2f: C(k) = %.4f %+.4fi; |C_l| = %.5f (Theodorsen %.5f, ratio %.3f), "
        "phase error %.2f deg; mean C_t = %.6f (Garrick %.6f, ratio %.3f)\n",
        k, C.real(), C.imag(), std::abs(sim.lift), std::abs(clTheory), ampRatio, phaseDeg,
        sim.thrust, ctTheory, sim.thrust / ctTheory);
    // Garrick's mean input power: C_p = π k² (h₀/b)² F, so η = (F² + G²) / F.
    const double cpTheory = std::numbers::pi * k * k * kH0OverB * kH0OverB * C.real();
    std::printf(
        "heave k = %.2f: mean C_p = %.6f (Garrick %.6f, ratio %.3f), eta %.4f (Garrick %.4f)\n", k,
        sim.power, cpTheory, sim.power / cpTheory, sim.thrust / sim.power, ctTheory / cpTheory);
    // Issue 3, test 4 tolerances.
    constexpr double kLiftAmplitudeTolerance = 0.10;
    constexpr double kLiftPhaseToleranceDeg = 10.0;
    constexpr double kThrustTolerance = 0.15;
    EXPECT_NEAR(ampRatio, 1.0, kLiftAmplitudeTolerance);
    EXPECT_NEAR(phaseDeg, 0.0, kLiftPhaseToleranceDeg);
    EXPECT_NEAR(sim.thrust / ctTheory, 1.0, kThrustTolerance);
    // The power the wing puts into the flow, the denominator of every efficiency the coupled
    // runs report: measured 1.4 % (k = 0.5) and 2.5 % (k = 1) above Garrick.
    constexpr double kPowerTolerance = 0.05;
    EXPECT_NEAR(sim.power / cpTheory, 1.0, kPowerTolerance);
}

TEST(PanelSolver, HeavingWingAtReducedFrequencyHalfMatchesTheodorsenAndGarrick) {
    checkAgainstTheory(0.5);
}

TEST(PanelSolver, HeavingWingAtReducedFrequencyOneMatchesTheodorsenAndGarrick) {
    checkAgainstTheory(1.0);
}

}  // namespace
}  // namespace mantafsi::panel
