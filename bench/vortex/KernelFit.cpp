// Generator of the Chebyshev coefficients in engine/include/mantafsi/vortex/GaussianKernel.hpp.
//
// The regularised Biot-Savart factor of the Gaussian core (SPEC §3.2) is
//   A(rho) = q(rho)/rho^3,   q(rho) = erf(rho/sqrt2) - sqrt(2/pi) rho exp(-rho^2/2).
// It is approximated in two pieces, each a Chebyshev interpolant computed here in long double
// (libm erfl/expl and the positive power series of A, which has no cancellation):
//   rho <= 2.5 : A itself as a series in x = rho^2 on [0, 6.25];
//   rho >= 2.5 : W(rho)/rho with W = exp(rho^2/2) erfc(rho/sqrt2) + sqrt(2/pi) rho, as a series in
//                u = 1/rho on [1/9, 1/2.5], so that A = u^3 - exp(-rho^2/2) u^2 P(u).
// The tables hold the interpolants' power-basis coefficients in t (evaluated by Horner: one FMA per
// term). Run it to reproduce (and re-check) the tables and their maximum relative errors:
//   vortex_kernel_fit               the double tables (degrees 15 and 14);
//   vortex_kernel_fit float 7 6     the single-precision tables of the fast summation's near field
//                                   (P2PKernelFloat.hpp) at the given degrees, their errors
//                                   evaluated in float.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <vector>

namespace {

using LD = long double;
constexpr LD kPi = 3.141592653589793238462643383279502884L;

// A(rho) = sqrt(2/pi) exp(-rho^2/2) * sum_n rho^{2n} / (3*5*...*(2n+3)): all terms positive.
LD aSeries(LD rho) {
    const LD x = rho * rho;
    LD term = 1.0L / 3.0L;
    LD sum = term;
    for (int n = 1; n < 400 && term > 1e-30L * sum; ++n) {
        term *= x / (2 * n + 3);
        sum += term;
    }
    return std::sqrt(2.0L / kPi) * std::exp(-x / 2) * sum;
}

LD aExact(LD rho) {
    if (rho < 2) {
        return aSeries(rho);
    }
    const LD q =
        std::erf(rho / std::sqrt(2.0L)) - std::sqrt(2.0L / kPi) * rho * std::exp(-rho * rho / 2);
    return q / (rho * rho * rho);
}

LD wExact(LD rho) {
    return std::exp(rho * rho / 2) * std::erfc(rho / std::sqrt(2.0L)) + std::sqrt(2.0L / kPi) * rho;
}

std::vector<LD> chebyshev(const std::function<LD(LD)>& f, LD a, LD b, int n) {
    std::vector<LD> c(n, 0.0L);
    for (int j = 0; j < n; ++j) {
        const LD th = kPi * (j + 0.5L) / n;
        const LD v = f(a + (b - a) * (std::cos(th) + 1) / 2);
        for (int k = 0; k < n; ++k) {
            c[k] += 2.0L / n * v * std::cos(k * th);
        }
    }
    c[0] /= 2;
    return c;
}

// Power-basis coefficients a_j of sum_k c_k T_k(t) (T_k = 2t T_{k-1} - T_{k-2}).
std::vector<LD> powerBasis(const std::vector<LD>& c, int degree) {
    const int n = degree + 1;
    std::vector<std::vector<LD>> t(n, std::vector<LD>(n, 0.0L));
    t[0][0] = 1.0L;
    if (n > 1) {
        t[1][1] = 1.0L;
    }
    for (int k = 2; k < n; ++k) {
        for (int j = 0; j < n; ++j) {
            t[k][j] = -t[k - 2][j] + (j > 0 ? 2.0L * t[k - 1][j - 1] : 0.0L);
        }
    }
    std::vector<LD> a(n, 0.0L);
    for (int k = 0; k < n; ++k) {
        for (int j = 0; j < n; ++j) {
            a[j] += c[k] * t[k][j];
        }
    }
    return a;
}

/// Horner in the working precision F, the coefficients rounded to F.
template <typename F>
F horner(const std::vector<LD>& a, F t) {
    F p = static_cast<F>(a.back());
    for (int k = static_cast<int>(a.size()) - 2; k >= 0; --k) {
        p = p * t + static_cast<F>(a[k]);
    }
    return p;
}

template <typename F>
int fit(int smallDegree, int largeDegree, const char* format) {
    const int kSmallDegree = smallDegree;
    const int kLargeDegree = largeDegree;
    const LD rhoC = 2.5L;
    const LD rhoMax = 9.0L;
    const LD xb = rhoC * rhoC;
    const auto small = chebyshev([](LD x) { return aExact(std::sqrt(x)); }, 0.0L, xb, 96);
    const LD ua = 1 / rhoMax;
    const LD ub = 1 / rhoC;
    const auto large = chebyshev([](LD u) { return wExact(1 / u) * u; }, ua, ub, 96);
    const auto smallPower = powerBasis(small, kSmallDegree);
    const auto largePower = powerBasis(large, kLargeDegree);
    double errSmall = 0.0;
    double errLarge = 0.0;
    for (int i = 0; i <= 20000; ++i) {
        const LD x = xb * i / 20000;
        const F t = static_cast<F>((2 * x - xb) / xb);
        errSmall = std::fmax(
            errSmall, static_cast<double>(std::fabs(horner(smallPower, t) - aExact(std::sqrt(x))) /
                                          aExact(std::sqrt(x))));
        const LD r = rhoC + (rhoMax - rhoC) * i / 20000;
        const F tu = static_cast<F>((2 / r - (ua + ub)) / (ub - ua));
        const LD w = horner(largePower, tu) * r;
        errLarge = std::fmax(errLarge,
                             static_cast<double>(std::exp(-r * r / 2) * std::fabs(w - wExact(r)) /
                                                 (aExact(r) * r * r * r)));
    }
    std::printf("small (x = rho^2 in [0, %.4Lg]), degree %d, max rel err %.3g\n", xb, kSmallDegree,
                errSmall);
    for (int k = 0; k <= kSmallDegree; ++k) {
        std::printf(format, smallPower[k]);
    }
    std::printf("large (u = 1/rho in [1/9, 1/2.5]), degree %d, max rel err of A %.3g\n",
                kLargeDegree, errLarge);
    for (int k = 0; k <= kLargeDegree; ++k) {
        std::printf(format, largePower[k]);
    }
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc == 4 && std::strcmp(argv[1], "float") == 0) {
        return fit<float>(std::atoi(argv[2]), std::atoi(argv[3]), "    %.9Lef,\n");
    }
    return fit<double>(15, 14, "    %.20Le,\n");
}
