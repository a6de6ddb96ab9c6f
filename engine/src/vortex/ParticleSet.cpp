#include "mantafsi/vortex/ParticleSet.hpp"

#include <algorithm>

#include "mantafsi/core/Error.hpp"

namespace mantafsi::vortex {

void ParticleSet::reserve(std::size_t n) {
    for (auto* v : {&x_, &y_, &z_, &ax_, &ay_, &az_, &eps_, &vol_}) {
        v->reserve(n);
    }
}

void ParticleSet::clear() {
    for (auto* v : {&x_, &y_, &z_, &ax_, &ay_, &az_, &eps_, &vol_}) {
        v->clear();
    }
}

void ParticleSet::add(const Vec3& position, const Vec3& strength, Real eps, Real volume) {
    MANTAFSI_ASSERT(eps > 0.0, "core size eps = " << eps << " must be positive");
    x_.push_back(position.x);
    y_.push_back(position.y);
    z_.push_back(position.z);
    ax_.push_back(strength.x);
    ay_.push_back(strength.y);
    az_.push_back(strength.z);
    eps_.push_back(eps);
    vol_.push_back(volume > 0.0 ? volume : eps * eps * eps);
}

std::size_t ParticleSet::keepIf(const std::vector<char>& keep) {
    MANTAFSI_ASSERT(keep.size() == size(),
                    "keep.size() = " << keep.size() << ", size() = " << size());
    std::size_t out = 0;
    for (std::size_t i = 0; i < size(); ++i) {
        if (keep[i]) {
            x_[out] = x_[i];
            y_[out] = y_[i];
            z_[out] = z_[i];
            ax_[out] = ax_[i];
            ay_[out] = ay_[i];
            az_[out] = az_[i];
            eps_[out] = eps_[i];
            vol_[out] = vol_[i];
            ++out;
        }
    }
    const std::size_t removed = size() - out;
    for (auto* v : {&x_, &y_, &z_, &ax_, &ay_, &az_, &eps_, &vol_}) {
        v->resize(out);
    }
    return removed;
}

Vec3 ParticleSet::totalVorticity() const {
    Vec3 s;
    for (std::size_t i = 0; i < size(); ++i) {
        s += Vec3{ax_[i], ay_[i], az_[i]};
    }
    return s;
}

Real ParticleSet::medianCore() const {
    if (eps_.empty()) {
        return 0.0;
    }
    std::vector<Real> cores(eps_);
    const auto mid = cores.begin() + static_cast<std::ptrdiff_t>(cores.size() / 2);
    std::nth_element(cores.begin(), mid, cores.end());
    return *mid;
}

Vec3 ParticleSet::linearImpulse() const {
    Vec3 s;
    for (std::size_t i = 0; i < size(); ++i) {
        s += cross(Vec3{x_[i], y_[i], z_[i]}, Vec3{ax_[i], ay_[i], az_[i]});
    }
    return 0.5 * s;
}

}  // namespace mantafsi::vortex
