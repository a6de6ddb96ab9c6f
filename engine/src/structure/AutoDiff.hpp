#pragma once
// Forward-mode automatic differentiation and small templated 3-vector / quaternion algebra
// used by the element and constraint kernels. A kernel is written once as a template on the
// scalar; evaluating it with Dual<Dual<double,N>,N> gives the value, the exact gradient and the
// exact (manifold) tangent matrix in one pass, so no hand-derived Jacobian can drift from the
// residual it linearises. Private to the structure module.

#include <array>
#include <cmath>
#include <type_traits>

namespace mantafsi::structure::ad {

/// A number with N directional derivatives: v + sum_i d[i] eps_i.
template <class T, int N>
struct Dual {
    T v{};
    std::array<T, N> d{};
    Dual() = default;
    Dual(double c) : v(c) {}  // NOLINT(google-explicit-constructor): constants mix freely
    Dual(const T& value, const std::array<T, N>& deriv) : v(value), d(deriv) {}
};

template <class T>
struct IsDual : std::false_type {};
template <class T, int N>
struct IsDual<Dual<T, N>> : std::true_type {};

/// Plain value of a (possibly nested) dual number.
inline double value(double x) { return x; }
template <class T, int N>
double value(const Dual<T, N>& x) { return value(x.v); }

template <class T, int N>
Dual<T, N> operator+(const Dual<T, N>& a, const Dual<T, N>& b) {
    Dual<T, N> r;
    r.v = a.v + b.v;
    for (int i = 0; i < N; ++i) r.d[i] = a.d[i] + b.d[i];
    return r;
}
template <class T, int N>
Dual<T, N> operator-(const Dual<T, N>& a, const Dual<T, N>& b) {
    Dual<T, N> r;
    r.v = a.v - b.v;
    for (int i = 0; i < N; ++i) r.d[i] = a.d[i] - b.d[i];
    return r;
}
template <class T, int N>
Dual<T, N> operator-(const Dual<T, N>& a) {
    Dual<T, N> r;
    r.v = -a.v;
    for (int i = 0; i < N; ++i) r.d[i] = -a.d[i];
    return r;
}
/// a b + c d, fused for first-level duals so nested products need no temporaries (the product
/// of nested duals dominates the kernels' cost).
inline double mulAdd(double a, double b, double c, double d) { return a * b + c * d; }
template <int N>
Dual<double, N> mulAdd(const Dual<double, N>& a, const Dual<double, N>& b, const Dual<double, N>& c,
                       const Dual<double, N>& d) {
    Dual<double, N> r;
    r.v = a.v * b.v + c.v * d.v;
    for (int k = 0; k < N; ++k) r.d[k] = a.d[k] * b.v + a.v * b.d[k] + c.d[k] * d.v + c.v * d.d[k];
    return r;
}
template <class T>
T mulAdd(const T& a, const T& b, const T& c, const T& d) { return a * b + c * d; }

template <class T, int N>
Dual<T, N> operator*(const Dual<T, N>& a, const Dual<T, N>& b) {
    Dual<T, N> r;
    r.v = a.v * b.v;
    for (int i = 0; i < N; ++i) r.d[i] = mulAdd(a.d[i], b.v, a.v, b.d[i]);
    return r;
}
template <class T, int N>
Dual<T, N> operator*(const Dual<T, N>& a, double s) {
    Dual<T, N> r;
    r.v = a.v * s;
    for (int i = 0; i < N; ++i) r.d[i] = a.d[i] * s;
    return r;
}
template <class T, int N>
Dual<T, N> operator*(double s, const Dual<T, N>& a) { return a * s; }
template <class T, int N>
Dual<T, N> operator+(const Dual<T, N>& a, double s) { Dual<T, N> r = a; r.v = r.v + s; return r; }
template <class T, int N>
Dual<T, N> operator+(double s, const Dual<T, N>& a) { return a + s; }
template <class T, int N>
Dual<T, N> operator-(const Dual<T, N>& a, double s) { Dual<T, N> r = a; r.v = r.v - s; return r; }
template <class T, int N>
Dual<T, N> operator-(double s, const Dual<T, N>& a) { return -(a - s); }
template <class T, int N>
Dual<T, N> inverse(const Dual<T, N>& a) {
    Dual<T, N> r;
    r.v = 1.0 / a.v;
    const T s = -(r.v * r.v);
    for (int i = 0; i < N; ++i) r.d[i] = a.d[i] * s;
    return r;
}
inline double inverse(double a) { return 1.0 / a; }
template <class T, int N>
Dual<T, N> operator/(const Dual<T, N>& a, const Dual<T, N>& b) { return a * inverse(b); }
template <class T, int N>
Dual<T, N> operator/(const Dual<T, N>& a, double s) { return a * (1.0 / s); }
template <class T, int N>
Dual<T, N> operator/(double s, const Dual<T, N>& a) { return s * inverse(a); }
template <class T, int N>
Dual<T, N>& operator+=(Dual<T, N>& a, const Dual<T, N>& b) { return a = a + b; }
template <class T, int N>
Dual<T, N>& operator-=(Dual<T, N>& a, const Dual<T, N>& b) { return a = a - b; }

using std::atan2;
using std::sqrt;

template <class T, int N>
Dual<T, N> sqrt(const Dual<T, N>& a) {
    Dual<T, N> r;
    r.v = sqrt(a.v);
    const T s = 0.5 / r.v;
    for (int i = 0; i < N; ++i) r.d[i] = a.d[i] * s;
    return r;
}
/// atan2(y, x); d = (x dy - y dx) / (x^2 + y^2).
template <class T, int N>
Dual<T, N> atan2(const Dual<T, N>& y, const Dual<T, N>& x) {
    Dual<T, N> r;
    r.v = atan2(y.v, x.v);
    const T inv = 1.0 / (x.v * x.v + y.v * y.v);
    for (int i = 0; i < N; ++i) r.d[i] = (x.v * y.d[i] - y.v * x.d[i]) * inv;
    return r;
}

/// Second-order forward mode in N variables: a value with its gradient and its Hessian (upper
/// triangle, packed row by row). An energy evaluated once in Jet2 gives the exact Hessian with
/// N (N + 1) / 2 second-order entries and one product rule per operation, where
/// Dual<Dual<double, N>, N> carries N^2 entries through nested rules: about a third of the cost
/// for the 9 local coordinates of a beam.
template <int N>
struct Jet2 {
    static constexpr int kH = N * (N + 1) / 2;
    double v = 0.0;
    std::array<double, N> g{};
    std::array<double, kH> h{};
    Jet2() = default;
    Jet2(double c) : v(c) {}  // NOLINT(google-explicit-constructor): constants mix freely
    /// The variable number i at value x0.
    static Jet2 variable(int i, double x0) {
        Jet2 r(x0);
        r.g[i] = 1.0;
        return r;
    }
};

template <int N>
double value(const Jet2<N>& x) { return x.v; }

template <int N>
Jet2<N> operator+(const Jet2<N>& a, const Jet2<N>& b) {
    Jet2<N> r;
    r.v = a.v + b.v;
    for (int i = 0; i < N; ++i) r.g[i] = a.g[i] + b.g[i];
    for (int k = 0; k < Jet2<N>::kH; ++k) r.h[k] = a.h[k] + b.h[k];
    return r;
}
template <int N>
Jet2<N> operator-(const Jet2<N>& a, const Jet2<N>& b) {
    Jet2<N> r;
    r.v = a.v - b.v;
    for (int i = 0; i < N; ++i) r.g[i] = a.g[i] - b.g[i];
    for (int k = 0; k < Jet2<N>::kH; ++k) r.h[k] = a.h[k] - b.h[k];
    return r;
}
template <int N>
Jet2<N> operator-(const Jet2<N>& a) {
    Jet2<N> r;
    r.v = -a.v;
    for (int i = 0; i < N; ++i) r.g[i] = -a.g[i];
    for (int k = 0; k < Jet2<N>::kH; ++k) r.h[k] = -a.h[k];
    return r;
}
template <int N>
Jet2<N> operator*(const Jet2<N>& a, const Jet2<N>& b) {
    Jet2<N> r;
    r.v = a.v * b.v;
    for (int i = 0; i < N; ++i) r.g[i] = a.g[i] * b.v + a.v * b.g[i];
    int k = 0;
    for (int i = 0; i < N; ++i) {
        const double ai = a.g[i], bi = b.g[i];
        for (int j = i; j < N; ++j, ++k)
            r.h[k] = a.h[k] * b.v + a.v * b.h[k] + ai * b.g[j] + bi * a.g[j];
    }
    return r;
}
template <int N>
Jet2<N> operator*(const Jet2<N>& a, double s) {
    Jet2<N> r;
    r.v = a.v * s;
    for (int i = 0; i < N; ++i) r.g[i] = a.g[i] * s;
    for (int k = 0; k < Jet2<N>::kH; ++k) r.h[k] = a.h[k] * s;
    return r;
}
template <int N>
Jet2<N> operator*(double s, const Jet2<N>& a) { return a * s; }
template <int N>
Jet2<N> operator+(const Jet2<N>& a, double s) { Jet2<N> r = a; r.v += s; return r; }
template <int N>
Jet2<N> operator+(double s, const Jet2<N>& a) { return a + s; }
template <int N>
Jet2<N> operator-(const Jet2<N>& a, double s) { Jet2<N> r = a; r.v -= s; return r; }
template <int N>
Jet2<N> operator-(double s, const Jet2<N>& a) { return -(a - s); }
template <int N>
Jet2<N>& operator+=(Jet2<N>& a, const Jet2<N>& b) { return a = a + b; }
template <int N>
Jet2<N>& operator-=(Jet2<N>& a, const Jet2<N>& b) { return a = a - b; }

/// f(a) from f, f' and f'' at a.v.
template <int N>
Jet2<N> chain(const Jet2<N>& a, double f0, double f1, double f2) {
    Jet2<N> r;
    r.v = f0;
    for (int i = 0; i < N; ++i) r.g[i] = f1 * a.g[i];
    int k = 0;
    for (int i = 0; i < N; ++i) {
        const double ai = f2 * a.g[i];
        for (int j = i; j < N; ++j, ++k) r.h[k] = f1 * a.h[k] + ai * a.g[j];
    }
    return r;
}
template <int N>
Jet2<N> inverse(const Jet2<N>& a) {
    const double r = 1.0 / a.v;
    return chain(a, r, -r * r, 2.0 * r * r * r);
}
template <int N>
Jet2<N> operator/(const Jet2<N>& a, const Jet2<N>& b) { return a * inverse(b); }
template <int N>
Jet2<N> operator/(const Jet2<N>& a, double s) { return a * (1.0 / s); }
template <int N>
Jet2<N> operator/(double s, const Jet2<N>& a) { return s * inverse(a); }
template <int N>
Jet2<N> sqrt(const Jet2<N>& a) {
    const double r = std::sqrt(a.v);
    return chain(a, r, 0.5 / r, -0.25 / (r * a.v));
}
/// atan2(y, x) with its first and second partial derivatives in x and y.
template <int N>
Jet2<N> atan2(const Jet2<N>& y, const Jet2<N>& x) {
    const double q = 1.0 / (x.v * x.v + y.v * y.v);
    const double fy = x.v * q, fx = -y.v * q;
    const double fyy = -2.0 * x.v * y.v * q * q, fxx = -fyy, fxy = (y.v * y.v - x.v * x.v) * q * q;
    Jet2<N> r;
    r.v = std::atan2(y.v, x.v);
    for (int i = 0; i < N; ++i) r.g[i] = fx * x.g[i] + fy * y.g[i];
    int k = 0;
    for (int i = 0; i < N; ++i) {
        const double xi = x.g[i], yi = y.g[i];
        for (int j = i; j < N; ++j, ++k)
            r.h[k] = fx * x.h[k] + fy * y.h[k] + fxx * xi * x.g[j] + fyy * yi * y.g[j] +
                     fxy * (xi * y.g[j] + yi * x.g[j]);
    }
    return r;
}

/// Templated 3-vector.
template <class T>
struct V3 {
    T x{}, y{}, z{};
    T& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
    const T& operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
};
template <class T>
V3<T> operator+(const V3<T>& a, const V3<T>& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
template <class T>
V3<T> operator-(const V3<T>& a, const V3<T>& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
template <class T, class S>
V3<T> operator*(const V3<T>& a, const S& s) { return {a.x * s, a.y * s, a.z * s}; }
template <class T, class S>
V3<T> operator*(const S& s, const V3<T>& a) { return {a.x * s, a.y * s, a.z * s}; }
template <class T>
T dot(const V3<T>& a, const V3<T>& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
template <class T>
V3<T> cross(const V3<T>& a, const V3<T>& b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
/// Mixed product with a constant vector (no promotion needed).
template <class T>
V3<T> lift(const std::array<double, 3>& c) { return {T(c[0]), T(c[1]), T(c[2])}; }

/// Templated quaternion w + (x, y, z); rotation of v is q v q*.
template <class T>
struct Q4 {
    T w{}, x{}, y{}, z{};
};
/// Quaternion product; either factor may be a constant (Q4<double>), which multiplies by
/// scalars only, with no derivative products.
template <class A, class B>
Q4<std::conditional_t<std::is_same_v<A, double>, B, A>> mul(const Q4<A>& a, const Q4<B>& b) {
    return {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
            a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
            a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
            a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}
template <class T>
Q4<T> conj(const Q4<T>& a) { return {a.w, -a.x, -a.y, -a.z}; }
/// Columns of the rotation matrix of a unit quaternion: R(q) e_x, R(q) e_y, R(q) e_z (nine
/// products, where three calls of rotate() take about forty).
template <class T>
std::array<V3<T>, 3> rotationColumns(const Q4<T>& q) {
    const T xx = q.x * q.x, yy = q.y * q.y, zz = q.z * q.z;
    const T xy = q.x * q.y, xz = q.x * q.z, yz = q.y * q.z;
    const T wx = q.w * q.x, wy = q.w * q.y, wz = q.w * q.z;
    return {V3<T>{1.0 - 2.0 * (yy + zz), 2.0 * (xy + wz), 2.0 * (xz - wy)},
            V3<T>{2.0 * (xy - wz), 1.0 - 2.0 * (xx + zz), 2.0 * (yz + wx)},
            V3<T>{2.0 * (xz + wy), 2.0 * (yz - wx), 1.0 - 2.0 * (xx + yy)}};
}
template <class T>
V3<T> vecPart(const Q4<T>& a) { return {a.x, a.y, a.z}; }
/// R(q) v for a unit quaternion: v + 2 w (u x v) + 2 u x (u x v).
template <class T>
V3<T> rotate(const Q4<T>& q, const V3<T>& v) {
    const V3<T> u{q.x, q.y, q.z};
    const V3<T> t = cross(u, v) * 2.0;
    return v + t * q.w + cross(u, t);
}
/// R(q)^T v.
template <class T>
V3<T> rotateInv(const Q4<T>& q, const V3<T>& v) { return rotate(conj(q), v); }

/// Rotation vector of the rotation matrix with columns c0, c1, c2 (angle < pi), via the quaternion
/// w = sqrt(1 + tr)/2, u = vee(R - R^T) / (4w), theta = 2 atan2(|u|, w) u / |u|; the small-|u|
/// branch uses the series 2 atan(s/w)/s = (2/w)(1 - s^2/(3 w^2)) so derivatives stay finite at 0.
template <class T>
V3<T> logMatrix(const V3<T>& c0, const V3<T>& c1, const V3<T>& c2) {
    const T tr = c0.x + c1.y + c2.z;
    const T w = 0.5 * sqrt(1.0 + tr);
    const T inv4w = 1.0 / (4.0 * w);
    const V3<T> u{(c1.z - c2.y) * inv4w, (c2.x - c0.z) * inv4w, (c0.y - c1.x) * inv4w};
    const T s2 = dot(u, u);
    if (value(s2) < 1e-14) {
        const T f = (2.0 / w) * (1.0 - s2 / (3.0 * w * w));
        return u * f;
    }
    const T s = sqrt(s2);
    const T f = 2.0 * atan2(s, w) / s;
    return u * f;
}

}  // namespace mantafsi::structure::ad
