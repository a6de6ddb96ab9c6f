// Structural solver cost: time per HHT step and Newton iterations of the manta skeleton under a
// prescribed load history and of the validation plate under root heave, with the assembly and
// sparse-factorisation shares of each step.
#include <benchmark/benchmark.h>

#include <cmath>

#include "mantafsi/structure/MantaSkeleton.hpp"
#include "mantafsi/structure/ValidationPlate.hpp"

namespace mantafsi::structure {
namespace {

constexpr double kPi = 3.14159265358979323846;

void report(benchmark::State& state, long steps, long iterations, double assembly, double factor) {
    state.counters["newton_it_per_step"] = static_cast<double>(iterations) / steps;
    state.counters["assembly_ms_per_step"] = 1e3 * assembly / steps;
    state.counters["factor_ms_per_step"] = 1e3 * factor / steps;
}

// Baseline manta (SPEC 8.1), body free in z, alpha = -0.3, dt = 0.01 s (200 steps per cycle);
// loads: a travelling vertical pressure-like load of 5 N per fin node, in phase with the stroke.
void BM_MantaSkeletonStep(benchmark::State& state) {
    MantaSkeletonParams p;
    const double phi0 = 30.0 * kPi / 180.0, f = 0.5;
    p.phi = [=](double t) { return phi0 * std::sin(2.0 * kPi * f * t) / (1.0 + std::exp(-6.0 * f * t)); };
    p.bodyFreeInZ = true;
    MantaSkeleton m = buildMantaSkeleton(p);
    m.system.setIntegrator({});
    const double dt = 0.01;
    long k = 0, iterations = 0;
    double assembly = 0.0, factor = 0.0;
    for (auto _ : state) {
        ++k;
        const double t = k * dt;
        for (const auto& fin : m.fins)
            for (std::size_t i = 0; i < fin.nodes.size(); ++i)
                m.system.setNodalForce(fin.nodes[i], {0.0, 0.0, -5.0 * std::cos(2.0 * kPi * f * t + 0.1 * i)});
        const SolveReport r = m.system.step(t);
        iterations += r.iterations;
        assembly += r.assemblySeconds;
        factor += r.factorSeconds;
    }
    report(state, k, iterations, assembly, factor);
    state.counters["dofs"] = m.system.dofCount();
}
BENCHMARK(BM_MantaSkeletonStep)->Unit(benchmark::kMillisecond)->Iterations(200);

// Validation plate (SPEC 8.2/8.3): 2 x 8 shells (default) or finer, heave 17.5 mm at 1.74 Hz
// (started from rest with a (1 - cos) ramp), 100 steps per cycle.
void BM_ValidationPlateStep(benchmark::State& state) {
    ValidationPlateParams p;
    p.chordElements = static_cast<int>(state.range(0));
    p.spanElements = static_cast<int>(state.range(1));
    const double a = 0.0175, w = 2.0 * kPi * 1.74;
    p.heave = [=](double t) { return a * (1.0 - std::cos(w * t)); };
    ValidationPlate v = buildValidationPlate(p);
    v.system.setIntegrator({});
    const double dt = 1.0 / (1.74 * 100.0);
    long k = 0, iterations = 0;
    double assembly = 0.0, factor = 0.0;
    for (auto _ : state) {
        ++k;
        const SolveReport r = v.system.step(k * dt);
        iterations += r.iterations;
        assembly += r.assemblySeconds;
        factor += r.factorSeconds;
    }
    report(state, k, iterations, assembly, factor);
    state.counters["dofs"] = v.system.dofCount();
}
BENCHMARK(BM_ValidationPlateStep)->Args({2, 8})->Args({4, 12})->Unit(benchmark::kMillisecond)->Iterations(100);

// Coupling sub-iteration: re-taking the same step from the accepted state with new loads.
void BM_MantaSkeletonTrialRetake(benchmark::State& state) {
    MantaSkeletonParams p;
    p.phi = [](double t) { return 0.5 * std::sin(kPi * t) / (1.0 + std::exp(-3.0 * t)); };
    MantaSkeleton m = buildMantaSkeleton(p);
    m.system.setIntegrator({});
    m.system.step(0.01);
    long k = 0, iterations = 0;
    double assembly = 0.0, factor = 0.0;
    for (auto _ : state) {
        ++k;
        m.system.setNodalForce(m.tracked[3], {0.0, 0.0, 10.0 + 0.01 * (k % 7)});
        const SolveReport r = m.system.trialStep(0.02);
        iterations += r.iterations;
        assembly += r.assemblySeconds;
        factor += r.factorSeconds;
    }
    report(state, k, iterations, assembly, factor);
}
BENCHMARK(BM_MantaSkeletonTrialRetake)->Unit(benchmark::kMillisecond)->Iterations(100);

}  // namespace
}  // namespace mantafsi::structure

BENCHMARK_MAIN();
