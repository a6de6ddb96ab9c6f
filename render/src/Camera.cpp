#include "mantafsi/render/Camera.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "mantafsi/render/RenderError.hpp"

namespace mantafsi::render {

std::optional<ViewPreset> parseViewPreset(std::string_view name) {
    if (name == "side") return ViewPreset::Side;
    if (name == "top") return ViewPreset::Top;
    if (name == "back") return ViewPreset::Back;
    if (name == "iso") return ViewPreset::Iso;
    return std::nullopt;
}

void Bounds::add(const Vec3& p, double r) {
    for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], p[a] - r);
        hi[a] = std::max(hi[a], p[a] + r);
    }
}

void Bounds::add(const Bounds& b) {
    if (!b.empty()) {
        add(b.lo);
        add(b.hi);
    }
}

namespace {

struct Basis {
    Vec3 right, up, forward;
};

Basis cameraBasis(const Camera& c) {
    const Vec3 f = normalized(c.target - c.eye);
    const Vec3 r = normalized(cross(f, c.up));
    if (norm2(f) == 0.0 || norm2(r) == 0.0) {
        throw RenderError(
            "camera: eye and target coincide or up is parallel to the view direction");
    }
    return {r, cross(r, f), f};
}

std::array<Vec3, 8> corners(const Bounds& b) {
    std::array<Vec3, 8> c;
    for (int i = 0; i < 8; ++i) {
        c[i] = {(i & 1) ? b.hi.x : b.lo.x, (i & 2) ? b.hi.y : b.lo.y, (i & 4) ? b.hi.z : b.lo.z};
    }
    return c;
}

}  // namespace

Camera fitCamera(ViewPreset preset, const Bounds& bounds, double aspect, double fovYDegrees) {
    Vec3 dir;  // from target towards the eye
    Vec3 up{0.0, 0.0, 1.0};
    switch (preset) {
        case ViewPreset::Side:
            dir = {0.0, -1.0, 0.0};
            break;
        case ViewPreset::Top:
            dir = {0.0, 0.0, 1.0};
            up = {0.0, 1.0, 0.0};
            break;
        case ViewPreset::Back:
            dir = {1.0, 0.0, 0.0};
            break;
        case ViewPreset::Iso:
            dir = normalized(Vec3{-1.0, -1.0, 1.0});
            break;
    }
    Camera cam;
    cam.fovYDegrees = fovYDegrees;
    cam.up = up;
    cam.target = bounds.empty() ? Vec3{} : bounds.centre();
    cam.eye = cam.target + dir;
    if (bounds.empty()) {
        return cam;
    }
    const Basis b = cameraBasis(cam);
    const double tanV = std::tan(0.5 * fovYDegrees * std::numbers::pi / 180.0);
    const double tanH = tanV * aspect;
    // A corner at lateral offsets (x, y) and depth z (along the view, from the target) is in
    // view when |x| ≤ (d + z)·tanH and |y| ≤ (d + z)·tanV, d the eye–target distance.
    double d = 0.0;
    for (const Vec3& p : corners(bounds)) {
        const Vec3 q = p - cam.target;
        const double z = dot(q, b.forward);
        d = std::max(d, std::abs(dot(q, b.right)) * 1.05 / tanH - z);
        d = std::max(d, std::abs(dot(q, b.up)) * 1.05 / tanV - z);
    }
    d = std::max(d, 1e-6);
    cam.eye = cam.target + d * dir;
    return cam;
}

Matrix4 viewMatrix(const Camera& camera) {
    const Basis b = cameraBasis(camera);
    const Vec3& e = camera.eye;
    return {b.right.x,        b.up.x,        -b.forward.x,      0.0,    b.right.y,    b.up.y,
            -b.forward.y,     0.0,           b.right.z,         b.up.z, -b.forward.z, 0.0,
            -dot(b.right, e), -dot(b.up, e), dot(b.forward, e), 1.0};
}

Matrix4 projectionMatrix(const Camera& camera, double aspect, double zNear, double zFar) {
    if (!(camera.fovYDegrees > 0.0 && camera.fovYDegrees < 170.0)) {
        throw RenderError("camera: fovYDegrees = " + std::to_string(camera.fovYDegrees) +
                          " must lie in (0, 170)");
    }
    const double f = 1.0 / std::tan(0.5 * camera.fovYDegrees * std::numbers::pi / 180.0);
    return {f / aspect,
            0.0,
            0.0,
            0.0,
            0.0,
            f,
            0.0,
            0.0,
            0.0,
            0.0,
            (zFar + zNear) / (zNear - zFar),
            -1.0,
            0.0,
            0.0,
            2.0 * zFar * zNear / (zNear - zFar),
            0.0};
}

std::array<double, 2> clipRange(const Camera& camera, const Bounds& bounds) {
    const Basis b = cameraBasis(camera);
    double zMin = 1e300;
    double zMax = -1e300;
    for (const Vec3& p : corners(bounds)) {
        const double z = dot(p - camera.eye, b.forward);
        zMin = std::min(zMin, z);
        zMax = std::max(zMax, z);
    }
    const double dist = norm(camera.target - camera.eye);
    const double zFar = std::max(zMax * 1.05, 1e-3 * dist + 1e-9);
    // 24-bit depth keeps ~far/near ≤ 1e4 crisp; a near plane inside the box clips only what is
    // behind the eye or nearly so.
    const double zNear = std::max(zMin * 0.95, zFar * 1e-4);
    return {zNear, zFar};
}

}  // namespace mantafsi::render
