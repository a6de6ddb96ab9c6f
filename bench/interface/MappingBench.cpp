// RBF mapping build and apply for the manta-bot baseline sizes (SPEC §5, §8.1): 80 structural
// interface points from a fin skeleton (beam offset points), 1200 fluid panel centroids.

#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "mantafsi/interface/BeamInterfacePoints.hpp"
#include "mantafsi/interface/FixedPointCoupling.hpp"
#include "mantafsi/interface/RbfMapping.hpp"

namespace {

using namespace mantafsi;
using namespace mantafsi::coupling;

struct Setup {
    BeamInterfacePoints layout;
    std::vector<Vec3> fluid;
    Setup() {
        std::vector<NodeFrame> nodes;
        std::vector<int> beam;
        for (int i = 0; i <= 40; ++i) {  // spanwise spar, 0.6 m
            nodes.push_back({{0.0, 0.015 * i, 0.0}, {1.0, 0.0, 0.0}, {0.0, 0.0, 1.0}});
            beam.push_back(0);
        }
        for (int r = 0; r < 4; ++r) {  // four chordwise ribs
            for (int i = 0; i <= 12; ++i) {
                nodes.push_back({{-0.15 + 0.025 * i, 0.1 + 0.12 * r, 0.0}, {0.0, 1.0, 0.0},
                                 {0.0, 0.0, 1.0}});
                beam.push_back(1 + r);
            }
        }
        BeamPointOptions o;
        o.targetPointCount = 80;
        o.offsetY = 0.02;
        o.offsetZ = 0.005;
        layout = makeBeamInterfacePoints(nodes, beam, o);
        std::mt19937 gen(1);
        std::uniform_real_distribution<double> u(0.0, 1.0);
        for (int i = 0; i < 1200; ++i) {  // both sides of a thin fin
            fluid.push_back({-0.15 + 0.3 * u(gen), 0.6 * u(gen), i % 2 == 0 ? 0.004 : -0.004});
        }
    }
};

const Setup& setup() {
    static const Setup s;
    return s;
}

void buildMapping(benchmark::State& state) {
    const Setup& s = setup();
    for (auto _ : state) {
        RbfMapping map(s.layout.points, s.fluid);
        benchmark::DoNotOptimize(map.supportRadius());
    }
    state.counters["sources"] = static_cast<double>(s.layout.points.size());
    state.counters["targets"] = static_cast<double>(s.fluid.size());
}
BENCHMARK(buildMapping)->Unit(benchmark::kMillisecond);

void applyConsistent(benchmark::State& state) {
    const Setup& s = setup();
    const RbfMapping map(s.layout.points, s.fluid);
    const std::vector<Vec3> x(s.layout.points.size(), Vec3{1e-3, 2e-3, 3e-3});
    for (auto _ : state) {
        benchmark::DoNotOptimize(map.mapConsistent(x));
    }
}
BENCHMARK(applyConsistent)->Unit(benchmark::kMicrosecond);

void applyConservative(benchmark::State& state) {
    const Setup& s = setup();
    const RbfMapping map(s.layout.points, s.fluid);
    const std::vector<Vec3> f(s.fluid.size(), Vec3{1.0, -2.0, 0.5});
    for (auto _ : state) {
        benchmark::DoNotOptimize(map.mapConservative(f));
    }
}
BENCHMARK(applyConservative)->Unit(benchmark::kMicrosecond);

// One IQN-ILS update on the 240-entry interface vector with 8 reused steps of columns.
void iqnIlsIterate(benchmark::State& state) {
    const int n = 240;
    CouplingSettings cfg;
    cfg.scheme = CouplingScheme::IqnIls;
    cfg.maxIterations = 1000000;
    cfg.absoluteTolerance = 0.0;
    cfg.relativeTolerance = 0.0;
    cfg.divergenceRatio = 0.0;
    FixedPointCoupling c(n, cfg);
    std::mt19937 gen(3);
    std::normal_distribution<double> normal(0.0, 1.0);
    std::vector<double> d = c.beginStep(0);
    std::vector<double> dt(n);
    for (auto _ : state) {
        for (auto& v : dt) {
            v = normal(gen);
        }
        d = c.iterate(d, dt);
    }
}
BENCHMARK(iqnIlsIterate)->Iterations(40)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
