#pragma once

#include "mantafsi/model/Case.hpp"

namespace mantafsi::coupling {

/// A prescribed scalar motion and its first two time derivatives at one instant.
struct MotionSample {
    double value = 0.0;         ///< φ in rad (flapping) or s in m (heave).
    double rate = 0.0;          ///< First time derivative (rad/s or m/s).
    double acceleration = 0.0;  ///< Second time derivative (rad/s² or m/s²).
};

/// The prescribed motions of SPEC §6 for one case: flapping angle φ(t) with waveform K_s and a
/// start-up factor, and root heave s(t) = a_root cos(ωt) with the same start-up factor.
///
/// Start-up factor w(t) multiplying the periodic law:
/// - Reference: w = 1 / (1 + e^{−C t}), C = 6 f (SPEC §6 as written: w(0) = ½, so φ(0) = 0 but
///   φ̇(0) = ½ φ₀ ω for the sine);
/// - FromRest: w = (1 − e^{−C t})², C = 6 f: w(0) = w'(0) = 0, so the motion starts from rest
///   (φ(0) = φ̇(0) = 0; for the heave s(0) = ṡ(0) = 0);
/// - None: w = 1.
/// Waveform (replacing sin 2πft): K_s < 0: arcsin(−K_s sin θ) / arcsin(−K_s); K_s = 0: sin θ;
/// K_s > 0: tanh(K_s sin θ) / tanh(K_s); at K_s = −1 the law is the triangle wave (2/π) arcsin(sin θ).
class MotionLaws {
public:
    explicit MotionLaws(const model::Motion& motion);

    /// Flapping angle φ(t), rad (zero unless the motion kind is Flap).
    MotionSample flapping(double t) const;
    /// Root heave s(t), m (zero unless the motion kind is Heave).
    MotionSample heave(double t) const;
    /// The start-up factor w(t) and its derivatives (dimensionless, 1/s, 1/s²).
    MotionSample startup(double t) const;
    /// The periodic waveform g(θ) and its derivatives with respect to θ, for θ = 2πft.
    MotionSample waveform(double theta) const;

private:
    model::Motion m_;
};

}  // namespace mantafsi::coupling
