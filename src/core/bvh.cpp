#include "autorig/core/bvh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace autorig {

namespace {

constexpr int kLeafSize = 4;

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5).
Vec3 closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
    const Vec3 ab = b - a, ac = c - a, ap = p - a;
    const double d1 = ab.dot(ap), d2 = ac.dot(ap);
    if (d1 <= 0 && d2 <= 0) return a;
    const Vec3 bp = p - b;
    const double d3 = ab.dot(bp), d4 = ac.dot(bp);
    if (d3 >= 0 && d4 <= d3) return b;
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) {
        const double v = d1 / (d1 - d3);
        return a + v * ab;
    }
    const Vec3 cp = p - c;
    const double d5 = ab.dot(cp), d6 = ac.dot(cp);
    if (d6 >= 0 && d5 <= d6) return c;
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) {
        const double w = d2 / (d2 - d6);
        return a + w * ac;
    }
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
        const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return b + w * (c - b);
    }
    const double denom = va + vb + vc;
    if (!(std::abs(denom) > 0)) return a; // degenerate triangle
    const double v = vb / denom, w = vc / denom;
    return a + ab * v + ac * w;
}

// Ray/triangle intersection (Möller–Trumbore). Returns t or -1.
double ray_triangle(const Vec3& o, const Vec3& d, const Vec3& a, const Vec3& b, const Vec3& c) {
    const Vec3 e1 = b - a, e2 = c - a;
    const Vec3 pv = d.cross(e2);
    const double det = e1.dot(pv);
    const double scale = e1.norm() * e2.norm() * d.norm();
    if (std::abs(det) <= 1e-14 * scale || scale == 0) return -1.0;
    const double inv = 1.0 / det;
    const Vec3 tv = o - a;
    const double u = tv.dot(pv) * inv;
    if (u < 0.0 || u > 1.0) return -1.0;
    const Vec3 qv = tv.cross(e1);
    const double v = d.dot(qv) * inv;
    if (v < 0.0 || u + v > 1.0) return -1.0;
    return e2.dot(qv) * inv;
}

// Slab test of ray o + t d against box for t in [t0, t1].
bool ray_box(const Vec3& o, const Vec3& inv_d, const Eigen::AlignedBox3d& box, double t0, double t1) {
    for (int k = 0; k < 3; ++k) {
        double ta = (box.min()[k] - o[k]) * inv_d[k];
        double tb = (box.max()[k] - o[k]) * inv_d[k];
        if (std::isnan(ta) || std::isnan(tb)) { // origin on the slab plane with zero direction
            if (o[k] < box.min()[k] || o[k] > box.max()[k]) return false;
            continue;
        }
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
        if (t0 > t1) return false;
    }
    return true;
}

} // namespace

TriangleBVH::TriangleBVH(const Points& V, const Triangles& F) : V_(V), F_(F) {
    const int n = static_cast<int>(F_.rows());
    if (n == 0) return;
    order_.resize(n);
    tri_box_.resize(n);
    for (int f = 0; f < n; ++f) {
        order_[f] = f;
        Eigen::AlignedBox3d b;
        for (int k = 0; k < 3; ++k) b.extend(V_.row(F_(f, k)).transpose());
        tri_box_[f] = b;
    }
    nodes_.reserve(2 * n / kLeafSize + 2);
    build(0, n, 0);
    packed_.resize(9 * std::size_t(n));
    for (int i = 0; i < n; ++i)
        for (int k = 0; k < 3; ++k)
            for (int c = 0; c < 3; ++c) packed_[9 * std::size_t(i) + 3 * k + c] = V_(F_(order_[i], k), c);
    box_lo_.resize(3 * std::size_t(n));
    box_hi_.resize(3 * std::size_t(n));
    for (int i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) {
            box_lo_[3 * std::size_t(i) + c] = tri_box_[order_[i]].min()[c];
            box_hi_[3 * std::size_t(i) + c] = tri_box_[order_[i]].max()[c];
        }
}

int TriangleBVH::build(int begin, int end, int depth) {
    const int id = static_cast<int>(nodes_.size());
    nodes_.emplace_back();
    Eigen::AlignedBox3d box, centroids;
    for (int i = begin; i < end; ++i) {
        box.extend(tri_box_[order_[i]]);
        centroids.extend(tri_box_[order_[i]].center());
    }
    nodes_[id].box = box;
    if (end - begin <= kLeafSize || depth > 60) {
        nodes_[id].begin = begin;
        nodes_[id].end = end;
        return id;
    }
    // Binned surface-area heuristic on the widest centroid axis: tighter boxes than a median
    // split, so a closest-point ball meets fewer of them. Deterministic (ties by index).
    int axis;
    centroids.sizes().maxCoeff(&axis);
    const double c_lo = centroids.min()[axis], c_ext = centroids.sizes()[axis];
    int mid = (begin + end) / 2;
    if (c_ext > 0) {
        constexpr int kBins = 16;
        std::array<Eigen::AlignedBox3d, kBins> bin_box;
        std::array<int, kBins> bin_count{};
        auto bin_of = [&](int f) {
            const int b = static_cast<int>((tri_box_[f].center()[axis] - c_lo) / c_ext * kBins);
            return std::clamp(b, 0, kBins - 1);
        };
        for (int i = begin; i < end; ++i) {
            const int b = bin_of(order_[i]);
            bin_box[b].extend(tri_box_[order_[i]]);
            ++bin_count[b];
        }
        auto area = [](const Eigen::AlignedBox3d& b) {
            if (b.isEmpty()) return 0.0;
            const Vec3 e = b.sizes();
            return e.x() * e.y() + e.y() * e.z() + e.z() * e.x();
        };
        std::array<double, kBins> right_cost{};
        Eigen::AlignedBox3d acc;
        int cnt = 0;
        for (int b = kBins - 1; b > 0; --b) {
            acc.extend(bin_box[b]);
            cnt += bin_count[b];
            right_cost[b] = area(acc) * cnt;
        }
        acc.setEmpty();
        cnt = 0;
        double best = std::numeric_limits<double>::infinity();
        int best_split = -1;
        for (int b = 0; b < kBins - 1; ++b) {
            acc.extend(bin_box[b]);
            cnt += bin_count[b];
            if (cnt == 0 || cnt == end - begin) continue;
            const double cost = area(acc) * cnt + right_cost[b + 1];
            if (cost < best) {
                best = cost;
                best_split = b;
            }
        }
        if (best_split >= 0) {
            const auto first_right = std::stable_partition(order_.begin() + begin, order_.begin() + end,
                                                           [&](int f) { return bin_of(f) <= best_split; });
            mid = static_cast<int>(first_right - order_.begin());
        }
    }
    if (mid == begin || mid == end || c_ext <= 0) {
        mid = (begin + end) / 2;
        // Median split on the widest centroid axis; ties broken by index so the tree is deterministic.
        std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end, [&](int a, int b) {
            const double ca = tri_box_[a].center()[axis], cb = tri_box_[b].center()[axis];
            return ca < cb || (ca == cb && a < b);
        });
    }
    const int left = build(begin, mid, depth + 1);
    const int right = build(mid, end, depth + 1);
    nodes_[id].left = left;
    nodes_[id].right = right;
    return id;
}

void TriangleBVH::closest_search(const Vec3& p, Closest& best) const {
    // Depth first, nearer child first; a node is entered while its box is no farther
    // than the best distance so far (ties entered, so the lowest face index wins ties).
    struct Entry {
        int node;
        double distance_sq;
    };
    Entry stack[128];
    int top = 0;
    stack[top++] = {0, nodes_[0].box.squaredExteriorDistance(p)};
    while (top > 0) {
        const Entry e = stack[--top];
        if (e.distance_sq > best.distance_sq) continue;
        const Node& node = nodes_[e.node];
        if (node.left < 0) {
            for (int i = node.begin; i < node.end; ++i) {
                // The triangle's own box first: a few instructions rule most of a leaf out.
                const double* lo = &box_lo_[3 * std::size_t(i)];
                const double* hi = &box_hi_[3 * std::size_t(i)];
                double gap = 0.0;
                for (int k = 0; k < 3; ++k) {
                    const double g = std::max(0.0, std::max(lo[k] - p[k], p[k] - hi[k]));
                    gap += g * g;
                }
                if (gap > best.distance_sq) continue;
                const int f = order_[i];
                const double* t = &packed_[9 * std::size_t(i)];
                const Vec3 q =
                    closest_on_triangle(p, Vec3(t[0], t[1], t[2]), Vec3(t[3], t[4], t[5]), Vec3(t[6], t[7], t[8]));
                const double d2 = (q - p).squaredNorm();
                if (d2 < best.distance_sq || (d2 == best.distance_sq && f < best.face)) {
                    best.distance_sq = d2;
                    best.face = f;
                    best.point = q;
                }
            }
            continue;
        }
        const double dl = nodes_[node.left].box.squaredExteriorDistance(p);
        const double dr = nodes_[node.right].box.squaredExteriorDistance(p);
        const bool left_first = dl <= dr;
        const Entry near{left_first ? node.left : node.right, left_first ? dl : dr};
        const Entry far{left_first ? node.right : node.left, left_first ? dr : dl};
        // The tree is at most 62 levels deep (build stops at 60): two entries per level fit.
        if (far.distance_sq <= best.distance_sq) stack[top++] = far;
        if (near.distance_sq <= best.distance_sq) stack[top++] = near;
    }
}

TriangleBVH::Closest TriangleBVH::closest_point(const Vec3& p) const {
    return closest_point(p, std::numeric_limits<double>::infinity());
}

TriangleBVH::Closest TriangleBVH::closest_point(const Vec3& p, double max_distance_sq) const {
    Closest best;
    best.distance_sq = max_distance_sq;
    if (!nodes_.empty()) closest_search(p, best);
    return best;
}

bool TriangleBVH::segment_hits(const Vec3& a, const Vec3& b, double t_min, double t_max,
                               const std::vector<int>& ignore) const {
    if (nodes_.empty()) return false;
    const Vec3 d = b - a;
    const Vec3 inv_d = d.cwiseInverse();
    int stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
        const Node& node = nodes_[stack[--top]];
        if (!ray_box(a, inv_d, node.box, t_min, t_max)) continue;
        if (node.left < 0) {
            for (int i = node.begin; i < node.end; ++i) {
                const int f = order_[i];
                if (!ignore.empty() && std::find(ignore.begin(), ignore.end(), f) != ignore.end()) continue;
                const double* c = &packed_[9 * std::size_t(i)];
                const double t =
                    ray_triangle(a, d, Vec3(c[0], c[1], c[2]), Vec3(c[3], c[4], c[5]), Vec3(c[6], c[7], c[8]));
                if (t > t_min && t < t_max) return true;
            }
        } else if (top + 2 <= 128) {
            stack[top++] = node.left;
            stack[top++] = node.right;
        }
    }
    return false;
}

double TriangleBVH::ray_first_hit(const Vec3& o, const Vec3& d, double t_min, int* face_out) const {
    double best = std::numeric_limits<double>::infinity();
    int best_face = -1;
    if (!nodes_.empty()) {
        const Vec3 inv_d = d.cwiseInverse();
        int stack[128];
        int top = 0;
        stack[top++] = 0;
        while (top > 0) {
            const Node& node = nodes_[stack[--top]];
            if (!ray_box(o, inv_d, node.box, t_min, best)) continue;
            if (node.left < 0) {
                for (int i = node.begin; i < node.end; ++i) {
                    const int f = order_[i];
                    const double* c = &packed_[9 * std::size_t(i)];
                    const double t =
                        ray_triangle(o, d, Vec3(c[0], c[1], c[2]), Vec3(c[3], c[4], c[5]), Vec3(c[6], c[7], c[8]));
                    if (t >= t_min && (t < best || (t == best && f < best_face))) {
                        best = t;
                        best_face = f;
                    }
                }
            } else if (top + 2 <= 128) {
                stack[top++] = node.left;
                stack[top++] = node.right;
            }
        }
    }
    if (face_out) *face_out = best_face;
    return best_face < 0 ? -1.0 : best;
}

int TriangleBVH::ray_count_hits(const Vec3& o, const Vec3& d) const {
    if (nodes_.empty()) return 0;
    const Vec3 inv_d = d.cwiseInverse();
    const double inf = std::numeric_limits<double>::infinity();
    int count = 0;
    int stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
        const Node& node = nodes_[stack[--top]];
        if (!ray_box(o, inv_d, node.box, 0.0, inf)) continue;
        if (node.left < 0) {
            for (int i = node.begin; i < node.end; ++i) {
                const double* c = &packed_[9 * std::size_t(i)];
                const double t =
                    ray_triangle(o, d, Vec3(c[0], c[1], c[2]), Vec3(c[3], c[4], c[5]), Vec3(c[6], c[7], c[8]));
                if (t > 0) ++count;
            }
        } else if (top + 2 <= 128) {
            stack[top++] = node.left;
            stack[top++] = node.right;
        }
    }
    return count;
}

} // namespace autorig
