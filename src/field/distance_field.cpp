#include "autorig/field/distance_field.h"

#include "autorig/core/bvh.h"
#include "autorig/core/errors.h"
#include "autorig/core/parallel.h"
#include "autorig/core/winding_number.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

namespace autorig {

namespace {

/// Open-addressing map from lattice keys to point ids. The octree evaluates each
/// lattice point once; neighbouring cells share their corners and midpoints.
/// Keys fit 32 bits ((2^10 + 1)^3 < 2^32 - 1 for max_depth <= 10); a slot holds key and
/// id together, so a probe touches one cache line.
class LatticeIndex {
public:
    LatticeIndex() { rehash(1u << 16); }
    /// Inserts key with id when absent; returns the id stored for key.
    int insert(std::uint32_t key, int id) {
        if (2 * (size_ + 1) > slots_.size()) rehash(slots_.size() * 2);
        std::size_t h = slot(key);
        while (slots_[h].key != kEmpty) {
            if (slots_[h].key == key) return slots_[h].id;
            h = (h + 1) & mask_;
        }
        slots_[h] = {key, id};
        ++size_;
        return id;
    }

private:
    struct Slot {
        std::uint32_t key;
        int id;
    };
    static constexpr std::uint32_t kEmpty = ~std::uint32_t(0);
    std::size_t slot(std::uint32_t key) const {
        std::uint64_t x = std::uint64_t(key) * 0xff51afd7ed558ccdULL; // spreads the key into the high bits
        x ^= x >> 32;
        return static_cast<std::size_t>(x) & mask_;
    }
    void rehash(std::size_t capacity) {
        std::vector<Slot> old = std::move(slots_);
        slots_.assign(capacity, Slot{kEmpty, -1});
        mask_ = capacity - 1;
        size_ = 0;
        for (const Slot& e : old)
            if (e.key != kEmpty) insert(e.key, e.id);
    }
    std::vector<Slot> slots_;
    std::size_t mask_ = 0, size_ = 0;
};

// The root cube holds the unit box with a small uneven margin. Normalized characters are
// centred at 0.5 and often mirror-symmetric, so with the plain unit box their symmetry
// plane (a sheet of the medial surface) would lie exactly on cell faces, where corner
// gradients cannot straddle it; the offset puts such planes inside cells.
const Vec3 kRootMin(-0.0137, -0.0211, -0.0173);
constexpr double kRootSide = 1.0539;

double trilinear(const std::array<double, 8>& c, double u, double v, double w) {
    const double x00 = c[0] + (c[1] - c[0]) * u, x10 = c[2] + (c[3] - c[2]) * u;
    const double x01 = c[4] + (c[5] - c[4]) * u, x11 = c[6] + (c[7] - c[6]) * u;
    const double y0 = x00 + (x10 - x00) * v, y1 = x01 + (x11 - x01) * v;
    return y0 + (y1 - y0) * w;
}

struct Builder {
    const TriangleBVH& bvh;
    const WindingNumber& winding;
    int n = 0;                // lattice resolution 2^max_depth
    std::uint32_t stride = 0; // n + 1
    LatticeIndex index;
    std::vector<std::array<int, 3>> coord; // per point: lattice coordinates
    std::vector<double> value;             // per point: signed distance
    std::vector<Vec3> closest;             // per point: closest surface point

    Builder(const TriangleBVH& b, const WindingNumber& w, int max_depth)
        : bvh(b), winding(w), n(1 << max_depth), stride(std::uint32_t(n) + 1) {}

    void reserve(std::size_t points) {
        coord.reserve(points);
        value.reserve(points);
        closest.reserve(points);
    }
    Vec3 position(int id) const {
        const auto& c = coord[id];
        return kRootMin + Vec3(c[0], c[1], c[2]) * (kRootSide / n);
    }
    /// Id of lattice point (i, j, k), adding an unevaluated point when new.
    int point(int i, int j, int k, bool* added) {
        const std::uint32_t key = (std::uint32_t(i) * stride + std::uint32_t(j)) * stride + std::uint32_t(k);
        const int id = index.insert(key, static_cast<int>(coord.size()));
        *added = id == static_cast<int>(coord.size());
        if (*added) {
            coord.push_back({i, j, k});
            value.push_back(std::numeric_limits<double>::quiet_NaN());
            closest.emplace_back(0, 0, 0);
        }
        return id;
    }
    /// Signed distance at point id. `known` are already evaluated points nearby (the
    /// requesting cell's corners): they bound the search radius, and when p lies in
    /// the surface-free ball around one of them, p has that point's sign, which saves
    /// the winding number. With `short_segments`, p also takes the sign of a known point
    /// when the segment between them crosses no triangle: the winding number is
    /// continuous off the surface, so this only moves the inside/outside boundary by
    /// less than the segment's length where the mesh has holes.
    double evaluate(int id, const int* known, int n_known, bool short_segments = false) {
        const Vec3 p = position(id);
        double bound = std::numeric_limits<double>::infinity();
        int sign = 0;
        for (int k = 0; k < n_known; ++k) {
            const double d = value[known[k]];
            const double gap = (position(known[k]) - p).norm();
            // A neighbour's closest point is a surface point: a tight bound for p's search.
            bound = std::min(bound, (closest[known[k]] - p).norm());
            if (sign == 0 && std::abs(d) > gap * (1.0 + 1e-9) + 1e-12) sign = d < 0 ? -1 : 1;
        }
        TriangleBVH::Closest cl;
        if (std::isfinite(bound)) cl = bvh.closest_point(p, bound * bound * (1.0 + 1e-9) + 1e-30);
        if (cl.face < 0) cl = bvh.closest_point(p);
        const double ud = std::sqrt(cl.distance_sq);
        closest[id] = cl.point;
        if (sign == 0 && short_segments) {
            // Nearest known points first; ties by position in `known` (deterministic).
            std::array<std::pair<double, int>, 8> order{};
            const int k_max = std::min(n_known, 8);
            for (int k = 0; k < k_max; ++k) {
                order[k] = {(position(known[k]) - p).squaredNorm(), k};
                for (int t = k; t > 0 && order[t] < order[t - 1]; --t) std::swap(order[t], order[t - 1]);
            }
            for (int t = 0; t < k_max && sign == 0; ++t) {
                const int q = known[order[t].second];
                if (value[q] == 0.0) continue;
                if (!bvh.segment_hits(position(q), p, 0.0, 1.0)) sign = value[q] < 0 ? -1 : 1;
            }
        }
        if (sign == 0) sign = winding(p) > 0.5 ? -1 : 1;
        return sign < 0 ? -ud : ud;
    }
};

// Offsets of the 27 points of a cell's 3 x 3 x 3 grid (half-cell steps), corners included.
int grid_id(int a, int b, int c) { return a + 3 * b + 9 * c; }

} // namespace

DistanceField build_distance_field(const Points& V, const Triangles& F, const DistanceFieldOptions& options,
                                   const Progress* progress) {
    if (F.rows() == 0) throw InputError("distance field: the mesh has no triangles");
    const TriangleBVH bvh(V, F);
    const WindingNumber winding(V, F);
    return build_distance_field(bvh, winding, options, progress);
}

DistanceField build_distance_field(const TriangleBVH& bvh, const WindingNumber& winding,
                                   const DistanceFieldOptions& options, const Progress* progress) {
    if (options.max_depth < 1 || options.max_depth > 10)
        throw InputError("distance field: max_depth must be in 1..10, got " + std::to_string(options.max_depth));
    if (!(options.tolerance > 0.0)) throw InputError("distance field: tolerance must be positive");
    if (bvh.empty() || winding.empty()) throw InputError("distance field: the mesh has no triangles");

    const int max_depth = options.max_depth;
    const int min_depth = std::clamp(options.min_depth, 0, max_depth);
    Builder b(bvh, winding, max_depth);
    const int n = b.n;

    DistanceField field;
    field.max_depth_ = max_depth;
    auto& cells = field.cells_;
    std::vector<std::array<int, 4>> origin; // per cell: lattice corner and size, for building children

    // Root: the unit box, its corners evaluated with the winding number.
    {
        std::array<int, 8> ids{};
        bool added = false;
        for (int k = 0; k < 8; ++k) ids[k] = b.point((k & 1) * n, ((k >> 1) & 1) * n, ((k >> 2) & 1) * n, &added);
        parallel_for(8, options.threads, [&](std::size_t k) { b.value[ids[k]] = b.evaluate(ids[k], nullptr, 0); });
        DistanceField::Cell root;
        root.box = Eigen::AlignedBox3d(kRootMin, kRootMin + Vec3::Constant(kRootSide));
        root.depth = 0;
        for (int k = 0; k < 8; ++k) {
            root.corner[k] = b.value[ids[k]];
            root.point[k] = ids[k];
        }
        cells.push_back(root);
        origin.push_back({0, 0, 0, n});
    }

    std::vector<int> frontier{0};
    std::vector<std::array<int, 8>> frontier_corners(1);
    for (int k = 0; k < 8; ++k) frontier_corners[0][k] = k; // the root's corners are points 0..7

    for (int depth = 0; depth < max_depth && !frontier.empty(); ++depth) {
        check_cancel(progress);
        const std::size_t m = frontier.size();
        // 1. Centres first: a cell entirely outside the mesh (its centre farther from the
        //    surface than its half-diagonal) is not refined, as in Pinocchio: only the inside
        //    and a band around the surface matter to the rest of the pipeline.
        std::vector<std::array<int, 27>> grid(m);
        std::vector<int> asker; // per new point: index into frontier
        int first_new = static_cast<int>(b.coord.size());
        b.reserve(b.coord.size() + 19 * m); // at most a centre and 18 other new points per cell
        for (std::size_t c = 0; c < m; ++c) {
            const auto& o = origin[frontier[c]];
            const int h = o[3] / 2;
            for (int z = 0; z < 3; z += 2)
                for (int y = 0; y < 3; y += 2)
                    for (int x = 0; x < 3; x += 2)
                        grid[c][grid_id(x, y, z)] = frontier_corners[c][(x / 2) | ((y / 2) << 1) | ((z / 2) << 2)];
            bool added = false;
            grid[c][grid_id(1, 1, 1)] = b.point(o[0] + h, o[1] + h, o[2] + h, &added);
            if (added) asker.push_back(static_cast<int>(c));
        }
        // Cells of at most 4 finest steps: short segments are cheap and safe sign carriers.
        const bool short_segments = (n >> depth) <= 4;
        // The deepest levels take a good part of a second on a large mesh: poll the cancel
        // flag within them, not only between levels.
        parallel_for(asker.size(), options.threads, [&](std::size_t t) {
            if ((t & 4095) == 0) check_cancel(progress);
            const int id = first_new + static_cast<int>(t);
            b.value[id] = b.evaluate(id, frontier_corners[asker[t]].data(), 8, short_segments);
        });
        std::vector<char> outside(m, 0);
        for (std::size_t c = 0; c < m; ++c) {
            const double half_diagonal = std::sqrt(3.0) * 0.5 * origin[frontier[c]][3] * (kRootSide / n);
            outside[c] = depth >= min_depth && b.value[grid[c][grid_id(1, 1, 1)]] > half_diagonal;
        }
        // 2. The rest of the 3x3x3 grid of the other cells; new points remember the cell that asked first.
        asker.clear();
        first_new = static_cast<int>(b.coord.size());
        for (std::size_t c = 0; c < m; ++c) {
            if (outside[c]) continue;
            const auto& o = origin[frontier[c]];
            const int h = o[3] / 2;
            for (int z = 0; z < 3; ++z)
                for (int y = 0; y < 3; ++y)
                    for (int x = 0; x < 3; ++x) {
                        if ((x != 1 && y != 1 && z != 1) || (x == 1 && y == 1 && z == 1)) continue; // known
                        bool added = false;
                        grid[c][grid_id(x, y, z)] = b.point(o[0] + x * h, o[1] + y * h, o[2] + z * h, &added);
                        if (added) asker.push_back(static_cast<int>(c));
                    }
        }
        // The deepest levels take a good part of a second on a large mesh: poll the cancel
        // flag within them, not only between levels.
        parallel_for(asker.size(), options.threads, [&](std::size_t t) {
            if ((t & 4095) == 0) check_cancel(progress);
            const int id = first_new + static_cast<int>(t);
            b.value[id] = b.evaluate(id, frontier_corners[asker[t]].data(), 8, short_segments);
        });
        // 3. Split where trilinear interpolation of the corners misses a grid point by more than the tolerance.
        std::vector<char> split(m, 0);
        parallel_for(m, options.threads, [&](std::size_t c) {
            if (outside[c]) return;
            if (depth < min_depth) {
                split[c] = 1;
                return;
            }
            const auto& corner = cells[frontier[c]].corner;
            for (int z = 0; z < 3; ++z)
                for (int y = 0; y < 3; ++y)
                    for (int x = 0; x < 3; ++x) {
                        if (x != 1 && y != 1 && z != 1) continue;
                        const double err =
                            std::abs(trilinear(corner, 0.5 * x, 0.5 * y, 0.5 * z) - b.value[grid[c][grid_id(x, y, z)]]);
                        if (err > options.tolerance) {
                            split[c] = 1;
                            return;
                        }
                    }
        });
        // 4. Children, in frontier order (deterministic).
        const std::size_t children = 8 * static_cast<std::size_t>(std::count(split.begin(), split.end(), 1));
        cells.reserve(cells.size() + children); // one exact growth per level, not doubling
        origin.reserve(origin.size() + children);
        std::vector<int> next;
        std::vector<std::array<int, 8>> next_corners;
        next.reserve(children);
        next_corners.reserve(children);
        for (std::size_t c = 0; c < m; ++c) {
            if (!split[c]) continue;
            const int parent = frontier[c];
            const auto o = origin[parent];
            const int h = o[3] / 2;
            cells[parent].first_child = static_cast<int>(cells.size());
            for (int ch = 0; ch < 8; ++ch) {
                const int cx = ch & 1, cy = (ch >> 1) & 1, cz = (ch >> 2) & 1;
                DistanceField::Cell cell;
                cell.depth = depth + 1;
                const Vec3 lo = kRootMin + Vec3(o[0] + cx * h, o[1] + cy * h, o[2] + cz * h) * (kRootSide / n);
                cell.box = Eigen::AlignedBox3d(lo, lo + Vec3::Constant(h * (kRootSide / n)));
                std::array<int, 8> ids{};
                for (int k = 0; k < 8; ++k) {
                    ids[k] = grid[c][grid_id(cx + (k & 1), cy + ((k >> 1) & 1), cz + ((k >> 2) & 1))];
                    cell.corner[k] = b.value[ids[k]];
                    cell.point[k] = ids[k];
                }
                next.push_back(static_cast<int>(cells.size()));
                next_corners.push_back(ids);
                cells.push_back(cell);
                origin.push_back({o[0] + cx * h, o[1] + cy * h, o[2] + cz * h, h});
            }
        }
        frontier = std::move(next);
        frontier_corners = std::move(next_corners);
        report_progress(progress, "distance_field", double(depth + 1) / max_depth);
    }
    field.evaluations_ = b.coord.size();
    field.closest_ = std::move(b.closest);
    return field;
}

int DistanceField::leaf_at(const Vec3& p) const {
    int i = 0;
    while (cells_[i].first_child >= 0) {
        const Vec3 c = cells_[i].box.center();
        i = cells_[i].first_child + (p.x() >= c.x() ? 1 : 0) + (p.y() >= c.y() ? 2 : 0) + (p.z() >= c.z() ? 4 : 0);
    }
    return i;
}

double DistanceField::distance(const Vec3& p) const {
    const Eigen::AlignedBox3d& root = cells_[0].box;
    const Vec3 q = p.cwiseMax(root.min()).cwiseMin(root.max());
    const Cell& cell = cells_[leaf_at(q)];
    const Vec3 t = ((q - cell.box.min()).cwiseQuotient(cell.box.sizes())).cwiseMax(0.0).cwiseMin(1.0);
    return trilinear(cell.corner, t.x(), t.y(), t.z()) + (p - q).norm();
}

std::vector<char> inside_lattice(const DistanceField& field, const Vec3& origin, const Vec3& step,
                                 const Eigen::Vector3i& dims) {
    const std::size_t ny = static_cast<std::size_t>(std::max(dims.y(), 0));
    const std::size_t nz = static_cast<std::size_t>(std::max(dims.z(), 0));
    std::vector<char> in(static_cast<std::size_t>(std::max(dims.x(), 0)) * ny * nz, 0);
    if (in.empty() || field.cells_.empty()) return in;
    // Lattice indices [lo, hi) along one axis whose points lie in [a, b) (or [a, b] on the
    // root's upper faces), the box leaf_at() assigns a point to.
    const auto range = [&](int axis, double a, double b, bool upper_closed, int& lo, int& hi) {
        const auto at = [&](int n) { return origin[axis] + n * step[axis]; };
        const auto first_from = [&](double estimate, auto&& below) {
            int n = std::clamp(static_cast<int>(std::ceil(estimate)), 0, dims[axis]);
            while (n > 0 && !below(at(n - 1))) --n;
            while (n < dims[axis] && below(at(n))) ++n;
            return n;
        };
        lo = first_from((a - origin[axis]) / step[axis], [&](double x) { return x < a; });
        hi = first_from((b - origin[axis]) / step[axis], [&](double x) { return upper_closed ? x <= b : x < b; });
    };
    const Eigen::AlignedBox3d& root = field.cells_[0].box;
    for (const DistanceField::Cell& cell : field.cells_) {
        if (cell.first_child >= 0) continue;
        int lo[3], hi[3];
        bool empty = false;
        for (int a = 0; a < 3 && !empty; ++a) {
            range(a, cell.box.min()[a], cell.box.max()[a], cell.box.max()[a] >= root.max()[a], lo[a], hi[a]);
            empty = lo[a] >= hi[a];
        }
        if (empty) continue;
        const auto& c = cell.corner;
        const bool all_in = std::all_of(c.begin(), c.end(), [](double d) { return d < 0.0; });
        const bool all_out = std::all_of(c.begin(), c.end(), [](double d) { return d >= 0.0; });
        if (all_out) continue;
        const Vec3 size = cell.box.sizes();
        for (int i = lo[0]; i < hi[0]; ++i)
            for (int j = lo[1]; j < hi[1]; ++j) {
                char* row = &in[(static_cast<std::size_t>(i) * ny + static_cast<std::size_t>(j)) * nz];
                if (all_in) {
                    std::fill(row + lo[2], row + hi[2], char(1));
                    continue;
                }
                const double u = std::clamp((origin.x() + i * step.x() - cell.box.min().x()) / size.x(), 0.0, 1.0);
                const double v = std::clamp((origin.y() + j * step.y() - cell.box.min().y()) / size.y(), 0.0, 1.0);
                for (int k = lo[2]; k < hi[2]; ++k) {
                    const double w = std::clamp((origin.z() + k * step.z() - cell.box.min().z()) / size.z(), 0.0, 1.0);
                    row[k] = trilinear(c, u, v, w) < 0.0 ? 1 : 0;
                }
            }
    }
    return in;
}

Vec3 DistanceField::gradient(const Vec3& p) const {
    const Eigen::AlignedBox3d& root = cells_[0].box;
    const Vec3 q = p.cwiseMax(root.min()).cwiseMin(root.max());
    const Cell& cell = cells_[leaf_at(q)];
    const Vec3 size = cell.box.sizes();
    const Vec3 t = ((q - cell.box.min()).cwiseQuotient(size)).cwiseMax(0.0).cwiseMin(1.0);
    const auto& c = cell.corner;
    const double u = t.x(), v = t.y(), w = t.z();
    // Partial derivatives of the trilinear interpolant, per unit of t, then per unit length.
    const double du = (1 - v) * (1 - w) * (c[1] - c[0]) + v * (1 - w) * (c[3] - c[2]) + (1 - v) * w * (c[5] - c[4]) +
                      v * w * (c[7] - c[6]);
    const double dv = (1 - u) * (1 - w) * (c[2] - c[0]) + u * (1 - w) * (c[3] - c[1]) + (1 - u) * w * (c[6] - c[4]) +
                      u * w * (c[7] - c[5]);
    const double dw = (1 - u) * (1 - v) * (c[4] - c[0]) + u * (1 - v) * (c[5] - c[1]) + (1 - u) * v * (c[6] - c[2]) +
                      u * v * (c[7] - c[3]);
    Vec3 g(du / size.x(), dv / size.y(), dw / size.z());
    const Vec3 out = p - q;
    if (out.squaredNorm() > 0.0) {
        // Outside the root box the distance grows along out; keep only the tangential part of g.
        for (int k = 0; k < 3; ++k)
            if (out[k] != 0.0) g[k] = 0.0;
        g += out.normalized();
    }
    return g;
}

std::vector<int> DistanceField::finest_leaves() const {
    std::vector<int> out;
    for (int i = 0; i < static_cast<int>(cells_.size()); ++i)
        if (cells_[i].first_child < 0 && cells_[i].depth == max_depth_) out.push_back(i);
    return out;
}

Vec3 step_inside(const DistanceField& field, Vec3 p, double depth, double margin, int max_steps) {
    for (int it = 0; it < max_steps; ++it) {
        const double d = field.distance(p);
        if (d < depth) break;
        const Vec3 g = field.gradient(p);
        if (g.norm() < 1e-12) break;
        p -= (d + margin) * g.normalized();
    }
    return p;
}

} // namespace autorig
