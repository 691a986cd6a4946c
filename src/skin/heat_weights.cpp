#include "autorig/skin/heat_weights.h"

#include "autorig/core/bvh.h"
#include "autorig/core/errors.h"
#include "autorig/core/parallel.h"
#include "autorig/prep/repair.h"

#include <Eigen/SparseCholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

namespace autorig {

namespace {

// Work happens in a box whose diagonal is 1, so that every tolerance below is relative.
constexpr double kMinBoneDistance = 1e-4; // floor of d in H = c / d^2 (vertex on a bone)
constexpr double kTieTolerance = 1e-4;    // bones this much (relative) farther than the nearest share it
constexpr double kVisibilityEps = 1e-6;   // ignore crossings this close to either end of a sight line
constexpr double kSearchRatio = 3.0;      // look for a visible bone up to this times the nearest distance
constexpr int kMaxHiddenTests = 8;        // ... and at most this many sight lines per vertex
constexpr double kDegenerateRatio = 1e-8; // 2 area / sum of squared edges below this: no stiffness

Vec3 closest_on_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
    const Vec3 ab = b - a;
    const double len2 = ab.squaredNorm();
    if (len2 <= 0.0) return a;
    const double t = std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
    return a + t * ab;
}

constexpr int kMaxShares = 4; // joints that can share a vertex's heat (exact ties)

// The joints (columns) whose bones are nearest to a vertex, with their shares.
struct Share {
    int n = 0;
    std::array<int, kMaxShares> col{};
    std::array<double, kMaxShares> w{};
};

struct Column {
    int joint;
    double value;
};

// Deterministic "largest first" order: by value, then by lower joint index.
bool larger(const Column& x, const Column& y) { return x.value > y.value || (x.value == y.value && x.joint < y.joint); }

// Keeps the k largest positive entries of row[0, n) (pruning those below `prune` times
// their sum, never the largest), renormalized and sorted by joint; returns the count.
int select_row(Column* row, int n, int k, double prune) {
    int m = 0;
    for (int i = 0; i < n; ++i)
        if (row[i].value > 0.0) row[m++] = row[i];
    if (m == 0) return 0;
    const int keep_max = std::min(m, std::max(k, 1));
    std::partial_sort(row, row + keep_max, row + m, larger);
    double total = 0.0;
    for (int i = 0; i < keep_max; ++i) total += row[i].value;
    int keep = 1;
    while (keep < keep_max && row[keep].value >= prune * total) ++keep;
    total = 0.0;
    for (int i = 0; i < keep; ++i) total += row[i].value;
    std::sort(row, row + keep, [](const Column& x, const Column& y) { return x.joint < y.joint; });
    for (int i = 0; i < keep; ++i) row[i].value /= total;
    return keep;
}

// Row-major sparse matrix from per-row (joint, value) lists of at most `stride` entries.
Weights assemble_rows(Eigen::Index rows, Eigen::Index cols, const std::vector<Column>& entries,
                      const std::vector<int>& count, int stride) {
    Weights W(rows, cols);
    std::size_t nnz = 0;
    for (int c : count) nnz += static_cast<std::size_t>(c);
    W.resizeNonZeros(static_cast<Eigen::Index>(nnz));
    int* outer = W.outerIndexPtr();
    int* inner = W.innerIndexPtr();
    double* value = W.valuePtr();
    outer[0] = 0;
    std::size_t at = 0;
    for (Eigen::Index i = 0; i < rows; ++i) {
        const std::size_t base = static_cast<std::size_t>(i) * static_cast<std::size_t>(stride);
        for (int k = 0; k < count[static_cast<std::size_t>(i)]; ++k, ++at) {
            inner[at] = entries[base + static_cast<std::size_t>(k)].joint;
            value[at] = entries[base + static_cast<std::size_t>(k)].value;
        }
        outer[i + 1] = static_cast<int>(at);
    }
    return W;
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
        if (p >= 0 && p < n && !skeleton.joints[p].tip)
            bones.push_back({p, skeleton.joints[p].position, joint.position});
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
    const int stride = std::max(k, 1);
    std::vector<Column> entries(static_cast<std::size_t>(W.rows()) * static_cast<std::size_t>(stride));
    std::vector<int> count(static_cast<std::size_t>(W.rows()), 0);
    std::vector<Column> row;
    for (Eigen::Index i = 0; i < W.rows(); ++i) {
        row.clear();
        for (Weights::InnerIterator it(W, i); it; ++it) row.push_back({static_cast<int>(it.col()), it.value()});
        const int n = select_row(row.data(), static_cast<int>(row.size()), k, prune_threshold);
        std::copy(row.begin(), row.begin() + n, entries.begin() + static_cast<std::ptrdiff_t>(i * stride));
        count[static_cast<std::size_t>(i)] = n;
    }
    return assemble_rows(W.rows(), W.cols(), entries, count, stride);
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
    std::vector<Share> share(static_cast<std::size_t>(nv));
    const int nb = static_cast<int>(bones.size());
    const double c = options.heat_constant;
    parallel_for(static_cast<std::size_t>(nv), options.threads, [&](std::size_t iv) {
        // Per-thread scratch: this runs once per vertex.
        thread_local std::vector<std::pair<double, int>> order;
        thread_local std::vector<Vec3> closest;
        thread_local std::vector<int> ignore, chosen;
        const Eigen::Index i = static_cast<Eigen::Index>(iv);
        const Vec3 v = V.row(i).transpose();
        order.resize(static_cast<std::size_t>(nb));
        closest.resize(static_cast<std::size_t>(nb));
        for (int b = 0; b < nb; ++b) {
            closest[b] = closest_on_segment(v, bones[b].a, bones[b].b);
            order[b] = {(closest[b] - v).norm(), b};
        }
        std::sort(order.begin(), order.end());
        ignore.assign(ring.begin() + ring_start[i], ring.begin() + ring_start[i + 1]);
        auto visible = [&](int b) {
            const double len = (closest[b] - v).norm();
            if (len <= kVisibilityEps) return true;
            const double eps = std::min(0.01, kVisibilityEps / len);
            return !bvh.segment_hits(v, closest[b], eps, 1.0 - eps, ignore);
        };
        double dmin = -1.0;
        chosen.clear();
        int tests = 0;
        for (const auto& [d, b] : order) {
            if (dmin >= 0.0 && d > dmin * (1.0 + kTieTolerance) + 1e-12) break;
            // A bone much farther than the nearest one would not win even if it were seen
            // through a gap; stop there (and after a few hidden bones) and fall back.
            if (dmin < 0.0 && (d > kSearchRatio * order[0].first + 1e-12 || tests == kMaxHiddenTests)) break;
            ++tests;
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
        // Tied bones share the vertex; bones of one joint add up (at most kMaxShares joints).
        Share& sh = share[iv];
        for (int b : chosen) {
            const int col = column_of[bones[b].joint];
            int k = 0;
            while (k < sh.n && sh.col[k] != col) ++k;
            if (k == sh.n) {
                if (sh.n == kMaxShares) continue;
                sh.col[k] = col;
                sh.w[k] = 0.0;
                ++sh.n;
            }
            sh.w[k] += 1.0;
        }
        double total = 0.0;
        for (int k = 0; k < sh.n; ++k) total += sh.w[k];
        for (int k = 0; k < sh.n; ++k) sh.w[k] /= total;
    });
    report_progress(progress, "heat_weights", 0.3);
    check_cancel(progress);

    // Cotangent stiffness L (symmetric, positive semi-definite per triangle: it is the
    // Gram matrix of the rotated edges over 4 area) and barycentric vertex areas.
    // Edge weights go to the lower vertex of each edge, in face order (deterministic sums).
    std::vector<double> area(nv, 0.0), diagonal(nv, 0.0);
    std::vector<int> edge_start(nv + 1, 0);
    std::vector<std::array<double, 3>> face_w(static_cast<std::size_t>(nf), {0.0, 0.0, 0.0});
    double total_area = 0.0;
    for (Eigen::Index f = 0; f < nf; ++f) {
        const int idx[3] = {F(f, 0), F(f, 1), F(f, 2)};
        const Vec3 p[3] = {V.row(idx[0]).transpose(), V.row(idx[1]).transpose(), V.row(idx[2]).transpose()};
        const double twice_area = (p[1] - p[0]).cross(p[2] - p[0]).norm();
        const double sum_sq = (p[1] - p[0]).squaredNorm() + (p[2] - p[1]).squaredNorm() + (p[0] - p[2]).squaredNorm();
        for (int k = 0; k < 3; ++k) area[idx[k]] += twice_area / 6.0;
        total_area += twice_area / 2.0;
        for (int k = 0; k < 3; ++k) ++edge_start[std::min(idx[k], idx[(k + 1) % 3]) + 1];
        if (!(twice_area > kDegenerateRatio * sum_sq)) continue; // sliver: no reliable angles
        if (idx[0] == idx[1] || idx[1] == idx[2] || idx[0] == idx[2]) continue;
        for (int k = 0; k < 3; ++k) {
            const int a = k, b = (k + 1) % 3, o = (k + 2) % 3; // edge a-b opposite o
            const double w = 0.5 * (p[a] - p[o]).dot(p[b] - p[o]) / twice_area;
            face_w[static_cast<std::size_t>(f)][k] = w;
            diagonal[idx[a]] += w;
            diagonal[idx[b]] += w;
        }
    }
    std::partial_sum(edge_start.begin(), edge_start.end(), edge_start.begin());
    std::vector<std::pair<int, double>> half(static_cast<std::size_t>(3 * nf)); // (higher vertex, -w)
    {
        std::vector<int> fill(edge_start.begin(), edge_start.end() - 1);
        for (Eigen::Index f = 0; f < nf; ++f)
            for (int k = 0; k < 3; ++k) {
                const int a = F(f, k), b = F(f, (k + 1) % 3);
                half[static_cast<std::size_t>(fill[std::min(a, b)]++)] = {std::max(a, b),
                                                                          -face_w[static_cast<std::size_t>(f)][k]};
            }
    }
    std::vector<std::array<double, 3>>().swap(face_w);
    // Vertices with (almost) no area keep a tiny one so that A H > 0 everywhere.
    const double area_floor = 1e-10 * std::max(total_area / static_cast<double>(nv), 1e-12);
    Eigen::VectorXd mass_heat(nv);
    for (Eigen::Index i = 0; i < nv; ++i) mass_heat[i] = std::max(area[i], area_floor) * heat[i];
    // Lower triangle, column by column: the diagonal, then the merged edges below it.
    std::vector<int> col_count(nv);
    parallel_for(static_cast<std::size_t>(nv), options.threads, [&](std::size_t j) {
        auto begin = half.begin() + edge_start[j], end = half.begin() + edge_start[j + 1];
        std::stable_sort(begin, end, [](const auto& x, const auto& y) { return x.first < y.first; });
        int unique = 0;
        for (auto it = begin; it != end; ++it)
            if (it == begin || it->first != (it - 1)->first) ++unique;
        col_count[j] = unique + 1;
    });
    Eigen::SparseMatrix<double> M(nv, nv);
    {
        std::size_t nnz = 0;
        for (int k : col_count) nnz += static_cast<std::size_t>(k);
        M.resizeNonZeros(static_cast<Eigen::Index>(nnz));
        int* outer = M.outerIndexPtr();
        int* inner = M.innerIndexPtr();
        double* value = M.valuePtr();
        outer[0] = 0;
        for (Eigen::Index j = 0; j < nv; ++j) outer[j + 1] = outer[j] + col_count[j];
        parallel_for(static_cast<std::size_t>(nv), options.threads, [&](std::size_t j) {
            int at = outer[j];
            inner[at] = static_cast<int>(j);
            value[at] = diagonal[j] + mass_heat[static_cast<Eigen::Index>(j)];
            for (int e = edge_start[j]; e < edge_start[j + 1]; ++e) {
                const auto& [row, w] = half[static_cast<std::size_t>(e)];
                if (e == edge_start[j] || row != half[static_cast<std::size_t>(e - 1)].first) {
                    ++at;
                    inner[at] = row;
                    value[at] = w;
                } else {
                    value[at] += w;
                }
            }
        });
    }
    std::vector<std::pair<int, double>>().swap(half);
    report_progress(progress, "heat_weights", 0.4);
    check_cancel(progress);

    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower> ldlt;
    ldlt.compute(M);
    if (ldlt.info() != Eigen::Success)
        throw RigError("heat weights: the heat system could not be factorized (" + std::to_string(nv) + " vertices)");
    M.resize(0, 0);
    M.data().squeeze();
    report_progress(progress, "heat_weights", 0.7);
    check_cancel(progress);

    // Solves for blocks of columns at once: L is read once per block instead of once per
    // column. Each column sees the same operations in the same order whatever the
    // blocking, so the result does not depend on the thread count.
    using RowBlock = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    const int threads = resolve_threads(options.threads);
    const int width = std::max(1, (nc + threads - 1) / threads);
    const int blocks = (nc + width - 1) / width;
    std::vector<RowBlock> Y(static_cast<std::size_t>(blocks));
    const auto& Lmat = ldlt.matrixL().nestedExpression(); // strictly lower, unit diagonal implied
    const Eigen::VectorXd& D = ldlt.vectorD();
    const auto& perm = ldlt.permutationP().indices();
    parallel_for(static_cast<std::size_t>(blocks), options.threads, [&](std::size_t blk) {
        const int c0 = static_cast<int>(blk) * width, w = std::min(width, nc - c0);
        RowBlock& y = Y[blk];
        y.resize(nv, w);
        y.setZero();
        for (Eigen::Index i = 0; i < nv; ++i) { // y = P b, b = A H p
            const Share& sh = share[static_cast<std::size_t>(i)];
            for (int k = 0; k < sh.n; ++k)
                if (sh.col[k] >= c0 && sh.col[k] < c0 + w) y(perm[i], sh.col[k] - c0) = mass_heat[i] * sh.w[k];
        }
        const int* Lp = Lmat.outerIndexPtr();
        const int* Li = Lmat.innerIndexPtr();
        const double* Lx = Lmat.valuePtr();
        double* yd = y.data();
        for (Eigen::Index j = 0; j < nv; ++j) { // L z = y
            const double* yj = yd + j * w;
            for (int p = Lp[j]; p < Lp[j + 1]; ++p) {
                double* yi = yd + static_cast<Eigen::Index>(Li[p]) * w;
                const double l = Lx[p];
                for (int k = 0; k < w; ++k) yi[k] -= l * yj[k];
            }
        }
        for (Eigen::Index j = 0; j < nv; ++j) // D
            for (int k = 0; k < w; ++k) yd[j * w + k] /= D[j];
        for (Eigen::Index j = nv - 1; j >= 0; --j) { // L^T x = z
            double* yj = yd + j * w;
            for (int p = Lp[j]; p < Lp[j + 1]; ++p) {
                const double* yi = yd + static_cast<Eigen::Index>(Li[p]) * w;
                const double l = Lx[p];
                for (int k = 0; k < w; ++k) yj[k] -= l * yi[k];
            }
        }
    });
    // x = P^-1 y: row i of the solution is row perm[i] of y.
    auto solution = [&](Eigen::Index i, int col) {
        return Y[static_cast<std::size_t>(col / width)](perm[i], col % width);
    };
    report_progress(progress, "heat_weights", 0.95);
    check_cancel(progress);

    // Clamp, keep the K largest, prune, renormalize. A row that ends up empty (possible
    // only through round-off with obtuse triangles) takes its nearest bones' shares.
    const int K = options.max_influences;
    std::vector<Column> entries(static_cast<std::size_t>(nv) * static_cast<std::size_t>(K));
    std::vector<int> count(static_cast<std::size_t>(nv), 0);
    parallel_for(static_cast<std::size_t>(nv), options.threads, [&](std::size_t iv) {
        thread_local std::vector<Column> row;
        row.resize(static_cast<std::size_t>(nc));
        const Eigen::Index i = static_cast<Eigen::Index>(iv);
        for (int col = 0; col < nc; ++col) {
            const double x = solution(i, col);
            row[col] = {joint_of[col], x > 1e-12 ? std::min(x, 1.0) : 0.0};
        }
        int n = select_row(row.data(), nc, K, options.prune_threshold);
        if (n == 0) {
            const Share& sh = share[iv];
            for (int k = 0; k < sh.n; ++k) row[k] = {joint_of[sh.col[k]], sh.w[k]};
            n = select_row(row.data(), sh.n, K, 0.0);
        }
        std::copy(row.begin(), row.begin() + n, entries.begin() + static_cast<std::ptrdiff_t>(iv) * K);
        count[iv] = n;
    });
    const int stride = K;
    Weights W = assemble_rows(nv, nj, entries, count, stride);
    report_progress(progress, "heat_weights", 1.0);
    return W;
}

Weights weights_to_input(const Weights& W, const RepairedMesh& mesh, const Points& V_input, const Skeleton& skeleton) {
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
        if (i < static_cast<Eigen::Index>(mesh.grounded.size()) && mesh.grounded[static_cast<std::size_t>(i)]) {
            t.emplace_back(static_cast<int>(i), 0, 1.0); // the ground stays put: rigid with the root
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
