// Rigid bodies: torque-free motion (energy, angular momentum, quaternion norm), the rigid
// pendulum against the exact elliptic-integral period, and a motor-driven rotor.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "mantafsi/structure/StructuralSystem.hpp"

namespace mantafsi::structure {
namespace {

constexpr double kPi = 3.14159265358979323846;

Vec3 angularMomentum(const StructuralSystem& s, NodeId b, const Mat3& J) {
    const NodeMotion m = s.motion(b);
    const Quaternion qc{m.orientation.w, -m.orientation.x, -m.orientation.y, -m.orientation.z};
    const Vec3 wb = rotate(qc, m.angularVelocity);
    const Vec3 Jw{J[0] * wb.x + J[1] * wb.y + J[2] * wb.z, J[3] * wb.x + J[4] * wb.y + J[5] * wb.z,
                  J[6] * wb.x + J[7] * wb.y + J[8] * wb.z};
    return rotate(m.orientation, Jw);
}

TEST(RigidBody, TorqueFreeMotionConservesEnergyMomentumAndUnitQuaternion) {
    StructuralSystem s;
    const Mat3 J{1.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 3.0};
    const NodeId b = s.addRigidBody({{0.0, 0.0, 0.0}, axisAngle({1.0, 1.0, 0.0}, 0.4), 2.0, J});
    s.setVelocity(b, {0.1, 0.0, 0.0}, {0.4, 0.8, -0.3});
    HhtSettings h;
    h.alpha = 0.0;
    s.setIntegrator(h);
    const double E0 = s.kineticEnergy();
    const Vec3 H0 = angularMomentum(s, b, J);
    double dE = 0.0, dH = 0.0, dq = 0.0;
    const double dt = 1e-3;
    for (int k = 1; k <= 1000; ++k) {
        s.step(k * dt);
        dE = std::max(dE, std::abs(s.kineticEnergy() / E0 - 1.0));
        const Vec3 H = angularMomentum(s, b, J);
        dH = std::max(dH, norm(H - H0) / norm(H0));
        const Quaternion q = s.motion(b).orientation;
        dq = std::max(dq, std::abs(std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z) - 1.0));
    }
    std::printf("torque-free body, 1000 steps: max |dE/E| = %.2e, max |dH|/|H| = %.2e, max ||q|-1| = %.2e\n", dE, dH,
                dq);
    EXPECT_LT(dE, 1e-6);   // issue 4
    EXPECT_LT(dH, 1e-6);   // issue 4
    EXPECT_LT(dq, 1e-12);  // issue 4
}

TEST(RigidBody, PendulumPeriodMatchesEllipticIntegral) {
    // Body of mass 1 kg, centroidal inertia 0.01 kg m^2, centre 1 m from a revolute joint about y,
    // released horizontally under g = 9.81: equivalent length (I_c + m d^2) / (m d).
    StructuralSystem s;
    const double m = 1.0, d = 1.0, Ic = 0.01, g = 9.81;
    const NodeId b = s.addRigidBody({{d, 0.0, 0.0}, {}, m, {Ic, 0.0, 0.0, 0.0, Ic, 0.0, 0.0, 0.0, Ic}});
    const ConstraintId joint = s.addRevolute(kGround, b, {0.0, 0.0, 0.0}, {0.0, 1.0, 0.0});
    s.setGravity({0.0, 0.0, -g});
    HhtSettings h;
    h.alpha = -0.1;
    s.setIntegrator(h);
    const double Leq = (Ic + m * d * d) / (m * d);
    const double K = 1.8540746773013719;  // K(k) for k = sin(45 deg), complete elliptic integral
    const double T = 4.0 * std::sqrt(Leq / g) * K;
    const double dt = T / 2000.0;
    std::vector<double> crossings;
    double xPrev = d, viol = 0.0;
    for (int k = 1; k <= 3200; ++k) {
        s.step(k * dt);
        const double x = s.motion(b).position.x;
        if ((xPrev > 0.0) != (x > 0.0)) crossings.push_back((k - 1) * dt + dt * xPrev / (xPrev - x));
        xPrev = x;
        viol = std::max(viol, s.constraintViolation());
    }
    ASSERT_GE(crossings.size(), 3u);
    const double Tm = crossings[2] - crossings[0];
    std::printf("pendulum: period %.6f s, exact %.6f s (rel err %.2e), max constraint violation %.2e, reaction %.3f N\n",
                Tm, T, Tm / T - 1.0, viol, norm(s.constraintForce(joint)));
    EXPECT_NEAR(Tm / T, 1.0, 0.005);  // issue 4: within 0.5 %
    EXPECT_LT(viol, 1e-8);            // issue 4
}

TEST(RigidBody, MotorFollowsAngleAndReactionTorqueMatchesRigidRotor) {
    // Rotor with inertia Jx about the motor axis x; phi(t) is the SPEC section 6 start-up law.
    const double Jx = 2.0, phi0 = 30.0 * kPi / 180.0, f = 0.5, C = 6.0 * f, w = 2.0 * kPi * f;
    auto phi = [=](double t) { return phi0 * std::sin(w * t) / (1.0 + std::exp(-C * t)); };
    auto phiDot = [&](double t) { return (phi(t + 1e-5) - phi(t - 1e-5)) / 2e-5; };
    auto phiDdot = [&](double t) { return (phi(t + 1e-4) - 2.0 * phi(t) + phi(t - 1e-4)) / 1e-8; };
    for (double alpha : {-0.1, -0.3}) {
        StructuralSystem s;
        const NodeId b = s.addRigidBody({{0.0, 0.0, 0.0}, {}, 3.0, {Jx, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.5}});
        const ConstraintId motor = s.addMotor(kGround, b, {0.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, phi);
        s.setVelocity(b, {}, {phiDot(0.0), 0.0, 0.0});
        HhtSettings h;
        h.alpha = alpha;
        s.setIntegrator(h);
        const double dt = 2e-3;
        double angErr = 0.0, torqueErr = 0.0, torqueMax = 0.0;
        for (int k = 1; k <= 1000; ++k) {
            const double t = k * dt;
            s.step(t);
            angErr = std::max(angErr, std::abs(s.motorAngle(motor) - phi(t)));
            const double ref = Jx * phiDdot(t);
            torqueMax = std::max(torqueMax, std::abs(ref));
            if (k > 50) torqueErr = std::max(torqueErr, std::abs(s.motorTorque(motor) - ref));
        }
        std::printf("motor alpha=%.1f: max angle error %.2e rad, max torque error %.3e N m of %.3f N m (%.2e)\n", alpha,
                    angErr, torqueErr, torqueMax, torqueErr / torqueMax);
        EXPECT_LT(angErr, 1e-10);  // issue 4
        // alpha < 0 is required: with alpha = 0 (trapezoidal) the multipliers of an index-3
        // rheonomic constraint are only marginally stable and drift (Negrut et al. 2007). The
        // multiplier error is O(h^2) in practice; 1e-3 of the peak torque bounds it with h = 2 ms
        // and a 2 s period (observed ~1e-5).
        EXPECT_LT(torqueErr / torqueMax, 1e-3);
    }
}

}  // namespace
}  // namespace mantafsi::structure
