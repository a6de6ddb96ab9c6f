#include "mantafsi/interface/RbfMapping.hpp"

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "mantafsi/core/Error.hpp"

namespace mantafsi::coupling {

namespace {

using Matrix = Eigen::MatrixXd;
using Points = Eigen::Matrix<double, Eigen::Dynamic, 3>;

Points toMatrix(std::span<const Vec3> p) {
    Points m(static_cast<Eigen::Index>(p.size()), 3);
    for (std::size_t i = 0; i < p.size(); ++i) {
        m.row(static_cast<Eigen::Index>(i)) << p[i].x, p[i].y, p[i].z;
    }
    return m;
}

// Relative margin that puts the k-th neighbour strictly inside the support (phi(1) = 0).
constexpr double kSupportMargin = 1e-9;
// Sources closer than this fraction of the cloud's extent are treated as coincident.
constexpr double kCoincidentFraction = 1e-12;

}  // namespace

double wendlandC4(double R) {
    if (R >= 1.0) {
        return 0.0;
    }
    const double a = 1.0 - R;
    const double a2 = a * a;
    return a2 * a2 * a2 * (35.0 * R * R + 18.0 * R + 3.0);
}

struct RbfMapping::Impl {
    Matrix phi;  // targets x sources
    double radius = 0.0;
    int axes = 0;
    long nonZeros = 0;
    int minSeen = 0;
};

RbfMapping::RbfMapping(std::span<const Vec3> sources, std::span<const Vec3> targets,
                       const RbfMappingOptions& options)
    : impl_(std::make_unique<Impl>()) {
    if (sources.empty()) {
        throw std::invalid_argument("RbfMapping: the structure interface has no points; "
                                    "at least one source point is needed");
    }
    const Points xs = toMatrix(sources);
    const Points yt = toMatrix(targets);
    const Eigen::Index ns = xs.rows();
    const Eigen::Index nt = yt.rows();

    // Principal axes of the centred source coordinates: flat clouds lose polynomial axes.
    const Eigen::RowVector3d centre = xs.colwise().mean();
    const Points centred = xs.rowwise() - centre;
    Eigen::JacobiSVD<Matrix> svd(Matrix(centred), Eigen::ComputeThinV);
    const Eigen::VectorXd sigma = svd.singularValues();
    const double sigmaMax = sigma.size() > 0 ? sigma(0) : 0.0;
    std::vector<Eigen::Index> kept;
    for (Eigen::Index a = 0; a < sigma.size(); ++a) {
        if (sigmaMax > 0.0 && sigma(a) > options.flatnessTolerance * sigmaMax) {
            kept.push_back(a);
        }
    }
    impl_->axes = static_cast<int>(kept.size());
    // Polynomial coordinates scaled by the RMS extent so the least-squares matrix is O(1).
    const double scale = sigmaMax > 0.0 ? sigmaMax / std::sqrt(static_cast<double>(ns)) : 1.0;
    const Eigen::Index m = 1 + static_cast<Eigen::Index>(kept.size());
    auto basis = [&](const Points& p) {
        Matrix q(p.rows(), m);
        q.col(0).setOnes();
        for (std::size_t a = 0; a < kept.size(); ++a) {
            q.col(static_cast<Eigen::Index>(a) + 1) =
                ((p.rowwise() - centre) * svd.matrixV().col(kept[a])) / scale;
        }
        return q;
    };
    const Matrix qs = basis(xs);
    const Matrix qt = basis(yt);

    // Nearest-neighbour spacing among the sources; coincident points make the system singular.
    const double extent = std::max(std::sqrt(sigmaMax * sigmaMax / static_cast<double>(ns)) * 2.0,
                                   std::numeric_limits<double>::min());
    double spacingSum = 0.0;
    for (Eigen::Index i = 0; i < ns && ns > 1; ++i) {
        double nearest = std::numeric_limits<double>::infinity();
        for (Eigen::Index j = 0; j < ns; ++j) {
            if (j != i) {
                nearest = std::min(nearest, (xs.row(i) - xs.row(j)).norm());
            }
        }
        if (nearest <= kCoincidentFraction * extent) {
            std::ostringstream os;
            os << "RbfMapping: structure interface points " << i << " and a neighbour coincide (at "
               << xs(i, 0) << ", " << xs(i, 1) << ", " << xs(i, 2)
               << " m); remove duplicate interface points";
            throw std::invalid_argument(os.str());
        }
        spacingSum += nearest;
    }

    // Support-radius rule (documented on RbfMappingOptions).
    double radius = options.supportRadius;
    if (radius <= 0.0) {
        radius = ns > 1 ? options.supportFactor * spacingSum / static_cast<double>(ns) : 0.0;
        const Eigen::Index k =
            std::min<Eigen::Index>(std::max(options.minSourcesPerTarget, 1), ns);
        std::vector<double> d(static_cast<std::size_t>(ns));
        for (Eigen::Index i = 0; i < nt; ++i) {
            for (Eigen::Index j = 0; j < ns; ++j) {
                d[static_cast<std::size_t>(j)] = (yt.row(i) - xs.row(j)).norm();
            }
            std::nth_element(d.begin(), d.begin() + (k - 1), d.end());
            radius = std::max(radius, d[static_cast<std::size_t>(k - 1)] * (1.0 + kSupportMargin));
        }
        if (radius <= 0.0) {
            radius = 1.0;  // one source and targets on top of it: any radius gives the same Phi
        }
    }
    impl_->radius = radius;

    // Sparse SPD RBF system among the sources.
    std::vector<Eigen::Triplet<double>> triplets;
    for (Eigen::Index i = 0; i < ns; ++i) {
        for (Eigen::Index j = 0; j < ns; ++j) {
            const double v = wendlandC4((xs.row(i) - xs.row(j)).norm() / radius);
            if (v != 0.0) {
                triplets.emplace_back(i, j, v);
            }
        }
    }
    Eigen::SparseMatrix<double> system(ns, ns);
    system.setFromTriplets(triplets.begin(), triplets.end());
    impl_->nonZeros = system.nonZeros();
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(system);
    if (ldlt.info() != Eigen::Success) {
        throw NumericalError(FailureKind::LinearSolveFailed,
                             "RbfMapping: factorising the RBF system failed (support radius " +
                                 std::to_string(radius) + " m)");
    }

    // Least-squares projector P = Qs^+ (m x ns); the RBF part interpolates (I - Qs P) x.
    const Matrix projector = qs.colPivHouseholderQr().solve(Matrix::Identity(ns, ns));
    const Matrix remainder = Matrix::Identity(ns, ns) - qs * projector;
    const Matrix coefficients = ldlt.solve(remainder);
    if (ldlt.info() != Eigen::Success || !coefficients.allFinite()) {
        throw NumericalError(FailureKind::LinearSolveFailed,
                             "RbfMapping: solving the RBF system failed");
    }

    std::vector<Eigen::Triplet<double>> evalTriplets;
    int minSeen = nt > 0 ? std::numeric_limits<int>::max() : 0;
    for (Eigen::Index i = 0; i < nt; ++i) {
        int seen = 0;
        for (Eigen::Index j = 0; j < ns; ++j) {
            const double v = wendlandC4((yt.row(i) - xs.row(j)).norm() / radius);
            if (v != 0.0) {
                evalTriplets.emplace_back(i, j, v);
                ++seen;
            }
        }
        minSeen = std::min(minSeen, seen);
    }
    impl_->minSeen = minSeen;
    Eigen::SparseMatrix<double> evaluation(nt, ns);
    evaluation.setFromTriplets(evalTriplets.begin(), evalTriplets.end());
    impl_->phi = qt * projector + evaluation * coefficients;
    // Polynomial consistency: Phi Qs = Qt holds exactly in exact arithmetic, but the round-off of
    // (I - Qs P) x for a linear x is amplified by cond(M), which grows with (r_support /
    // spacing)^k (a 10x larger support cost 1e-5 relative error in linear reproduction). Adding
    // (Qt - Phi Qs) P restores Phi Qs = Qt to round-off; since P Qs = I it equals adding
    // A_t M^-1 (I - Qs P) Qs P, i.e. zero, so the mapping itself is unchanged.
    const Matrix defect = qt - impl_->phi * qs;
    impl_->phi += defect * projector;
}

RbfMapping::~RbfMapping() = default;
RbfMapping::RbfMapping(RbfMapping&&) noexcept = default;
RbfMapping& RbfMapping::operator=(RbfMapping&&) noexcept = default;

std::vector<Vec3> RbfMapping::mapConsistent(std::span<const Vec3> sourceValues) const {
    MANTAFSI_ASSERT(static_cast<Eigen::Index>(sourceValues.size()) == impl_->phi.cols(),
                    "values " << sourceValues.size() << ", sources " << impl_->phi.cols());
    const Points out = impl_->phi * toMatrix(sourceValues);
    std::vector<Vec3> result(static_cast<std::size_t>(out.rows()));
    for (Eigen::Index i = 0; i < out.rows(); ++i) {
        result[static_cast<std::size_t>(i)] = {out(i, 0), out(i, 1), out(i, 2)};
    }
    return result;
}

std::vector<Vec3> RbfMapping::mapConservative(std::span<const Vec3> targetValues) const {
    MANTAFSI_ASSERT(static_cast<Eigen::Index>(targetValues.size()) == impl_->phi.rows(),
                    "values " << targetValues.size() << ", targets " << impl_->phi.rows());
    const Points out = impl_->phi.transpose() * toMatrix(targetValues);
    std::vector<Vec3> result(static_cast<std::size_t>(out.rows()));
    for (Eigen::Index i = 0; i < out.rows(); ++i) {
        result[static_cast<std::size_t>(i)] = {out(i, 0), out(i, 1), out(i, 2)};
    }
    return result;
}

std::vector<double> RbfMapping::mapConsistent(std::span<const double> sourceValues) const {
    MANTAFSI_ASSERT(static_cast<Eigen::Index>(sourceValues.size()) == impl_->phi.cols(),
                    "values " << sourceValues.size() << ", sources " << impl_->phi.cols());
    const Eigen::VectorXd out =
        impl_->phi * Eigen::Map<const Eigen::VectorXd>(sourceValues.data(), impl_->phi.cols());
    return {out.data(), out.data() + out.size()};
}

std::vector<double> RbfMapping::mapConservative(std::span<const double> targetValues) const {
    MANTAFSI_ASSERT(static_cast<Eigen::Index>(targetValues.size()) == impl_->phi.rows(),
                    "values " << targetValues.size() << ", targets " << impl_->phi.rows());
    const Eigen::VectorXd out = impl_->phi.transpose() *
                                Eigen::Map<const Eigen::VectorXd>(targetValues.data(),
                                                                  impl_->phi.rows());
    return {out.data(), out.data() + out.size()};
}

double RbfMapping::weight(int target, int source) const {
    MANTAFSI_ASSERT(target >= 0 && target < impl_->phi.rows() && source >= 0 &&
                        source < impl_->phi.cols(),
                    "target " << target << ", source " << source);
    return impl_->phi(target, source);
}

int RbfMapping::sourceCount() const { return static_cast<int>(impl_->phi.cols()); }
int RbfMapping::targetCount() const { return static_cast<int>(impl_->phi.rows()); }
double RbfMapping::supportRadius() const { return impl_->radius; }
int RbfMapping::polynomialAxes() const { return impl_->axes; }
long RbfMapping::systemNonZeros() const { return impl_->nonZeros; }
int RbfMapping::minSourcesSeenByTarget() const { return impl_->minSeen; }

}  // namespace mantafsi::coupling
