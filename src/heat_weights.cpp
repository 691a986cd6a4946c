#include "autorig/heat_weights.h"

#include "autorig/bvh.h"
#include "autorig/errors.h"
#include "autorig/parallel.h"
#include "autorig/repair.h"

#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

namespace autorig {

namespace {

// Work happens in a box whose diagonal is 1, so that every tolerance below is relative.
constexpr double kMinBoneDistance = 1e-4;  // floor of d in H = c / d^2 (vertex on a bone)
constexpr double kTieTolerance = 1e-4;     // bones this much (relative) farther than the nearest share it
constexpr double kVisibilityEps = 1e-6;    // ignore crossings this close to either end of a sight line
constexpr double kDegenerateRatio = 1e-8;  // 2 area / sum of squared edges below this: no stiffness

Vec3 closest_on_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
    const Vec3 ab = b - a;
    const double len2 = ab.squaredNorm();
    if (len2 <= 0.0) return a;
    const double t = std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
    return a + t * ab;
}

struct Column {
    int joint;
    double value;
};

// Deterministic "largest first" order: by value, then by lower joint index.
bool larger(const Column& x, const Column& y) {
    return x.value > y.value || (x.value == y.value && x.joint < y.joint);
}

} // namespace

std::vector<Bone> skeleton_bones(const Skeleton& skeleton) {
    const int n = static_cast<int>(skeleton.joints.size());
    std::vector<Bone> bones;
    if (n == 1) {
        bones.push_back({0, skeleton.joints[0].position, skeleton.joints[0].position});
        return bones;
    }
    std::vector<int> child_count(n, 0);
    for (int j = 0; j < n; ++j) {
        const int p = skeleton.joints[j].parent;
        if (p >= 0 && p < n) ++child_count[p];
    }
    for (int j = 0; j < n; ++j) {
        const Joint& joint = skeleton.joints[j];
        const int p = joint.parent;
        if (p >= 0 && p < n && !skeleton.joints[p].tip) bones.push_back({p, skeleton.joints[p].position, joint.position});
        if (child_count[j] == 0 && !joint.tip) {
            // An unmarked chain end: continue the chain so the joint owns the skin past it.
            Vec3 dir = Vec3::Zero();
            if (p >= 0 && p < n) dir = joint.position - skeleton.joints[p].position;
            bones.push_back({j, joint.position, joint.position + 0.5 * dir});
        }
    }
    return bones;
}

Weights limit_influences(const Weights& W, int k, double prune_threshold) {
    Weights out(W.rows(), W.cols());
    std::vector<Eigen::Triplet<double>> triplets;
    triplets.reserve(static_cast<std::size_t>(W.rows()) * static_cast<std::size_t>(std::max(k, 1)));
    std::vector<Column> row;
    for (Eigen::Index i = 0; i < W.outerSize(); ++i) {
        row.clear();
        for (Weights::InnerIterator it(W, i); it; ++it)
            if (it.value() > 0.0) row.push_back({static_cast<int>(it.col()), it.value()});
        if (row.empty()) continue;
        std::sort(row.begin(), row.end(), larger);
        if (static_cast<int>(row.size()) > k) row.resize(static_cast<std::size_t>(std::max(k, 1)));
        double total = 0.0;
        for (const Column& c : row) total += c.value;
        // Prune relative to the row's mass, never the largest entry.
        std::size_t keep = 1;
        while (keep < row.size() && row[keep].value >= prune_threshold * total) ++keep;
        row.resize(keep);
        total = 0.0;
        for (const Column& c : row) total += c.value;
        std::sort(row.begin(), row.end(), [](const Column& x, const Column& y) { return x.joint < y.joint; });
        for (const Column& c : row) triplets.emplace_back(static_cast<int>(i), c.joint, c.value / total);
    }
    out.setFromTriplets(triplets.begin(), triplets.end());
    return out;
}

Weights heat_weights(const Points& V_in, const Triangles& F, const Skeleton& skeleton,
                     const HeatWeightsOptions& options, const Progress* progress) {
    if (!(options.heat_constant > 0.0) || !std::isfinite(options.heat_constant))
        throw InputError("heat weights: heat constant must be a positive number");
    if (options.max_influences < 1 || options.max_influences > 8)
        throw InputError("heat weights: max influences must be between 1 and 8, got " +
                         std::to_string(options.max_influences));
    if (!(options.prune_threshold >= 0.0 && options.prune_threshold < 1.0))
        throw InputError("heat weights: prune threshold must be in [0, 1)");
    if (skeleton.joints.empty()) throw InputError("heat weights: the skeleton has no joints");
    const int nj = static_cast<int>(skeleton.joints.size());
    const Eigen::Index nv = V_in.rows();
    const Eigen::Index nf = F.rows();
    for (Eigen::Index f = 0; f < nf; ++f)
        for (int k = 0; k < 3; ++k)
            if (F(f, k) < 0 || F(f, k) >= nv)
                throw InputError("heat weights: face " + std::to_string(f) + " has a vertex index out of range");

    std::vector<Bone> bones = skeleton_bones(skeleton);
    if (bones.empty()) throw RigError("heat weights: no joint of skeleton '" + skeleton.name + "' can own weights");
    report_progress(progress, "heat_weights", 0.0);
    check_cancel(progress);
    if (nv == 0) return Weights(0, nj);

    // Normalize: translate to the box corner, scale the diagonal to 1.
    Vec3 lo = V_in.colwise().minCoeff().transpose(), hi = V_in.colwise().maxCoeff().transpose();
    for (const Joint& j : skeleton.joints) {
        lo = lo.cwiseMin(j.position);
        hi = hi.cwiseMax(j.position);
    }
    double diag = (hi - lo).norm();
    if (!(diag > 0.0) || !std::isfinite(diag)) diag = 1.0;
    const double inv = 1.0 / diag;
    Points V(nv, 3);
    for (Eigen::Index i = 0; i < nv; ++i) V.row(i) = (V_in.row(i) - lo.transpose()) * inv;
    for (Bone& b : bones) {
        b.a = (b.a - lo) * inv;
        b.b = (b.b - lo) * inv;
    }

    // Columns: the joints that own at least one bone.
    std::vector<int> column_of(nj, -1), joint_of;
    for (const Bone& b : bones)
        if (column_of[b.joint] < 0) {
            column_of[b.joint] = static_cast<int>(joint_of.size());
            joint_of.push_back(b.joint);
        }
    const int nc = static_cast<int>(joint_of.size());

    // Faces around each vertex (CSR), for the sight lines that start at the vertex.
    std::vector<int> ring_start(nv + 1, 0), ring(3 * nf);
    for (Eigen::Index f = 0; f < nf; ++f)
        for (int k = 0; k < 3; ++k) ++ring_start[F(f, k) + 1];
    std::partial_sum(ring_start.begin(), ring_start.end(), ring_start.begin());
    {
        std::vector<int> fill(ring_start.begin(), ring_start.end() - 1);
        for (Eigen::Index f = 0; f < nf; ++f)
            for (int k = 0; k < 3; ++k) ring[fill[F(f, k)]++] = static_cast<int>(f);
    }

    // Nearest visible bone per vertex: heat H and the shares P of the columns.
    const TriangleBVH bvh(V, F);
    report_progress(progress, "heat_weights", 0.05);
    check_cancel(progress);
    std::vector<double> heat(nv);
    Eigen::MatrixXd P = Eigen::MatrixXd::Zero(nv, nc);
    const int nb = static_cast<int>(bones.size());
    const double c = options.heat_constant;
    parallel_for(static_cast<std::size_t>(nv), options.threads, [&](std::size_t iv) {
        const Eigen::Index i = static_cast<Eigen::Index>(iv);
        const Vec3 v = V.row(i).transpose();
        std::vector<std::pair<double, int>> order(nb);
        std::vector<Vec3> closest(nb);
        for (int b = 0; b < nb; ++b) {
            closest[b] = closest_on_segment(v, bones[b].a, bones[b].b);
            order[b] = {(closest[b] - v).norm(), b};
        }
        std::sort(order.begin(), order.end());
        const std::vector<int> ignore(ring.begin() + ring_start[i], ring.begin() + ring_start[i + 1]);
        auto visible = [&](int b) {
            const double len = (closest[b] - v).norm();
            if (len <= kVisibilityEps) return true;
            const double eps = std::min(0.01, kVisibilityEps / len);
            return !bvh.segment_hits(v, closest[b], eps, 1.0 - eps, ignore);
        };
        double dmin = -1.0;
        std::vector<int> chosen;
        for (const auto& [d, b] : order) {
            if (dmin >= 0.0 && d > dmin * (1.0 + kTieTolerance) + 1e-12) break;
            if (!visible(b)) continue;
            if (dmin < 0.0) dmin = d;
            chosen.push_back(b);
        }
        if (chosen.empty()) { // sees no bone: the nearest ones, as if visible
            dmin = order[0].first;
            for (const auto& [d, b] : order) {
                if (d > dmin * (1.0 + kTieTolerance) + 1e-12) break;
                chosen.push_back(b);
            }
        }
        const double d = std::max(dmin, kMinBoneDistance);
        heat[i] = c / (d * d);
        for (int b : chosen) P(i, column_of[bones[b].joint]) += 1.0 / static_cast<double>(chosen.size());
    });
    report_progress(progress, "heat_weights", 0.3);
    check_cancel(progress);

    // Cotangent stiffness L (symmetric, positive semi-definite per triangle: it is the
    // Gram matrix of the rotated edges over 4 area) and barycentric vertex areas.
    std::vector<double> area(nv, 0.0);
    std::vector<Eigen::Triplet<double>> triplets;
    triplets.reserve(static_cast<std::size_t>(9 * nf + nv));
    double total_area = 0.0;
    for (Eigen::Index f = 0; f < nf; ++f) {
        const int idx[3] = {F(f, 0), F(f, 1), F(f, 2)};
        const Vec3 p[3] = {V.row(idx[0]).transpose(), V.row(idx[1]).transpose(), V.row(idx[2]).transpose()};
        const double twice_area = (p[1] - p[0]).cross(p[2] - p[0]).norm();
        const double sum_sq = (p[1] - p[0]).squaredNorm() + (p[2] - p[1]).squaredNorm() + (p[0] - p[2]).squaredNorm();
        for (int k = 0; k < 3; ++k) area[idx[k]] += twice_area / 6.0;
        total_area += twice_area / 2.0;
        if (!(twice_area > kDegenerateRatio * sum_sq)) continue; // sliver: no reliable angles
        if (idx[0] == idx[1] || idx[1] == idx[2] || idx[0] == idx[2]) continue;
        for (int k = 0; k < 3; ++k) {
            const int a = k, b = (k + 1) % 3, o = (k + 2) % 3; // edge a-b opposite o
            const double cot = (p[a] - p[o]).dot(p[b] - p[o]) / twice_area;
            const double w = 0.5 * cot;
            triplets.emplace_back(idx[a], idx[b], -w);
            triplets.emplace_back(idx[b], idx[a], -w);
            triplets.emplace_back(idx[a], idx[a], w);
            triplets.emplace_back(idx[b], idx[b], w);
        }
    }
    // Vertices with (almost) no area keep a tiny one so that A H > 0 everywhere.
    const double area_floor = 1e-10 * std::max(total_area / static_cast<double>(nv), 1e-12);
    Eigen::VectorXd mass_heat(nv);
    for (Eigen::Index i = 0; i < nv; ++i) {
        mass_heat[i] = std::max(area[i], area_floor) * heat[i];
        triplets.emplace_back(static_cast<int>(i), static_cast<int>(i), mass_heat[i]);
    }
    Eigen::SparseMatrix<double> M(nv, nv);
    M.setFromTriplets(triplets.begin(), triplets.end());
    std::vector<Eigen::Triplet<double>>().swap(triplets);
    report_progress(progress, "heat_weights", 0.4);
    check_cancel(progress);

    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower> ldlt;
    ldlt.compute(M);
    if (ldlt.info() != Eigen::Success)
        throw RigError("heat weights: the heat system could not be factorized (" + std::to_string(nv) + " vertices)");
    report_progress(progress, "heat_weights", 0.7);
    check_cancel(progress);

    Eigen::MatrixXd X(nv, nc);
    parallel_for(static_cast<std::size_t>(nc), options.threads, [&](std::size_t col) {
        const Eigen::VectorXd rhs = mass_heat.cwiseProduct(P.col(static_cast<Eigen::Index>(col)));
        X.col(static_cast<Eigen::Index>(col)) = ldlt.solve(rhs);
    });
    report_progress(progress, "heat_weights", 0.95);
    check_cancel(progress);

    // Clamp, keep the K largest, prune, renormalize. A row that ends up empty (possible
    // only through round-off with obtuse triangles) takes its nearest bones' shares.
    Weights raw(nv, nj);
    {
        std::vector<Eigen::Triplet<double>> t;
        t.reserve(static_cast<std::size_t>(nv) * static_cast<std::size_t>(std::min(nc, 8)));
        for (Eigen::Index i = 0; i < nv; ++i) {
            bool any = false;
            for (int col = 0; col < nc; ++col)
                if (X(i, col) > 1e-12) {
                    t.emplace_back(static_cast<int>(i), joint_of[col], std::min(X(i, col), 1.0));
                    any = true;
                }
            if (!any)
                for (int col = 0; col < nc; ++col)
                    if (P(i, col) > 0.0) t.emplace_back(static_cast<int>(i), joint_of[col], P(i, col));
        }
        raw.setFromTriplets(t.begin(), t.end());
    }
    Weights W = limit_influences(raw, options.max_influences, options.prune_threshold);
    W.makeCompressed();
    report_progress(progress, "heat_weights", 1.0);
    return W;
}

Weights weights_to_input(const Weights& W, const RepairedMesh& mesh, const Points& V_input,
                         const Skeleton& skeleton) {
    const std::vector<Bone> bones = skeleton_bones(skeleton);
    const Eigen::Index n = V_input.rows();
    std::vector<Eigen::Triplet<double>> t;
    t.reserve(static_cast<std::size_t>(n) * 4);
    for (Eigen::Index i = 0; i < n; ++i) {
        const int r = i < static_cast<Eigen::Index>(mesh.from_input.size()) ? mesh.from_input[i] : -1;
        if (r >= 0 && r < W.rows()) {
            for (Weights::InnerIterator it(W, r); it; ++it)
                t.emplace_back(static_cast<int>(i), static_cast<int>(it.col()), it.value());
            continue;
        }
        const Vec3 v = V_input.row(i).transpose();
        int best = -1;
        double best_d = std::numeric_limits<double>::infinity();
        for (const Bone& b : bones) {
            const double d = (closest_on_segment(v, b.a, b.b) - v).squaredNorm();
            if (d < best_d) {
                best_d = d;
                best = b.joint;
            }
        }
        if (best >= 0) t.emplace_back(static_cast<int>(i), best, 1.0);
    }
    Weights out(n, W.cols());
    out.setFromTriplets(t.begin(), t.end());
    out.makeCompressed();
    return out;
}

} // namespace autorig
