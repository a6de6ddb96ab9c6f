#include "mantafsi/panel/PanelSolver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <string>
#include <utility>

#include "mantafsi/core/Error.hpp"

namespace mantafsi::panel {
namespace {

Eigen::Vector3d toEigen(const Vec3& v) {
    return {v.x, v.y, v.z};
}
Vec3 toVec(const Eigen::Vector3d& v) {
    return {v.x(), v.y(), v.z()};
}

Vec3 spanAt(std::span<const Vec3> s, std::size_t i) {
    return s.empty() ? Vec3{} : s[i];
}

// Relative change of the Kutta row length that forces its influence to be recomputed.
constexpr Real kKuttaLengthChange = 1e-12;

Real secondsSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<Real>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

PanelSolver::PanelSolver(const geometry::SurfaceMesh& mesh, PanelOptions options)
    : opt_(options),
      symmetric_(mesh.symmetricAboutY0),
      panels_(mesh.panels),
      nodes_(mesh.nodes),
      referenceNodes_(mesh.nodes) {
    if (mesh.panels.empty()) {
        throw NumericalError(FailureKind::LinearSolveFailed, "panel mesh has no panels");
    }
    for (const auto& p : panels_) {
        for (int k : p) {
            MANTAFSI_ASSERT(k >= 0 && k < nodeCount(),
                            "panel node index " << k << " of " << nodeCount());
        }
    }
    updateGeometry();
    const Real tol = defaultMergeTolerance(mesh);
    bodySize_ = tol / 1e-9;
    adjacency_ = buildEdgeAdjacency(mesh, tol);

    switch (opt_.trailingEdge) {
        case TrailingEdgeSource::FromMesh:
            te_ = mesh.trailingEdge;
            break;
        case TrailingEdgeSource::Detect:
            te_ = detectTrailingEdge(mesh, opt_.maxWedgeAngle, opt_.wakeDirection);
            break;
        case TrailingEdgeSource::None:
            break;
    }

    // Wake stations: one per distinct (merged) trailing-edge node, so neighbouring wake panels
    // share their side nodes and the wake sheet is watertight along the span.
    std::map<int, int> stationOf;
    auto station = [&](int node) {
        const int m = adjacency_.mergedNode[static_cast<std::size_t>(node)];
        auto [it, inserted] = stationOf.emplace(m, static_cast<int>(stationNode_.size()));
        if (inserted) {
            stationNode_.push_back(node);
        }
        return it->second;
    };
    const Vec3 d = normalized(opt_.wakeDirection);
    teNeighbour_.assign(panels_.size() * 4, 0);
    for (const auto& seg : te_) {
        MANTAFSI_ASSERT(seg.upperPanel >= 0 && seg.upperPanel < panelCount() &&
                            seg.lowerPanel >= 0 && seg.lowerPanel < panelCount(),
                        "trailing-edge panels " << seg.upperPanel << ", " << seg.lowerPanel);
        int a = station(seg.nodeA);
        int b = station(seg.nodeB);
        // Orient the wake panel so its normal points to the upper side: then the potential jump
        // across it, φ(upper) − φ(lower), is μ_upper − μ_lower (the Kutta condition).
        const Vec3 A = nodes_[stationNode_[a]];
        const Vec3 Bn = nodes_[stationNode_[b]];
        const Real len = norm(Bn - A);
        const PanelShape trial = makePanelShape(A, A + d * len, Bn + d * len, Bn);
        if (dot(trial.normal, shapes_[seg.upperPanel].normal) < 0.0) {
            std::swap(a, b);
        }
        teStation_.push_back({a, b});
        for (int e = 0; e < 4; ++e) {
            if (adjacency_.neighbour[seg.upperPanel][e] == seg.lowerPanel) {
                teNeighbour_[static_cast<std::size_t>(seg.upperPanel) * 4 + e] = 1;
            }
            if (adjacency_.neighbour[seg.lowerPanel][e] == seg.upperPanel) {
                teNeighbour_[static_cast<std::size_t>(seg.lowerPanel) * 4 + e] = 1;
            }
        }
    }
}

void PanelSolver::updateGeometry() {
    const std::size_t n = panels_.size();
    shapes_.resize(n);
    cx_.resize(n), cy_.resize(n), cz_.resize(n), nx_.resize(n), ny_.resize(n), nz_.resize(n);
    area_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        const auto& p = panels_[i];
        shapes_[i] = makePanelShape(nodes_[p[0]], nodes_[p[1]], nodes_[p[2]], nodes_[p[3]]);
        const PanelShape& s = shapes_[i];
        if (!(s.area > 0.0)) {
            throw NumericalError(FailureKind::NonFinite,
                                 "panel " + std::to_string(i) + " has zero or non-finite area");
        }
        cx_[i] = s.centroid.x, cy_[i] = s.centroid.y, cz_[i] = s.centroid.z;
        nx_[i] = s.normal.x, ny_[i] = s.normal.y, nz_[i] = s.normal.z;
        area_[i] = s.area;
    }
}

void PanelSolver::setNodePositions(std::span<const Vec3> nodes) {
    MANTAFSI_ASSERT(static_cast<int>(nodes.size()) == nodeCount(),
                    "got " << nodes.size() << " nodes, mesh has " << nodeCount());
    nodes_.assign(nodes.begin(), nodes.end());
    updateGeometry();
}

std::vector<Vec3> PanelSolver::panelVelocityFromNodes(std::span<const Vec3> nodeVelocity) const {
    MANTAFSI_ASSERT(static_cast<int>(nodeVelocity.size()) == nodeCount(),
                    "got " << nodeVelocity.size() << " node velocities, mesh has " << nodeCount());
    std::vector<Vec3> v(panels_.size());
    for (std::size_t i = 0; i < panels_.size(); ++i) {
        const auto& p = panels_[i];
        if (shapes_[i].triangle) {
            v[i] = (nodeVelocity[p[0]] + nodeVelocity[p[1]] + nodeVelocity[p[2]]) / 3.0;
        } else {
            v[i] = (nodeVelocity[p[0]] + nodeVelocity[p[1]] + nodeVelocity[p[2]] +
                    nodeVelocity[p[3]]) /
                   4.0;
        }
    }
    return v;
}

namespace {

/// Kabsch (1976): the rotation R and translation t with to ≈ R from + t in least squares.
void bestFitMotion(const std::vector<Vec3>& from,
                   const std::vector<Vec3>& to,
                   Eigen::Matrix3d& rotation,
                   Eigen::Vector3d& translation) {
    const std::size_t n = from.size();
    Eigen::Vector3d c0 = Eigen::Vector3d::Zero();
    Eigen::Vector3d c1 = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < n; ++k) {
        c0 += toEigen(from[k]);
        c1 += toEigen(to[k]);
    }
    c0 /= static_cast<Real>(n);
    c1 /= static_cast<Real>(n);
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    for (std::size_t k = 0; k < n; ++k) {
        H += (toEigen(from[k]) - c0) * (toEigen(to[k]) - c1).transpose();
    }
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::Matrix3d& U = svd.matrixU();
    const Eigen::Matrix3d& V = svd.matrixV();
    Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
    D(2, 2) = (V * U.transpose()).determinant() < 0.0 ? -1.0 : 1.0;
    rotation = V * D * U.transpose();
    translation = c1 - rotation * c0;
}

}  // namespace

bool PanelSolver::movedRigidly() const {
    Eigen::Matrix3d rotation;
    Eigen::Vector3d t;
    bestFitMotion(assembledNodes_, nodes_, rotation, t);
    const Real tol = opt_.rigidTolerance * bodySize_;
    Real residual = 0.0;
    for (std::size_t k = 0; k < nodes_.size(); ++k) {
        residual = std::max(
            residual, (rotation * toEigen(assembledNodes_[k]) + t - toEigen(nodes_[k])).norm());
    }
    if (residual > tol) {
        return false;
    }
    // With a mirror image the motion must keep the plane y = 0 in place, or the image would
    // not move as the mirror of the body.
    if (symmetric_ &&
        (std::abs(rotation(1, 1) - 1.0) > opt_.rigidTolerance || std::abs(t.y()) > tol)) {
        return false;
    }
    return true;
}

Real PanelSolver::kuttaLength(const StepInput& input) const {
    if (opt_.steady) {
        return opt_.steadyWakeLength > 0.0 ? opt_.steadyWakeLength : 50.0 * bodySize_;
    }
    MANTAFSI_ASSERT(input.dt > 0.0, "unsteady solve needs dt > 0, got " << input.dt);
    const Real L = opt_.kuttaRowFactor * norm(input.freeStream) * input.dt;
    MANTAFSI_ASSERT(te_.empty() || L > 0.0,
                    "Kutta row length " << L << " m: needs |V∞| > 0 and kuttaRowFactor > 0");
    return L;
}

std::vector<Vec3> PanelSolver::kuttaEndLine(const Eigen::Matrix3d& rotation, Real length) const {
    const Vec3 d = normalized(toVec(rotation * toEigen(opt_.wakeDirection)));
    std::vector<Vec3> line(stationNode_.size());
    for (std::size_t s = 0; s < stationNode_.size(); ++s) {
        line[s] = nodes_[stationNode_[s]] + d * length;
    }
    return line;
}

void PanelSolver::buildKuttaRow(const Eigen::Matrix3d& rotation,
                                Real length,
                                std::vector<PanelShape>& row) const {
    const std::vector<Vec3> end = kuttaEndLine(rotation, length);
    row.resize(te_.size());
    for (std::size_t s = 0; s < te_.size(); ++s) {
        const auto [a, b] = teStation_[s];
        row[s] = makePanelShape(nodes_[stationNode_[a]], end[a], end[b], nodes_[stationNode_[b]]);
    }
}

void PanelSolver::foldKutta(Eigen::MatrixXd& A, const Eigen::MatrixXd& C) const {
    for (std::size_t s = 0; s < te_.size(); ++s) {
        A.col(te_[s].upperPanel) += C.col(static_cast<Eigen::Index>(s));
        A.col(te_[s].lowerPanel) -= C.col(static_cast<Eigen::Index>(s));
    }
}

void PanelSolver::assemble() {
    const int n = panelCount();
    Abody_.resize(n, n);
    B_.resize(n, n);
    const Real far = opt_.farFieldRatio;
    const bool sym = symmetric_;
    // Column j: influence of panel j (and its mirror image, evaluated as panel j seen from the
    // mirrored collocation point) on every collocation point i.
#pragma omp parallel for schedule(dynamic, 8)
    for (int j = 0; j < n; ++j) {
        const PanelShape& pj = shapes_[static_cast<std::size_t>(j)];
        for (int i = 0; i < n; ++i) {
            const Vec3 x{cx_[i], cy_[i], cz_[i]};
            Real s = 0.0;
            Real d = 0.0;
            panelPotentials(pj, x, far, s, d);
            if (i == j) {
                d = kDoubletSelfInfluence;
            }
            if (sym) {
                Real si = 0.0;
                Real di = 0.0;
                panelPotentials(pj, mirrorY(x), far, si, di);
                s += si;
                d += di;
            }
            Abody_(i, j) = d;
            B_(i, j) = s;
        }
    }
    assembledNodes_ = nodes_;
    ++assemblies_;
}

StepResult PanelSolver::solve(const StepInput& input) {
    const int n = panelCount();
    const auto un = static_cast<std::size_t>(n);
    MANTAFSI_ASSERT(
        input.panelVelocity.empty() || input.panelVelocity.size() == un,
        "panelVelocity has " << input.panelVelocity.size() << " entries, expected " << n);
    MANTAFSI_ASSERT(
        input.externalVelocity.empty() || input.externalVelocity.size() == un,
        "externalVelocity has " << input.externalVelocity.size() << " entries, expected " << n);
    StepResult out;
    const auto tStart = std::chrono::steady_clock::now();
    const Real L = te_.empty() ? 0.0 : kuttaLength(input);

    // 1. Matrices: reuse while the body moved rigidly since the last assembly. The body's
    // rotation (which turns the Kutta row with it) is the best fit from the reference mesh to
    // the nodes now, never a product of fits between successive solves: for a deforming body
    // that product depends on the sequence of shapes solved before, and the coupling
    // iterations need the same nodes to give the same solution whatever came before.
    const bool rigid = !assembledNodes_.empty() && movedRigidly();
    {
        Eigen::Vector3d t;
        bestFitMotion(referenceNodes_, nodes_, rotation_, t);
    }
    bool matrixChanged = false;
    if (!rigid) {
        const auto t0 = std::chrono::steady_clock::now();
        assemble();
        out.assemblySeconds = secondsSince(t0);
        out.reassembled = true;
        matrixChanged = true;
    }
    if (!te_.empty() &&
        (matrixChanged || std::abs(L - assembledKuttaLength_) > kKuttaLengthChange * L)) {
        std::vector<PanelShape> row;
        buildKuttaRow(rotation_, L, row);
        const int ns = static_cast<int>(te_.size());
        C_.resize(n, ns);
#pragma omp parallel for schedule(static)
        for (int i = 0; i < n; ++i) {
            const Vec3 x{cx_[i], cy_[i], cz_[i]};
            for (int s = 0; s < ns; ++s) {
                C_(i, s) = doubletPotentialWithImage(row[static_cast<std::size_t>(s)], x);
            }
        }
        assembledKuttaLength_ = L;
        matrixChanged = true;
    }
    if (matrixChanged) {
        A_ = Abody_;
        foldKutta(A_, C_);
        luMatchesA_ = false;
    }
    lastKuttaLength_ = L;

    // 2. Sources from the zero-normal-flow condition, σ = −(V∞ − V_body + V_ext)·n.
    out.sigma.resize(un);
    for (std::size_t i = 0; i < un; ++i) {
        const Vec3 rel3 =
            input.freeStream - spanAt(input.panelVelocity, i) + spanAt(input.externalVelocity, i);
        out.sigma[i] = -dot(rel3, shapes_[i].normal);
    }
    Eigen::Map<const Eigen::VectorXd> sigma(out.sigma.data(), n);
    Eigen::VectorXd rhs = -(B_ * sigma);

    // 3. Free wake rows (known strengths) on the right-hand side.
    const int rows = wakeRowCount();
    const int ns = wakeSegmentCount();
    if (rows > 0) {
        std::vector<PanelShape> wake(static_cast<std::size_t>(rows * ns));
        std::vector<Real> wmu(wake.size());
        for (int r = 0; r < rows; ++r) {
            for (int s = 0; s < ns; ++s) {
                wake[static_cast<std::size_t>(r * ns + s)] = wakePanel(r, s);
                wmu[static_cast<std::size_t>(r * ns + s)] = rowMu_[r][s];
            }
        }
        const int nw = static_cast<int>(wake.size());
#pragma omp parallel for schedule(static)
        for (int i = 0; i < n; ++i) {
            const Vec3 x{cx_[i], cy_[i], cz_[i]};
            Real acc = 0.0;
            for (int w = 0; w < nw; ++w) {
                acc += doubletPotentialWithImage(wake[w], x) * wmu[w];
            }
            rhs(i) -= acc;
        }
    }

    // 4. Linear solve: LU when it matches the matrix, else GMRES preconditioned by the old LU.
    Eigen::VectorXd mu = rhs;
    if (luMatchesA_) {
        lu_.solveInPlace(mu);
    } else {
        bool done = false;
        if (lu_.valid() && lu_.size() == n) {
            mu.setZero();
            if (!mu_.empty()) {
                mu = Eigen::Map<const Eigen::VectorXd>(mu_.data(), n);
            }
            const GmresReport rep = gmres(
                [this](const Eigen::VectorXd& v, Eigen::VectorXd& o) { o.noalias() = A_ * v; },
                [this](Eigen::VectorXd& v) { lu_.solveInPlace(v); }, rhs, mu, opt_.gmresTolerance,
                opt_.gmresMaxIterations, opt_.gmresRestart);
            out.gmresIterations = rep.iterations;
            done = rep.converged && rep.iterations <= opt_.refactorAfterIterations;
            if (!done && !rep.converged) {
                mu = rhs;
            }
            if (rep.converged && !done) {
                done = true;  // solution is good; refactor so the next solves are cheap again
                const auto t0 = std::chrono::steady_clock::now();
                lu_.factor(A_);
                out.factorSeconds = secondsSince(t0);
                ++factorizations_;
                luMatchesA_ = true;
                out.refactored = true;
            }
        }
        if (!done) {
            const auto t0 = std::chrono::steady_clock::now();
            lu_.factor(A_);
            out.factorSeconds = secondsSince(t0);
            ++factorizations_;
            luMatchesA_ = true;
            out.refactored = true;
            mu = rhs;
            lu_.solveInPlace(mu);
        }
    }
    if (!std::isfinite(mu.squaredNorm())) {
        throw NumericalError(FailureKind::NonFinite, "panel solve produced non-finite doublets");
    }
    out.mu.assign(mu.data(), mu.data() + n);
    out.kuttaMu.resize(te_.size());
    for (std::size_t s = 0; s < te_.size(); ++s) {
        out.kuttaMu[s] = out.mu[te_[s].upperPanel] - out.mu[te_[s].lowerPanel];
    }
    mu_ = out.mu;
    sigma_ = out.sigma;
    kuttaMu_ = out.kuttaMu;

    // 5. ∂μ/∂t by backward differences along the (moving) panels.
    out.dmudt.assign(un, 0.0);
    if (!opt_.steady && !muHistory_.empty()) {
        const Real dt = input.dt;
        const bool bdf2 = opt_.timeDerivativeOrder >= 2 && muHistory_.size() >= 2 &&
                          std::abs(dtHistory_[0] - dt) <= 1e-12 * dt;
        for (std::size_t i = 0; i < un; ++i) {
            out.dmudt[i] =
                bdf2 ? (3.0 * out.mu[i] - 4.0 * muHistory_[0][i] + muHistory_[1][i]) / (2.0 * dt)
                     : (out.mu[i] - muHistory_[0][i]) / dt;
        }
    }

    // 6. Surface velocity, unsteady Bernoulli (Katz & Plotkin 2001, eq. 13.28, with the
    // local undisturbed velocity including V_ext): p − p∞ = ½ρ(|V_ref|² − |q_t|²) − ρ ∂μ/∂t,
    // V_ref = V∞ + V_ext − V_body, q_t = tangential part of V_ref + ∇_s μ.
    std::vector<Vec3> grad;
    surfaceGradient(out.mu, grad);
    out.surfaceVelocity.resize(un);
    out.pressure.resize(un);
    out.cp.resize(un);
    out.panelForce.resize(un);
    const Real rho = opt_.density;
    const Real qinf = 0.5 * rho * norm2(input.freeStream);
    for (std::size_t i = 0; i < un; ++i) {
        const Vec3& nrm = shapes_[i].normal;
        const Vec3 vref =
            input.freeStream + spanAt(input.externalVelocity, i) - spanAt(input.panelVelocity, i);
        const Vec3 qt = vref - nrm * dot(vref, nrm) + grad[i];
        out.surfaceVelocity[i] = qt;
        const Real potential = 0.5 * rho * (norm2(vref) - norm2(qt)) - rho * out.dmudt[i];
        const bool boils = potential < opt_.vapourGaugePressure;
        const Real dp = boils && opt_.floorAtVapourPressure ? opt_.vapourGaugePressure : potential;
        if (out.minimumPressurePanel < 0 || potential < out.minimumPressure) {
            out.minimumPressure = potential;
            out.minimumPressurePanel = static_cast<int>(i);
        }
        out.pressure[i] = dp;
        out.cp[i] = qinf > 0.0 ? dp / qinf : 0.0;
        out.panelForce[i] = nrm * (-dp * shapes_[i].area);
        out.force += out.panelForce[i];
        if (boils) {
            ++out.panelsBelowVapour;
            out.forceBelowVapourWithImage += out.panelForce[i];
        }
    }
    const auto withImage = [this](const Vec3& f) { return symmetric_ ? Vec3{2.0 * f.x, 0.0, 2.0 * f.z} : f; };
    out.forceWithImage = withImage(out.force);
    out.forceBelowVapourWithImage = withImage(out.forceBelowVapourWithImage);
    out.totalSeconds = secondsSince(tStart);
    return out;
}

void PanelSolver::surfaceGradient(const std::vector<Real>& mu, std::vector<Vec3>& grad) const {
    // Least squares over the edge neighbours in the tangent plane of each panel:
    // μ_j − μ_i ≈ ∇_s μ · (c_j − c_i)_t. Neighbours across a Kutta edge are left out (μ jumps
    // there by the wake strength); across the symmetry plane the neighbour is the panel's own
    // image (same μ, mirrored centroid), which enforces ∂μ/∂y = 0 on the plane.
    const int n = panelCount();
    grad.assign(static_cast<std::size_t>(n), Vec3{});
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; ++i) {
        const Vec3 c = centroid(i);
        const Vec3 nrm = normal(i);
        Real m11 = 0.0, m12 = 0.0, m22 = 0.0, r1 = 0.0, r2 = 0.0;
        Vec3 e1{}, e2{};
        bool basis = false;
        for (int e = 0; e < 4; ++e) {
            const int j = adjacency_.neighbour[i][e];
            if (j == kNoNeighbour || teNeighbour_[static_cast<std::size_t>(i) * 4 + e]) {
                continue;
            }
            const Vec3 cj = j == kMirrorNeighbour ? mirrorY(c) : centroid(j);
            const Real dmu = j == kMirrorNeighbour ? 0.0 : mu[j] - mu[i];
            // Unfold the neighbour into the tangent plane: projected direction, full distance.
            // Plain projection shortens the distance by the cosine of the turning angle, a
            // first-order error on strongly curved, coarsely resolved noses.
            Vec3 dx = cj - c;
            const Real dist = norm(dx);
            dx = normalized(dx - nrm * dot(dx, nrm)) * dist;
            if (!basis) {
                e1 = normalized(dx);
                e2 = cross(nrm, e1);
                basis = true;
            }
            const Real a = dot(dx, e1);
            const Real b = dot(dx, e2);
            m11 += a * a, m12 += a * b, m22 += b * b;
            r1 += a * dmu, r2 += b * dmu;
        }
        if (!basis) {
            continue;
        }
        const Real det = m11 * m22 - m12 * m12;
        Real g1 = 0.0;
        Real g2 = 0.0;
        if (det > 1e-12 * (m11 + m22) * (m11 + m22)) {
            g1 = (m22 * r1 - m12 * r2) / det;
            g2 = (m11 * r2 - m12 * r1) / det;
        } else if (m11 > 0.0) {
            g1 = r1 / m11;  // one usable direction only: gradient along it
        }
        grad[static_cast<std::size_t>(i)] = e1 * g1 + e2 * g2;
    }
}

PanelShape PanelSolver::wakePanel(int row, int segment) const {
    const auto [a, b] = teStation_[static_cast<std::size_t>(segment)];
    const std::vector<Vec3>& down = freeLines_[static_cast<std::size_t>(row)];
    if (row == 0) {
        const std::vector<Vec3> up = kuttaEndLine(rotation_, lastKuttaLength_);
        return makePanelShape(up[a], down[a], down[b], up[b]);
    }
    const std::vector<Vec3>& up = freeLines_[static_cast<std::size_t>(row - 1)];
    return makePanelShape(up[a], down[a], down[b], up[b]);
}

void PanelSolver::acceptStep(const StepResult& result,
                             Real dt,
                             const WakeVelocityFunction& wakeVelocity) {
    MANTAFSI_ASSERT(static_cast<int>(result.mu.size()) == panelCount(),
                    "result has " << result.mu.size() << " panels");
    if (opt_.steady) {
        return;
    }
    MANTAFSI_ASSERT(dt > 0.0, "dt " << dt);
    muHistory_.insert(muHistory_.begin(), result.mu);
    dtHistory_.insert(dtHistory_.begin(), dt);
    if (muHistory_.size() > 2) {
        muHistory_.pop_back();
        dtHistory_.pop_back();
    }
    if (te_.empty()) {
        return;
    }
    {
        WakeState state;
        state.collocation.resize(shapes_.size());
        for (int i = 0; i < panelCount(); ++i) {
            state.collocation[static_cast<std::size_t>(i)] = centroid(i);
        }
        state.rows.emplace_back();
        buildKuttaRow(rotation_, lastKuttaLength_, state.rows.back());
        for (int r = 0; r < wakeRowCount(); ++r) {
            state.rows.emplace_back();
            for (int s = 0; s < wakeSegmentCount(); ++s) {
                state.rows.back().push_back(wakePanel(r, s));
            }
        }
        wakeHistory_.insert(wakeHistory_.begin(), std::move(state));
        wakeHistory_.resize(muHistory_.size());
    }
    // Move every free wake node, plus the end of this step's Kutta row, which becomes the
    // downstream edge of the newest free row (its upstream edge stays attached to the body).
    const std::size_t nst = stationNode_.size();
    std::vector<Vec3> pts = kuttaEndLine(rotation_, lastKuttaLength_);
    for (const auto& line : freeLines_) {
        pts.insert(pts.end(), line.begin(), line.end());
    }
    std::vector<Vec3> vel(pts.size());
    wakeVelocity(pts, vel);
    for (std::size_t k = 0; k < pts.size(); ++k) {
        pts[k] += vel[k] * dt;
    }
    for (std::size_t r = 0; r < freeLines_.size(); ++r) {
        std::copy(pts.begin() + static_cast<std::ptrdiff_t>((r + 1) * nst),
                  pts.begin() + static_cast<std::ptrdiff_t>((r + 2) * nst), freeLines_[r].begin());
    }
    freeLines_.insert(
        freeLines_.begin(),
        std::vector<Vec3>(pts.begin(), pts.begin() + static_cast<std::ptrdiff_t>(nst)));
    rowMu_.insert(rowMu_.begin(), result.kuttaMu);
}

Real PanelSolver::doubletPotentialWithImage(const PanelShape& p, const Vec3& x) const {
    Real d = doubletPotential(p, x, opt_.farFieldRatio);
    if (symmetric_) {
        d += doubletPotential(p, mirrorY(x), opt_.farFieldRatio);
    }
    return d;
}

void PanelSolver::removeFromMuHistory(int firstRow, int endRow) {
    const int n = panelCount();
    for (std::size_t h = 0; h < muHistory_.size() && h < wakeHistory_.size(); ++h) {
        const WakeState& state = wakeHistory_[h];
        // Free row r now was entry r - h of the wake that history entry h was solved with
        // (entry 0: the Kutta row; acceptStep has shed one row since entry 0 was solved).
        std::vector<const PanelShape*> shapes;
        std::vector<Real> strengths;
        for (int r = firstRow; r < endRow; ++r) {
            const int entry = r - static_cast<int>(h);
            if (entry < 0 || entry >= static_cast<int>(state.rows.size())) {
                continue;
            }
            const auto& row = state.rows[static_cast<std::size_t>(entry)];
            for (std::size_t s = 0; s < row.size(); ++s) {
                shapes.push_back(&row[s]);
                strengths.push_back(rowMu_[static_cast<std::size_t>(r)][s]);
            }
        }
        std::vector<Real>& mu = muHistory_[h];
        const auto nw = static_cast<std::ptrdiff_t>(shapes.size());
        // The same sum the solve put on its right-hand side (or, for the Kutta row, into A).
#pragma omp parallel for schedule(static)
        for (int i = 0; i < n; ++i) {
            const Vec3& x = state.collocation[static_cast<std::size_t>(i)];
            Real phi = 0.0;
            for (std::ptrdiff_t w = 0; w < nw; ++w) {
                phi += doubletPotentialWithImage(*shapes[static_cast<std::size_t>(w)], x) *
                       strengths[static_cast<std::size_t>(w)];
            }
            mu[static_cast<std::size_t>(i)] -= phi;
        }
    }
}

WakeParticles PanelSolver::convertOldestWakeRows(int rowsToKeep, Real coreSize, bool includeImage, Real maxSpacing) {
    WakeParticles out;
    rowsToKeep = std::max(rowsToKeep, 0);
    const int rows = wakeRowCount();
    if (rows <= rowsToKeep) {
        return out;
    }
    // Edge keys: spanwise edge (line, segment) on wake line `line` (line r + 1 is the downstream
    // edge of row r) and side edge (row, station). Each edge accumulates Γ l from the rings of
    // the converted panels that contain it; keys keep the output deterministic.
    struct Acc {
        Vec3 a{}, b{};  // the edge's end points
        Vec3 alpha{};
        Real length = 0.0;
    };
    std::map<std::pair<int, int>, Acc> spanwise;
    std::map<std::pair<int, int>, Acc> side;
    const int ns = wakeSegmentCount();
    for (int r = rowsToKeep; r < rows; ++r) {
        for (int s = 0; s < ns; ++s) {
            const PanelShape p = wakePanel(r, s);
            const Real gamma = -rowMu_[r][s];  // ring circulation along the node order
            const auto [a, b] = teStation_[static_cast<std::size_t>(s)];
            // Node order p0 = up(a), p1 = down(a), p2 = down(b), p3 = up(b).
            const std::array<std::pair<int, int>, 4> from{{{0, 1}, {1, 2}, {2, 3}, {3, 0}}};
            for (int e = 0; e < 4; ++e) {
                const Vec3 A = p.node[from[e].first];
                const Vec3 B = p.node[from[e].second];
                Acc* acc = nullptr;
                switch (e) {
                    case 0:
                        acc = &side[{r, a}];
                        break;
                    case 1:
                        acc = &spanwise[{r + 1, s}];
                        break;
                    case 2:
                        acc = &side[{r, b}];
                        break;
                    default:
                        acc = &spanwise[{r, s}];
                        break;
                }
                acc->a = A;
                acc->b = B;
                acc->length = norm(B - A);
                acc->alpha += (B - A) * gamma;
            }
        }
    }
    auto emit = [&](const Acc& acc) {
        if (acc.alpha == Vec3{}) {
            return;
        }
        const int pieces = maxSpacing > 0.0 ? std::max(1, static_cast<int>(std::ceil(acc.length / maxSpacing))) : 1;
        for (int k = 0; k < pieces; ++k) {
            out.position.push_back(acc.a + (acc.b - acc.a) * ((k + 0.5) / pieces));
            out.alpha.push_back(acc.alpha * (1.0 / pieces));
            out.coreSize.push_back(coreSize > 0.0 ? coreSize : acc.length / pieces);
        }
    };
    for (const auto& [key, acc] : spanwise) {
        emit(acc);
    }
    for (const auto& [key, acc] : side) {
        emit(acc);
    }
    if (includeImage && symmetric_) {
        const std::size_t m = out.position.size();
        for (std::size_t k = 0; k < m; ++k) {
            out.position.push_back(mirrorY(out.position[k]));
            out.alpha.push_back({-out.alpha[k].x, out.alpha[k].y, -out.alpha[k].z});
            out.coreSize.push_back(out.coreSize[k]);
        }
    }
    removeFromMuHistory(rowsToKeep, rows);
    freeLines_.resize(static_cast<std::size_t>(rowsToKeep));
    rowMu_.resize(static_cast<std::size_t>(rowsToKeep));
    return out;
}

PanelField PanelSolver::field() const {
    MANTAFSI_ASSERT(mu_.size() == shapes_.size(), "field() needs a solve() first");
    std::vector<PanelField::Element> elements;
    elements.reserve(shapes_.size() + kuttaMu_.size() + static_cast<std::size_t>(wakeRowCount() * wakeSegmentCount()));
    for (std::size_t j = 0; j < shapes_.size(); ++j) {
        elements.push_back({shapes_[j], sigma_[j], mu_[j]});
    }
    if (!te_.empty()) {
        std::vector<PanelShape> kutta;
        buildKuttaRow(rotation_, lastKuttaLength_, kutta);
        for (std::size_t s = 0; s < kutta.size(); ++s) {
            elements.push_back({kutta[s], 0.0, kuttaMu_[s]});
        }
        for (int r = 0; r < wakeRowCount(); ++r) {
            for (int s = 0; s < wakeSegmentCount(); ++s) {
                elements.push_back({wakePanel(r, s), 0.0, rowMu_[r][s]});
            }
        }
    }
    return PanelField(std::move(elements), symmetric_, opt_.farFieldRatio, opt_.edgeCoreRadius);
}

void PanelSolver::inducedVelocity(std::span<const Vec3> points, std::span<Vec3> velocity) const {
    field().velocity(points, velocity);
}

void PanelSolver::inducedVelocityGradient(std::span<const Vec3> points,
                                          std::span<std::array<Real, 9>> gradient,
                                          Real step) const {
    MANTAFSI_ASSERT(points.size() == gradient.size(),
                    "points " << points.size() << " gradient " << gradient.size());
    const Real h = step > 0.0 ? step : 1e-4 * bodySize_;
    std::vector<Vec3> probe;
    probe.reserve(6 * points.size());
    for (const Vec3& x : points) {
        for (int b = 0; b < 3; ++b) {
            Vec3 dx{};
            dx[b] = h;
            probe.push_back(x + dx);
            probe.push_back(x - dx);
        }
    }
    std::vector<Vec3> u(probe.size());
    inducedVelocity(probe, u);
    for (std::size_t k = 0; k < points.size(); ++k) {
        for (int b = 0; b < 3; ++b) {
            const Vec3 du = (u[6 * k + 2 * b] - u[6 * k + 2 * b + 1]) / (2.0 * h);
            for (int a = 0; a < 3; ++a) {
                gradient[k][static_cast<std::size_t>(3 * a + b)] = du[a];
            }
        }
    }
}

Vec3 PanelSolver::moment(const StepResult& result, const Vec3& point, bool includeImage) const {
    Vec3 m{};
    for (std::size_t i = 0; i < shapes_.size(); ++i) {
        const Vec3& c = shapes_[i].centroid;
        const Vec3& f = result.panelForce[i];
        m += cross(c - point, f);
        if (includeImage && symmetric_) {
            m += cross(mirrorY(c) - point, mirrorY(f));
        }
    }
    return m;
}

}  // namespace mantafsi::panel
