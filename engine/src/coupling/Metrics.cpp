#include "mantafsi/coupling/Metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Dense>

namespace mantafsi::coupling {

Harmonic fitHarmonic(const std::vector<double>& t, const std::vector<double>& v, double frequency, double t0, double t1) {
    const double omega = 2.0 * M_PI * frequency;
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    int count = 0;
    for (std::size_t i = 0; i < t.size(); ++i) {
        if (t[i] < t0 - 1e-12 || t[i] > t1 + 1e-12) continue;
        const Eigen::Vector3d row(1.0, std::cos(omega * t[i]), std::sin(omega * t[i]));
        A += row * row.transpose();
        b += row * v[i];
        ++count;
    }
    if (count < 3) return {};
    const Eigen::Vector3d x = A.ldlt().solve(b);
    return {x(0), std::hypot(x(1), x(2)), std::atan2(x(2), x(1))};
}

double timeAverage(const std::vector<double>& t, const std::vector<double>& v, double t0, double t1) {
    double integral = 0.0;
    double span = 0.0;
    double prevT = 0.0, prevV = 0.0;
    bool have = false;
    for (std::size_t i = 0; i < t.size(); ++i) {
        if (t[i] < t0 - 1e-12 || t[i] > t1 + 1e-12) continue;
        if (have) {
            integral += 0.5 * (v[i] + prevV) * (t[i] - prevT);
            span += t[i] - prevT;
        }
        prevT = t[i];
        prevV = v[i];
        have = true;
    }
    return span > 0.0 ? integral / span : (have ? prevV : 0.0);
}

namespace {

double wrapDeg(double rad) {
    double d = rad * 180.0 / M_PI;
    while (d > 180.0) d -= 360.0;
    while (d <= -180.0) d += 360.0;
    return d;
}

CycleAverages averages(const std::vector<StepRecord>& s, const RunReference& ref, double t0, double t1, int cycles) {
    std::vector<double> t, fx, fy, fz, p, pm, vx, vy, vz;
    for (const auto& r : s) {
        t.push_back(r.time);
        fx.push_back(r.force.x);
        fy.push_back(r.force.y);
        fz.push_back(r.force.z);
        p.push_back(r.inputPower);
        pm.push_back(r.motorPower);
        vx.push_back(r.forceBelowVapour.x);
        vy.push_back(r.forceBelowVapour.y);
        vz.push_back(r.forceBelowVapour.z);
    }
    CycleAverages a;
    a.t0 = t0;
    a.t1 = t1;
    a.cycles = cycles;
    a.meanForce = {timeAverage(t, fx, t0, t1), timeAverage(t, fy, t0, t1), timeAverage(t, fz, t0, t1)};
    const double q = 0.5 * ref.density * ref.speed * ref.speed;
    a.thrustCoefficient = -a.meanForce.x / (q * ref.meanChord * ref.span);
    a.meanForceBelowVapour = {timeAverage(t, vx, t0, t1), timeAverage(t, vy, t0, t1), timeAverage(t, vz, t0, t1)};
    a.meanInputPower = timeAverage(t, p, t0, t1);
    a.meanMotorPower = timeAverage(t, pm, t0, t1);
    if (ref.driven && a.meanInputPower > 0.0) a.efficiency = -a.meanForce.x * ref.speed / a.meanInputPower;
    return a;
}

// The recorded time nearest the end of whole cycle k (time steps need not divide the period).
double cycleBoundary(const std::vector<StepRecord>& s, double period, int k) {
    double best = 0.0;
    for (const auto& r : s)
        if (std::abs(r.time - k * period) < std::abs(best - k * period)) best = r.time;
    return best;
}

}  // namespace

std::optional<CycleAverages> wholeCycle(const std::vector<StepRecord>& s, const RunReference& ref, int cycle) {
    if (cycle < 1 || s.size() < 2 || ref.frequency <= 0.0) return std::nullopt;
    const double period = 1.0 / ref.frequency;
    const double dt = s[1].time - s[0].time;
    if (s.back().time < cycle * period - 0.5 * dt) return std::nullopt;
    return averages(s, ref, cycleBoundary(s, period, cycle - 1), cycleBoundary(s, period, cycle), 1);
}

std::optional<std::string> energyBalanceViolation(const CycleAverages& a, const RunReference& ref) {
    if (!ref.driven) return std::nullopt;
    const double useful = -a.meanForce.x * ref.speed;  // T̄ U, W
    const double powerScale = 0.5 * ref.density * ref.speed * ref.speed * ref.speed * ref.meanChord * ref.span;
    if (useful <= 0.0 || useful - kMaxCycleEfficiency * a.meanInputPower <= 1e-3 * powerScale) return std::nullopt;
    std::ostringstream os;
    os << "the cycle from t = " << a.t0 << " to " << a.t1 << " s gave thrust (C_T " << a.thrustCoefficient << ", useful power "
       << useful << " W) with a mean input power of " << a.meanInputPower << " W";
    if (a.meanInputPower > 0.0) os << ", an efficiency of " << useful / a.meanInputPower;
    os << ": a periodic flapping cycle cannot put out more power than it takes in (η ≤ 1), so the forces or the surface's "
          "motion are wrong (e.g. a surface that does not follow its skeleton)";
    return os.str();
}

std::optional<Periodicity> periodicity(const std::vector<StepRecord>& s, const RunReference& ref, int cycles) {
    if (cycles < 2 || s.size() < 2 || ref.frequency <= 0.0) return std::nullopt;
    const double period = 1.0 / ref.frequency;
    const double dt = s[1].time - s[0].time;
    const auto at = [&](int k) { return cycleBoundary(s, period, k); };
    if (s.back().time < cycles * period - 0.5 * dt) return std::nullopt;
    const CycleAverages before = averages(s, ref, at(cycles - 2), at(cycles - 1), 1);
    const CycleAverages last = averages(s, ref, at(cycles - 1), at(cycles), 1);
    const auto change = [](double was, double now) {
        return now != 0.0 ? std::abs(now - was) / std::abs(now) : std::numeric_limits<double>::infinity();
    };
    Periodicity p;
    p.cycles = cycles;
    p.thrustChange = change(before.thrustCoefficient, last.thrustCoefficient);
    p.powerChange = change(before.meanInputPower, last.meanInputPower);
    return p;
}

std::optional<Steadiness> steadiness(const std::vector<StepRecord>& s, const RunReference& ref, double window) {
    if (!(window > 0.0) || s.size() < 2) return std::nullopt;
    const double dt = s[1].time - s[0].time;
    const int whole = static_cast<int>(std::floor((s.back().time + 0.5 * dt) / window));
    if (whole < 2) return std::nullopt;
    Steadiness out;
    out.window = window;
    out.chords = whole;
    const auto at = [&](int k) { return cycleBoundary(s, window, k); };
    Vec3 before = averages(s, ref, at(0), at(1), 1).meanForce;
    for (int k = 2; k <= whole; ++k) {
        const Vec3 now = averages(s, ref, at(k - 1), at(k), 1).meanForce;
        const double size = norm(now);
        out.changes.push_back(size > 0.0 ? norm(now - before) / size : std::numeric_limits<double>::infinity());
        before = now;
    }
    out.meanForce = before;
    return out;
}

RunSummary summarize(const std::vector<StepRecord>& s, const RunReference& ref, bool heavingRoot) {
    RunSummary out;
    out.steps = static_cast<long>(s.size());
    if (s.empty()) return out;
    out.endTime = s.back().time;
    out.particlesAtEnd = s.back().particles;
    const double dt = s.size() > 1 ? s[1].time - s[0].time : s[0].time;
    for (const auto& r : s) {
        for (int k = 0; k < 3; ++k) {
            if (std::abs(r.force[k]) > std::abs(out.peakForce[k])) out.peakForce[k] = r.force[k];
        }
        out.fsiIterationsTotal += r.fsiIterations;
        out.fsiIterationsMax = std::max(out.fsiIterationsMax, r.fsiIterations);
        out.fsiUnconvergedSteps += r.fsiConverged ? 0 : 1;
        out.mappingErrorMax = std::max(out.mappingErrorMax, r.mappingError);
        if (!r.fsiWarning.empty()) out.fsiWarnings.push_back({r.step, r.time, r.fsiWarning});
        out.remeshes += r.particlesRemeshed > 0 ? 1 : 0;
        out.remeshDroppedStrength += r.remeshDroppedStrength;
        if (out.lowestPressureStep == 0 || r.minimumPressure < out.lowestPressure) {
            out.lowestPressure = r.minimumPressure;
            out.lowestPressureStep = r.step;
            out.lowestPressureTime = r.time;
        }
        out.stepsBelowVapour += r.panelsBelowVapour > 0 ? 1 : 0;
        out.wall.panels += r.wall.panels;
        out.wall.particles += r.wall.particles;
        out.wall.structure += r.wall.structure;
        out.wall.mapping += r.wall.mapping;
        out.wall.total += r.wall.total;
    }
    out.fsiIterationsMean = static_cast<double>(out.fsiIterationsTotal) / static_cast<double>(s.size());
    if (ref.frequency <= 0.0) return out;

    const double period = 1.0 / ref.frequency;
    // Half a step of slack: a run of whole cycles ends within round-off of a multiple of T.
    const int cycles = static_cast<int>(std::floor((out.endTime + 0.5 * dt) / period));
    if (cycles < 1) return out;
    // The windows end with the last whole cycle from t = 0: a run that stopped early (a numerical
    // failure, an interrupt) reports the cycles it finished, not a window through its last,
    // diverging steps.
    double t1 = out.endTime;
    for (auto r = s.rbegin(); r != s.rend(); ++r) {
        if (r->time <= cycles * period + 0.5 * dt) {
            t1 = r->time;
            break;
        }
    }
    out.lastCycle = averages(s, ref, t1 - period, t1, 1);
    out.allCycles = averages(s, ref, t1 - cycles * period, t1, cycles);

    std::vector<double> t, z, phi;
    for (const auto& r : s) {
        t.push_back(r.time);
        z.push_back(r.bodyZ);
        phi.push_back(r.motorAngle);
    }
    const double a = t1 - period;
    const Harmonic heave = fitHarmonic(t, z, ref.frequency, a, t1);
    out.heaveAmplitude = heave.amplitude;
    const std::size_t nt = s.back().trackedZ.size();
    std::vector<Harmonic> th;
    for (std::size_t k = 0; k < nt; ++k) {
        std::vector<double> v;
        for (const auto& r : s) v.push_back(r.trackedZ[k]);
        th.push_back(fitHarmonic(t, v, ref.frequency, a, t1));
    }
    const double refPhase = heavingRoot ? heave.phase : (nt ? th[0].phase : 0.0);
    for (std::size_t k = 0; k < nt; ++k) {
        out.tracked.push_back({k < ref.trackedNames.size() ? ref.trackedNames[k] : "p" + std::to_string(k), th[k].amplitude,
                               wrapDeg(th[k].phase - refPhase)});
    }
    const Harmonic flap = fitHarmonic(t, phi, ref.frequency, a, t1);
    for (std::size_t k = 0; k < s.back().ribPitch.size(); ++k) {
        std::vector<double> v;
        for (const auto& r : s) v.push_back(r.ribPitch[k]);
        const Harmonic h = fitHarmonic(t, v, ref.frequency, a, t1);
        out.ribPitch.push_back({k < ref.ribNames.size() ? ref.ribNames[k] : "rib" + std::to_string(k), h.amplitude,
                                wrapDeg(h.phase - flap.phase)});
    }
    if (heavingRoot && nt > 0 && heave.amplitude > 0.0) {
        // Tracked z is in root chords; the root heave in metres.
        out.tipRootAmplitudeRatio = th.back().amplitude * ref.rootChord / heave.amplitude;
        out.tipPhaseLagDeg = wrapDeg(th.back().phase - heave.phase);
    }
    return out;
}

}  // namespace mantafsi::coupling
