#include "mantafsi/vortex/BiotSavart.hpp"

#include <cmath>
#include <limits>

#include "P2PKernel.hpp"
#include "mantafsi/core/Error.hpp"

namespace mantafsi::vortex {

void FieldSamples::reset(std::size_t n, const FieldRequest& request) {
    auto fill = [n](std::vector<Real>& v, bool on) {
        if (on) {
            v.assign(n, 0.0);
        } else {
            v.clear();
        }
    };
    for (auto& v : velocity) {
        fill(v, request.velocity);
    }
    for (auto& v : gradient) {
        fill(v, request.gradient);
    }
    for (auto& v : vorticity) {
        fill(v, request.vorticity);
    }
}

std::size_t FieldSamples::size() const {
    if (!velocity[0].empty()) {
        return velocity[0].size();
    }
    if (!gradient[0].empty()) {
        return gradient[0].size();
    }
    return vorticity[0].size();
}

void addDirect(const SourcesView& sources,
               const PointsView& targets,
               const FieldRequest& request,
               FieldSamples& out) {
    MANTAFSI_ASSERT(out.size() == targets.count || targets.count == 0,
                    "out.size() = " << out.size() << ", targets.count = " << targets.count);
    // Sources in Z-order: a block of them is compact, so the far blocks of a target skip the
    // small-rho interpolant of A (the result is the same sum in another order). The sort costs
    // about ten kernel pairs a source and saves about a tenth of a pair per target: it pays for
    // many targets only (the fast summation also sends a few targets against many sources).
    constexpr std::size_t kSortedFromTargets = 128;
    std::vector<std::size_t> order;
    if (targets.count >= kSortedFromTargets) {
        detail::mortonOrder(sources.x, sources.y, sources.z, sources.count, order);
    }
    detail::PreparedSources s;
    s.assign(sources, order.empty() ? nullptr : order.data());
    const auto nt = static_cast<std::ptrdiff_t>(targets.count);
#pragma omp parallel for schedule(static) if (nt * static_cast <std::ptrdiff_t>(sources.count) > \
                                              20000)
    for (std::ptrdiff_t i = 0; i < nt; ++i) {
        detail::TargetSums acc;
        // The reference: the Gaussian kernel for every pair, however far.
        detail::p2pRequest(request, s, 0, s.x.size(), targets.x[i], targets.y[i], targets.z[i],
                           std::numeric_limits<Real>::infinity(), acc);
        detail::store(request, acc, static_cast<std::size_t>(i), out);
    }
}

void addPseDirect(const ParticleSet& p,
                  Real nu,
                  std::vector<Real>& dax,
                  std::vector<Real>& day,
                  std::vector<Real>& daz) {
    const auto n = static_cast<std::ptrdiff_t>(p.size());
#pragma omp parallel for schedule(static) if (n > 150)
    for (std::ptrdiff_t i = 0; i < n; ++i) {
        Real d[3] = {0, 0, 0};
        detail::psePair(p.x().data(), p.y().data(), p.z().data(), p.ax().data(), p.ay().data(),
                        p.az().data(), p.eps().data(), p.volume().data(), 0, p.size(), p.x()[i],
                        p.y()[i], p.z()[i], p.ax()[i], p.ay()[i], p.az()[i], p.volume()[i],
                        p.eps()[i], d);
        dax[i] += nu * d[0];
        day[i] += nu * d[1];
        daz[i] += nu * d[2];
    }
}

std::vector<Real> qCriterion(const FieldSamples& field) {
    const std::size_t n = field.gradient[0].size();
    MANTAFSI_ASSERT(n == field.size(),
                    "gradient not evaluated: " << n << " of " << field.size() << " samples");
    std::vector<Real> q(n, 0.0);
    for (std::size_t k = 0; k < n; ++k) {
        Real s = 0.0;
        for (int i = 0; i < 3; ++i) {
            for (int j = 0; j < 3; ++j) {
                s += field.gradient[3 * i + j][k] * field.gradient[3 * j + i][k];
            }
        }
        q[k] = -0.5 * s;
    }
    return q;
}

Real relativeRms(const std::vector<const std::vector<Real>*>& a,
                 const std::vector<const std::vector<Real>*>& b) {
    MANTAFSI_ASSERT(a.size() == b.size(), "a.size() = " << a.size() << ", b.size() = " << b.size());
    long double num = 0.0L;
    long double den = 0.0L;
    for (std::size_t k = 0; k < a.size(); ++k) {
        MANTAFSI_ASSERT(a[k]->size() == b[k]->size(),
                        "array " << k << ": " << a[k]->size() << " vs " << b[k]->size());
        for (std::size_t i = 0; i < a[k]->size(); ++i) {
            const long double d = (*a[k])[i] - (*b[k])[i];
            num += d * d;
            den += static_cast<long double>((*b[k])[i]) * (*b[k])[i];
        }
    }
    return den > 0.0L ? static_cast<Real>(std::sqrt(num / den)) : static_cast<Real>(std::sqrt(num));
}

}  // namespace mantafsi::vortex
