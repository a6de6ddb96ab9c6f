#include "mantafsi/coupling/MotionLaws.hpp"

#include <algorithm>
#include <cmath>

namespace mantafsi::coupling {

MotionLaws::MotionLaws(const model::Motion& motion) : m_(motion) {}

MotionSample MotionLaws::startup(double t) const {
    const double C = 6.0 * m_.frequency;
    switch (m_.startup) {
        case model::Motion::Startup::Reference: {
            const double e = std::exp(-C * t);
            const double w = 1.0 / (1.0 + e);
            // w' = C w (1 − w), w'' = C w' (1 − 2w).
            const double w1 = C * w * (1.0 - w);
            return {w, w1, C * w1 * (1.0 - 2.0 * w)};
        }
        case model::Motion::Startup::FromRest: {
            const double e = std::exp(-C * t);
            const double u = 1.0 - e;
            // w = u², u' = C e, u'' = −C² e.
            return {u * u, 2.0 * u * C * e, 2.0 * (C * e) * (C * e) - 2.0 * u * C * C * e};
        }
        case model::Motion::Startup::None:
            break;
    }
    return {1.0, 0.0, 0.0};
}

MotionSample MotionLaws::waveform(double theta) const {
    const double Ks = m_.waveform;
    const double s = std::sin(theta);
    const double c = std::cos(theta);
    if (Ks == 0.0) return {s, c, -s};
    if (Ks > 0.0) {
        // g = tanh(K s) / tanh(K); g' = K c sech² / tanh(K); g'' = K(−s sech² − 2 K c² sech² tanh) / tanh(K).
        const double norm = std::tanh(Ks);
        const double th = std::tanh(Ks * s);
        const double sech2 = 1.0 - th * th;
        return {th / norm, Ks * c * sech2 / norm, Ks * (-s * sech2 - 2.0 * Ks * c * c * sech2 * th) / norm};
    }
    const double k = -Ks;
    if (k >= 1.0) {
        // Triangle wave (2/π) arcsin(sin θ): piecewise linear, rate ±2/π, acceleration 0 between corners.
        const double g = std::asin(std::clamp(s, -1.0, 1.0)) * 2.0 / M_PI;
        return {g, (c >= 0.0 ? 1.0 : -1.0) * 2.0 / M_PI, 0.0};
    }
    // g = asin(k s) / asin(k); g' = k c / sqrt(1 − k² s²) / asin(k);
    // g'' = (−k s / r + k c · k² s c / r³) / asin(k), r = sqrt(1 − k² s²).
    const double norm = std::asin(k);
    const double r = std::sqrt(1.0 - k * k * s * s);
    return {std::asin(k * s) / norm, k * c / r / norm, (-k * s / r + k * k * k * s * c * c / (r * r * r)) / norm};
}

MotionSample MotionLaws::flapping(double t) const {
    if (m_.kind != model::Motion::Kind::Flap) return {};
    const double omega = 2.0 * M_PI * m_.frequency;
    const MotionSample w = startup(t);
    const MotionSample g = waveform(omega * t);
    const double g1 = g.rate * omega;
    const double g2 = g.acceleration * omega * omega;
    const double a = m_.amplitude;
    return {a * w.value * g.value, a * (w.rate * g.value + w.value * g1),
            a * (w.acceleration * g.value + 2.0 * w.rate * g1 + w.value * g2)};
}

MotionSample MotionLaws::heave(double t) const {
    if (m_.kind != model::Motion::Kind::Heave) return {};
    const double omega = 2.0 * M_PI * m_.frequency;
    const MotionSample w = startup(t);
    const double c = std::cos(omega * t);
    const double c1 = -omega * std::sin(omega * t);
    const double c2 = -omega * omega * c;
    const double a = m_.heaveAmplitude;
    return {a * w.value * c, a * (w.rate * c + w.value * c1), a * (w.acceleration * c + 2.0 * w.rate * c1 + w.value * c2)};
}

}  // namespace mantafsi::coupling
