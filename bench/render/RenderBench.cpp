// Render time of a baseline-sized snapshot (SPEC §8.1: 1200 panels; a 2·10⁴-particle wake;
// a Q grid around the wake) at 1024 × 768, each layer alone and all combined.
// Goal (issue 7): under 2 s on one core. For the one-core figure run with LP_NUM_THREADS=0
// (llvmpipe rasterises in the calling thread) and taskset -c 0; CPU time is that of the
// whole process (all threads), so it is the one-core cost even on a loaded machine.
// Set MANTAFSI_BENCH_PNG_DIR to also write the pictures, the snapshot file and the VTK files there.

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "mantafsi/render/MarchingCubes.hpp"
#include "mantafsi/render/Renderer.hpp"
#include "mantafsi/render/SnapshotFile.hpp"
#include "mantafsi/render/VtkWriter.hpp"
#include "mantafsi/snapshot/NarrowBandSampler.hpp"

namespace {

using namespace mantafsi;
using render::RenderOptions;

constexpr double kPi = std::numbers::pi;

// The manta planform of SPEC §8.1 (root chord c = 1.6 m, semi-span b = 1.6 m) with
// symmetric NACA sections (22 % at the root, 16 % at the junction η = 0.176, 8 % at the tip),
// N_x = 15 chordwise panels per surface (cosine spacing), N_y = 40 spanwise: 1200 panels.
// The fins are rotated 20° up about the x axis at the junction, as in mid-upstroke.
snapshot::SurfaceField body() {
    snapshot::SurfaceField s;
    constexpr int kNx = 15, kNy = 40, kAround = 2 * kNx;
    constexpr double c = 1.6, b = 1.6, kJunction = 0.176, kPhi = 20.0 * kPi / 180.0;
    auto xLE = [](double e) {
        return e < 0.176 ? 3.62023 * e * e + 0.23784 * e
                         : 0.332543 * e * e + 0.329804 * e + 0.085654;
    };
    auto xTE = [](double e) {
        return e < 0.176 ? -1.451844 * e * e + 0.050979 * e + 1.0
                         : 0.696544 * e * e - 1.036369 * e + 1.124825;
    };
    auto thickness = [](double e) {
        return e < 0.176 ? 0.22 - (0.22 - 0.16) * e / 0.176
                         : 0.16 - (0.16 - 0.08) * (e - 0.176) / (1.0 - 0.176);
    };
    for (int j = 0; j <= kNy; ++j) {
        const double y = -b + 2.0 * b * j / kNy;
        const double e = std::min(std::abs(y) / b, 0.999);
        const double le = c * xLE(e), chord = c * (xTE(e) - xLE(e)), t = thickness(e);
        for (int i = 0; i < kAround; ++i) {
            // i = 0 … kNx − 1 lower surface TE → LE, then upper surface LE → TE.
            const bool upper = i >= kNx;
            const int k = upper ? i - kNx : kNx - i;
            const double xc = 0.5 * (1.0 - std::cos(kPi * k / kNx));
            const double yt = 5.0 * t *
                              (0.2969 * std::sqrt(xc) - 0.1260 * xc - 0.3516 * xc * xc +
                               0.2843 * xc * xc * xc - 0.1036 * xc * xc * xc * xc);
            Vec3 p{le + chord * xc, y, (upper ? 1.0 : -1.0) * yt * chord};
            Vec3 d;
            const double yr = kJunction * b;
            if (std::abs(y) > yr) {
                // Rotate the fin about the x axis through the junction.
                const double side = y > 0 ? 1.0 : -1.0, ly = std::abs(y) - yr;
                const Vec3 q{p.x, side * (yr + ly * std::cos(kPhi) - p.z * std::sin(kPhi)),
                             ly * std::sin(kPhi) + p.z * std::cos(kPhi)};
                d = q - p;
                p = q;
            }
            s.nodes.push_back(p);
            s.displacement.push_back(d);
        }
    }
    for (int j = 0; j < kNy; ++j) {
        for (int i = 0; i < kAround; ++i) {
            const int a = j * kAround + i, n = j * kAround + (i + 1) % kAround;
            s.panels.push_back({a, n, n + kAround, a + kAround});
            const bool upper = i >= kNx;
            const double xc =
                0.5 * (1.0 - std::cos(kPi * (upper ? i - kNx + 0.5 : kNx - i - 0.5) / kNx));
            // Suction peak behind the leading edge on the upper side, stagnation at the nose.
            s.cp.push_back(upper ? 1.0 - 2.2 * std::exp(-xc / 0.15) - 0.5 * (1.0 - xc) +
                                       0.6 * std::exp(-xc / 0.01)
                                 : 0.3 * (1.0 - xc) + 0.6 * std::exp(-xc / 0.01) - 0.2);
        }
    }
    return s;
}

// The wake: two chains of tilted vortex rings behind the fins, 12 rings each, 834 particles a
// ring (≈ 2·10⁴ particles), core 0.06 m.
struct Ring {
    Vec3 centre, normal;
    double radius;
};

std::vector<Ring> rings() {
    std::vector<Ring> r;
    for (int side : {-1, 1}) {
        for (int k = 0; k < 12; ++k) {
            const double x = 2.0 + 0.6 * k;
            const double tilt = 0.6 * std::sin(2.0 * kPi * k / 6.0);
            r.push_back({{x, side * 0.9, 0.35 * std::sin(2.0 * kPi * k / 6.0 + 1.0)},
                         normalized(Vec3{std::cos(tilt), 0.0, std::sin(tilt)}),
                         0.45 + 0.02 * k});
        }
    }
    return r;
}

constexpr double kCore = 0.06;

snapshot::ParticleField particles(const std::vector<Ring>& rs) {
    snapshot::ParticleField p;
    constexpr int kPerRing = 834;
    for (const Ring& r : rs) {
        const Vec3 e1 = normalized(cross(r.normal, {0.0, 0.0, 1.0}));
        const Vec3 e2 = cross(r.normal, e1);
        for (int i = 0; i < kPerRing; ++i) {
            // Several particles across the core, spread on a small disc around the centre line.
            const double ph = 2.0 * kPi * i / kPerRing;
            const double off = kCore * 0.8 * std::sin(7.0 * ph * 13.0);
            const Vec3 radial = std::cos(ph) * e1 + std::sin(ph) * e2;
            const Vec3 tangent = cross(r.normal, radial);
            p.position.push_back(r.centre + (r.radius + off) * radial + 0.5 * off * r.normal);
            p.alpha.push_back(2.0 * kPi * r.radius / kPerRing * 0.5 * tangent);
            p.coreRadius.push_back(kCore);
            p.vorticityMagnitude.push_back(20.0 * std::exp(-off * off / (kCore * kCore)) *
                                           (0.5 + 0.5 * std::cos(ph)));
        }
    }
    return p;
}

// Gradient of a tube of local rigid rotation about each ring's centre line (rate
// Ω = 4 exp(−d²/c²), c = 2 ε), standing in for the fluid solver's gradient.
snapshot::VelocityGradientFn ringGradient(const std::vector<Ring>& rs) {
    return [rs](std::span<const Vec3> pts, std::span<double> g) {
        for (std::size_t i = 0; i < pts.size(); ++i) {
            double best = 1e300;
            Vec3 t;
            for (const Ring& r : rs) {
                const Vec3 v = pts[i] - r.centre;
                const double a = dot(v, r.normal);
                const Vec3 radial = v - a * r.normal;
                const double rho = std::max(norm(radial), 1e-12);
                const double d2 = a * a + (rho - r.radius) * (rho - r.radius);
                if (d2 < best) {
                    best = d2;
                    t = cross(r.normal, radial / rho);
                }
            }
            const double om = 4.0 * std::exp(-best / (4.0 * kCore * kCore));
            const double W[9] = {0, -t.z, t.y, t.z, 0, -t.x, -t.y, t.x, 0};
            for (int k = 0; k < 9; ++k)
                g[9 * i + k] = om * W[k];
        }
    };
}

const snapshot::Snapshot& baseline() {
    static const snapshot::Snapshot s = [] {
        snapshot::Snapshot snap;
        snap.caseName = "baseline (synthetic)";
        snap.time = 3.5;
        snap.surface = body();
        const auto rs = rings();
        snap.particles = particles(rs);
        snap.grid = snapshot::sampleQCriterion(snap.particles, ringGradient(rs), {.spacing = 0.03});
        return snap;
    }();
    return s;
}

void run(benchmark::State& state, unsigned layers) {
    const auto& snap = baseline();
    RenderOptions o;
    o.width = 1024;
    o.height = 768;
    o.layers = layers;
    o.supersample = static_cast<int>(state.range(0));
    o.slice.normalAxis = 1;
    o.slice.position = 0.9;
    for (auto _ : state) {
        benchmark::DoNotOptimize(render::renderSnapshot(snap, o));
    }
    state.counters["panels"] = static_cast<double>(snap.surface.panelCount());
    state.counters["particles"] = static_cast<double>(snap.particles.particleCount());
}

void BM_RenderSurface(benchmark::State& s) {
    run(s, render::kLayerSurface);
}
void BM_RenderParticles(benchmark::State& s) {
    run(s, render::kLayerParticles);
}
void BM_RenderQ(benchmark::State& s) {
    run(s, render::kLayerQ);
}
void BM_RenderSlice(benchmark::State& s) {
    run(s, render::kLayerSlice);
}
void BM_RenderCombined(benchmark::State& s) {
    run(s, render::kLayerSurface | render::kLayerParticles | render::kLayerQ);
}

BENCHMARK(BM_RenderSurface)->Arg(1)->Arg(2)->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderParticles)
    ->Arg(1)
    ->Arg(2)
    ->MeasureProcessCPUTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderQ)->Arg(1)->Arg(2)->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderSlice)->Arg(1)->Arg(2)->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderCombined)
    ->Arg(1)
    ->Arg(2)
    ->MeasureProcessCPUTime()
    ->Unit(benchmark::kMillisecond);

void BM_SampleQNarrowBand(benchmark::State& state) {
    const auto rs = rings();
    const auto p = particles(rs);
    const auto grad = ringGradient(rs);
    std::size_t active = 0, total = 0;
    for (auto _ : state) {
        const auto band = snapshot::planNarrowBand(p, {.spacing = 0.03});
        active = band.activePointCount();
        total = band.grid.pointCount();
        benchmark::DoNotOptimize(snapshot::sampleNarrowBand(band, grad));
    }
    state.counters["active_points"] = static_cast<double>(active);
    state.counters["grid_points"] = static_cast<double>(total);
}
BENCHMARK(BM_SampleQNarrowBand)->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);

void BM_ExtractQIsosurface(benchmark::State& state) {
    const auto& snap = baseline();
    std::size_t tris = 0;
    for (auto _ : state) {
        const auto m = render::extractIsosurface(render::qView(*snap.grid), 1.0);
        tris = m.triangles.size();
        benchmark::DoNotOptimize(m);
    }
    state.counters["triangles"] = static_cast<double>(tris);
}
BENCHMARK(BM_ExtractQIsosurface)->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    if (const char* dir = std::getenv("MANTAFSI_BENCH_PNG_DIR")) {
        const std::filesystem::path out(dir);
        render::writeSnapshotFile(out / "baseline.mfsnap", baseline());
        std::ofstream pvd(out / "baseline.pvd");
        render::writePvd(pvd, render::writeVtkFiles(baseline(), out, "baseline"));
        RenderOptions o;
        o.layers = render::kLayerSurface;
        for (auto [name, view] : {std::pair{"top", render::ViewPreset::Top},
                                  std::pair{"side", render::ViewPreset::Side},
                                  std::pair{"back", render::ViewPreset::Back}}) {
            o.view = view;
            render::renderSnapshotFile(out / "baseline.mfsnap",
                                       out / (std::string("baseline_surface_") + name + ".png"), o);
        }
        o.view = render::ViewPreset::Iso;
        o.layers = render::kLayerSurface | render::kLayerParticles | render::kLayerQ;
        render::writePng(render::renderSnapshot(baseline(), o),
                         std::filesystem::path(dir) / "baseline_combined.png");
        for (auto [name, layers] :
             {std::pair{"surface", render::kLayerSurface},
              std::pair{"particles", render::kLayerParticles}, std::pair{"q", render::kLayerQ},
              std::pair{"slice", render::kLayerSlice}}) {
            o.layers = layers;
            o.slice.position = 0.9;
            render::writePng(
                render::renderSnapshot(baseline(), o),
                std::filesystem::path(dir) / (std::string("baseline_") + name + ".png"));
        }
    }
    if (const char* dir = std::getenv("MANTAFSI_BENCH_PNG_DIR")) {
        // The slice evaluated from the particles alone (no sampled grid).
        snapshot::Snapshot particlesOnly = baseline();
        particlesOnly.grid.reset();
        RenderOptions o;
        o.layers = render::kLayerSlice | render::kLayerSurface;
        o.slice.position = 0.9;
        render::writePng(render::renderSnapshot(particlesOnly, o),
                         std::filesystem::path(dir) / "baseline_slice_from_particles.png");
    }
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
