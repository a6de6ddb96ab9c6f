// Benchmarks of the vortex-particle kernels (issue 3): direct-kernel throughput and fast summation.
// Run: OMP_NUM_THREADS=1 build/h-vortex/bench/vortex/vortex_bench --benchmark_filter=Direct
#include <benchmark/benchmark.h>
#include <omp.h>

#include <cmath>
#include <random>
#include <string>

#include "mantafsi/vortex/FastSummation.hpp"

namespace mantafsi::vortex {
namespace {

/// Uniform cube [-1,1]^3 with cores eps = `overlap` mean spacings (1.5: overlapping, as in a real
/// wake).
ParticleSet cube(std::size_t n, unsigned seed, Real overlap = 1.5) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<Real> u(-1.0, 1.0);
    const Real eps = overlap * 2.0 / std::cbrt(static_cast<Real>(n));
    ParticleSet p;
    p.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
        p.add({u(rng), u(rng), u(rng)}, {u(rng) * 1e-4, u(rng) * 1e-4, u(rng) * 1e-4}, eps);
    }
    return p;
}

/// Wake-like sheet: a wavy, rolled-up band z = 0.1 sin(2 pi x) + small thickness, [0,4] x [-1,1],
/// strengths mostly along y (shed spanwise vorticity), cores 1.5 sheet spacings.
ParticleSet sheet(std::size_t n, unsigned seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<Real> u(0.0, 1.0);
    const Real h = std::sqrt(8.0 / static_cast<Real>(n));
    ParticleSet p;
    p.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
        const Real x = 4.0 * u(rng);
        const Real y = 2.0 * u(rng) - 1.0;
        const Real z = 0.1 * std::sin(2.0 * M_PI * x) + 0.2 * h * (u(rng) - 0.5);
        p.add({x, y, z}, {0.1 * h * h * (u(rng) - 0.5), h * h * (1.0 + 0.2 * u(rng)), 0.0},
              1.5 * h);
    }
    return p;
}

void BM_DirectVelocityGradient(benchmark::State& state) {
    const auto n = static_cast<std::size_t>(state.range(0));
    omp_set_num_threads(static_cast<int>(state.range(1)));
    const ParticleSet p = cube(n, 1);
    const FieldRequest req{true, true, false};
    FieldSamples out;
    for (auto _ : state) {
        out.reset(n, req);
        addDirect(p.sources(), p.points(), req, out);
        benchmark::DoNotOptimize(out.velocity[0].data());
    }
    const double pairs = static_cast<double>(n) * static_cast<double>(n);
    // Rate per process-CPU second = per core (robust on a shared, oversubscribed machine).
    state.counters["pairs_per_core_s"] = benchmark::Counter(
        pairs * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DirectVelocityGradient)
    ->Args({4000, 1})
    ->Args({4000, 2})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime();

/// Times one fast velocity + gradient evaluation of the particles on themselves and reports the
/// sampled errors (of one more evaluation, untimed: its check sums 200 targets directly) and tree
/// statistics as counters.
void measure(benchmark::State& state, const ParticleSet& p, FastSummationOptions opt) {
    FastSummation fmm(opt);
    const FieldRequest req{true, true, false};
    FieldSamples out;
    for (auto _ : state) {
        out.reset(p.size(), req);
        fmm.evaluateSelf(p, req, out, 0.0, nullptr, nullptr, nullptr);
        benchmark::DoNotOptimize(out.velocity[0].data());
    }
    opt.errorSampleCount = 200;
    FastSummation sampled(opt);
    out.reset(p.size(), req);
    sampled.evaluateSelf(p, req, out, 0.0, nullptr, nullptr, nullptr);
    state.counters["vel_err"] = sampled.stats().sampledVelocityError;
    state.counters["grad_err"] = sampled.stats().sampledGradientError;
    state.counters["m2l"] = static_cast<double>(fmm.stats().m2lCount);
    state.counters["near_pairs"] = fmm.stats().nearPairs;
}

void fast(benchmark::State& state, bool wake) {
    const auto n = static_cast<std::size_t>(state.range(0));
    omp_set_num_threads(static_cast<int>(state.range(1)));
    measure(state, wake ? sheet(n, 2) : cube(n, 2), {});
}

void BM_FastCube(benchmark::State& state) {
    fast(state, false);
}
void BM_FastWake(benchmark::State& state) {
    fast(state, true);
}
/// Cost against accuracy on one core: args {N, wake?, order p, -log10 regularisation tolerance,
/// leaf size}; the counters give the sampled errors, so the cheapest setting meeting 1e-4 shows.
void BM_FastSettings(benchmark::State& state) {
    FastSummationOptions opt;
    opt.order = static_cast<int>(state.range(2));
    opt.regularisationTolerance = std::pow(10.0, -static_cast<double>(state.range(3)));
    opt.leafSize = static_cast<int>(state.range(4));
    const bool wake = state.range(1) != 0;
    state.SetLabel(wake ? "wake" : "cube");
    omp_set_num_threads(1);
    const auto n = static_cast<std::size_t>(state.range(0));
    measure(state, wake ? sheet(n, 2) : cube(n, 2), opt);
}
BENCHMARK(BM_FastSettings)
    ->ArgsProduct({{100000}, {0, 1}, {6, 7, 9}, {4, 6}, {64}})
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1);

/// The cube's cost against the cores' overlap (args {N, 100 x cores in mean spacings}): the near
/// field holds (5.55 eps)^3 4 pi / 3 neighbours a particle, so its cost grows as the overlap cubed.
/// Cores of 0.25 spacings are the singular limit: their 5.55-core radius (1.4 spacings) lies
/// inside the leaves' own neighbourhood, so what is left is the tree's near field and the
/// translations, the work of a singular FMM on the same points.
void BM_FastCubeOverlap(benchmark::State& state) {
    omp_set_num_threads(1);
    const auto n = static_cast<std::size_t>(state.range(0));
    measure(state, cube(n, 2, static_cast<Real>(state.range(1)) / 100.0), {});
}
BENCHMARK(BM_FastCubeOverlap)
    ->ArgsProduct({{100000}, {25, 100, 125, 150}})
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1);

/// Near field in single against double precision (args {N, wake?, single?}), one core.
void BM_FastNearFieldPrecision(benchmark::State& state) {
    FastSummationOptions opt;
    opt.singlePrecisionNearField = state.range(2) != 0;
    const bool wake = state.range(1) != 0;
    state.SetLabel(std::string(wake ? "wake" : "cube") +
                   (opt.singlePrecisionNearField ? ", float" : ", double"));
    omp_set_num_threads(1);
    const auto n = static_cast<std::size_t>(state.range(0));
    measure(state, wake ? sheet(n, 2) : cube(n, 2), opt);
}
BENCHMARK(BM_FastNearFieldPrecision)
    ->ArgsProduct({{100000}, {0, 1}, {0, 1}})
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1);

/// Direct against fast summation at small N (args {N, wake?, fast?}), one core: where the
/// direct sum stops being cheaper (FastSummationOptions::directBelowPairs).
void BM_BreakEven(benchmark::State& state) {
    const auto n = static_cast<std::size_t>(state.range(0));
    const bool wake = state.range(1) != 0;
    const bool fast = state.range(2) != 0;
    state.SetLabel(std::string(wake ? "wake" : "cube") + (fast ? ", fast" : ", direct"));
    omp_set_num_threads(1);
    FastSummationOptions opt;
    opt.directBelowPairs = fast ? 0.0 : 1e300;
    measure(state, wake ? sheet(n, 2) : cube(n, 2), opt);
}
BENCHMARK(BM_BreakEven)
    ->ArgsProduct({{250, 500, 1000, 2000, 4000}, {0, 1}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

BENCHMARK(BM_FastCube)
    ->Args({10000, 1})
    ->Args({100000, 1})
    ->Args({100000, 2})
    ->Args({1000000, 1})
    ->Args({1000000, 2})
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1);
BENCHMARK(BM_FastWake)
    ->Args({10000, 1})
    ->Args({100000, 1})
    ->Args({100000, 2})
    ->Args({1000000, 1})
    ->Args({1000000, 2})
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1);

}  // namespace
}  // namespace mantafsi::vortex

BENCHMARK_MAIN();
