// Panel-solve timings (issue 3): assembly, LU factorisation and re-solve for closed bodies of
// 1200 and 5000 panels, plus a deformed-body GMRES solve preconditioned by the old LU; and the
// solved panels' velocity + gradient at wake-like points near the surface (what the particles
// need every stage of a coupled run).
// Run: OMP_NUM_THREADS=<n> build/<dir>/bench/panel/mantafsi_panel_bench

#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "PanelTestMeshes.hpp"
#include "mantafsi/panel/PanelField.hpp"
#include "mantafsi/panel/PanelSolver.hpp"

namespace mantafsi::panel {
namespace {

// Ellipsoid meshes of exactly 1200 (30 × 40) and 5000 (50 × 100) panels, no symmetry.
geometry::SurfaceMesh benchMesh(int panels) {
    return panels == 1200 ? testing::ellipsoid(1.5, 1.0, 0.6, 30, 40)
                          : testing::ellipsoid(1.5, 1.0, 0.6, 50, 100);
}

StepInput uniformFlow() {
    StepInput in;
    in.freeStream = {1.0, 0.0, 0.1};
    return in;
}

PanelOptions steadyOptions() {
    PanelOptions opt;
    opt.steady = true;
    return opt;
}

// First solve: assembly + factorisation + solve; counters split the stages.
void BM_FirstSolve(benchmark::State& state) {
    const auto mesh = benchMesh(static_cast<int>(state.range(0)));
    double assembly = 0.0, factor = 0.0, total = 0.0;
    for (auto _ : state) {
        PanelSolver solver(mesh, steadyOptions());
        const StepResult r = solver.solve(uniformFlow());
        benchmark::DoNotOptimize(r.mu.data());
        assembly += r.assemblySeconds;
        factor += r.factorSeconds;
        total += r.totalSeconds;
    }
    const auto n = static_cast<double>(state.iterations());
    state.counters["assembly_s"] = assembly / n;
    state.counters["factor_s"] = factor / n;
    state.counters["solve_total_s"] = total / n;
}

// Re-solve while the body moves rigidly: new right-hand side, LU reused, pressures and forces.
void BM_RigidResolve(benchmark::State& state) {
    const auto mesh = benchMesh(static_cast<int>(state.range(0)));
    PanelSolver solver(mesh, steadyOptions());
    solver.solve(uniformFlow());
    std::vector<Vec3> nodes = mesh.nodes;
    double dz = 0.0;
    for (auto _ : state) {
        dz += 1e-3;
        for (std::size_t k = 0; k < nodes.size(); ++k) {
            nodes[k] = mesh.nodes[k] + Vec3{0.0, 0.0, dz};
        }
        solver.setNodePositions(nodes);
        const StepResult r = solver.solve(uniformFlow());
        benchmark::DoNotOptimize(r.mu.data());
    }
    state.counters["factorizations"] = solver.factorizationCount();
}

// Deformed body: re-assembly + GMRES preconditioned by the previous LU (no refactorisation).
void BM_DeformedGmresSolve(benchmark::State& state) {
    const auto mesh = benchMesh(static_cast<int>(state.range(0)));
    PanelSolver solver(mesh, steadyOptions());
    solver.solve(uniformFlow());
    std::vector<Vec3> nodes = mesh.nodes;
    int iterations = 0;
    int calls = 0;
    double assembly = 0.0;
    for (auto _ : state) {
        const double amp = 0.002 * ((calls % 2) ? 1.0 : -1.0);
        for (std::size_t k = 0; k < nodes.size(); ++k) {
            const Vec3& p = mesh.nodes[k];
            nodes[k] = p + Vec3{0.0, 0.0, amp * p.y * p.y};
        }
        solver.setNodePositions(nodes);
        const StepResult r = solver.solve(uniformFlow());
        benchmark::DoNotOptimize(r.mu.data());
        iterations += r.gmresIterations;
        assembly += r.assemblySeconds;
        ++calls;
    }
    state.counters["gmres_iterations"] = static_cast<double>(iterations) / calls;
    state.counters["assembly_s"] = assembly / calls;
    state.counters["factorizations"] = solver.factorizationCount();
}

// Velocity + gradient of the solved 1200-panel body at 4000 points 2-30 % of the semi-axes off
// its surface: most panels are within the exact formulas' reach of the nearest points.
void BM_FieldNearSurface(benchmark::State& state) {
    const auto mesh = benchMesh(1200);
    PanelSolver solver(mesh, steadyOptions());
    solver.solve(uniformFlow());
    const PanelField field = solver.field();
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<Real> u(-1.0, 1.0);
    std::uniform_real_distribution<Real> lift(1.02, 1.3);
    std::vector<Vec3> points;
    while (points.size() < 4000) {
        const Vec3 d{u(rng), u(rng), u(rng)};
        const Real r = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
        if (r > 1.0 || r < 1e-3) {
            continue;
        }
        const Real s = lift(rng) / r;
        points.push_back({1.5 * d.x * s, 1.0 * d.y * s, 0.6 * d.z * s});
    }
    std::vector<Vec3> velocity(points.size());
    std::vector<VelocityGradient> gradient(points.size());
    for (auto _ : state) {
        field.velocityGradient(points, velocity, gradient);
        benchmark::DoNotOptimize(gradient.data());
    }
    state.counters["points_per_s"] = benchmark::Counter(
        static_cast<double>(points.size() * state.iterations()), benchmark::Counter::kIsRate);
}

BENCHMARK(BM_FirstSolve)->Arg(1200)->Arg(5000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RigidResolve)->Arg(1200)->Arg(5000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DeformedGmresSolve)
    ->Arg(1200)
    ->Arg(5000)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_FieldNearSurface)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

}  // namespace
}  // namespace mantafsi::panel

BENCHMARK_MAIN();
