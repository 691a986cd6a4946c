#include "autorig/field/sphere_graph.h"

#include "autorig/core/bvh.h"
#include "autorig/core/parallel.h"
#include "autorig/field/distance_field.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>

namespace autorig {

namespace {

/// Uniform grid of sphere centres for "is any other centre inside this ball" queries.
class CentreGrid {
public:
    CentreGrid(const Points& c, int resolution) : c_(c), res_(resolution) {
        box_ = Eigen::AlignedBox3d(c.colwise().minCoeff().transpose(), c.colwise().maxCoeff().transpose());
        cell_ = std::max(box_.sizes().maxCoeff(), 1e-12) / res_;
        lists_.resize(std::size_t(res_) * res_ * res_);
        for (int i = 0; i < c.rows(); ++i) {
            const auto k = index3(c.row(i).transpose());
            lists_[(std::size_t(k[2]) * res_ + k[1]) * res_ + k[0]].push_back(i);
        }
    }
    /// True when a centre other than a and b lies strictly inside the ball (m, sqrt(r2)).
    bool any_inside(const Vec3& m, double r2, int a, int b) const {
        const double r = std::sqrt(r2);
        const auto lo = index3(m - Vec3::Constant(r)), hi = index3(m + Vec3::Constant(r));
        for (int z = lo[2]; z <= hi[2]; ++z)
            for (int y = lo[1]; y <= hi[1]; ++y)
                for (int x = lo[0]; x <= hi[0]; ++x)
                    for (int k : lists_[(std::size_t(z) * res_ + y) * res_ + x])
                        if (k != a && k != b && (Vec3(c_.row(k).transpose()) - m).squaredNorm() < r2) return true;
        return false;
    }

private:
    std::array<int, 3> index3(const Vec3& p) const {
        std::array<int, 3> i{};
        for (int k = 0; k < 3; ++k)
            i[k] = std::clamp(static_cast<int>(std::floor((p[k] - box_.min()[k]) / cell_)), 0, res_ - 1);
        return i;
    }
    const Points& c_;
    int res_;
    Eigen::AlignedBox3d box_;
    double cell_ = 1.0;
    std::vector<std::vector<int>> lists_;
};

} // namespace

SphereGraph build_sphere_graph(const MedialSamples& spheres, const DistanceField& field, const TriangleBVH& bvh,
                               const SphereGraphOptions& options, const Progress* progress) {
    const int n = static_cast<int>(spheres.points.rows());
    SphereGraph g;
    g.centers = spheres.points;
    g.radii = spheres.radii;
    g.adjacency.assign(n, {});
    g.component.assign(n, -1);
    g.path.setConstant(n, n, std::numeric_limits<double>::infinity());
    if (n == 0) return g;

    // 1. Edges (j > i): overlapping pairs whose segment crosses no triangle, and Gabriel
    //    pairs whose segment stays well inside.
    const CentreGrid grid(g.centers, 24);
    const double step = 0.5 / (1 << field.max_depth());
    std::vector<std::vector<int>> forward(n);
    parallel_for(n, options.threads, [&](std::size_t si) {
        const int i = static_cast<int>(si);
        const Vec3 ci = g.centers.row(i).transpose();
        for (int j = i + 1; j < n; ++j) {
            const Vec3 cj = g.centers.row(j).transpose();
            const double reach = g.radii[i] + g.radii[j];
            const double len2 = (ci - cj).squaredNorm();
            if (len2 < reach * reach) {
                if (!bvh.segment_hits(ci, cj, 0.0, 1.0)) forward[i].push_back(j);
                continue;
            }
            if (!options.gabriel_edges) continue;
            const Vec3 mid = 0.5 * (ci + cj);
            if (grid.any_inside(mid, 0.25 * len2, i, j)) continue;
            const double deepest_allowed = -options.gabriel_depth * std::min(g.radii[i], g.radii[j]);
            const int samples = std::max(2, static_cast<int>(std::ceil(std::sqrt(len2) / step)));
            bool inside = true;
            for (int k = 0; k <= samples && inside; ++k)
                inside = field.distance(ci + (cj - ci) * (double(k) / samples)) <= deepest_allowed;
            if (inside && !bvh.segment_hits(ci, cj, 0.0, 1.0)) forward[i].push_back(j);
        }
    });
    for (int i = 0; i < n; ++i)
        for (int j : forward[i]) {
            g.adjacency[i].push_back(j);
            g.adjacency[j].push_back(i);
        }
    for (auto& list : g.adjacency) std::sort(list.begin(), list.end());
    report_progress(progress, "graph", 0.2);
    check_cancel(progress);

    // 2. Components, ranked by volume so that 0 is the main body.
    std::vector<double> component_volume; // by rank, after each labelling
    auto label_components = [&]() {
        std::vector<int> raw(n, -1);
        std::vector<double> volume;
        for (int s = 0; s < n; ++s) {
            if (raw[s] >= 0) continue;
            const int label = static_cast<int>(volume.size());
            volume.push_back(0.0);
            std::vector<int> stack{s};
            raw[s] = label;
            while (!stack.empty()) {
                const int v = stack.back();
                stack.pop_back();
                volume[label] += g.radii[v] * g.radii[v] * g.radii[v];
                for (int w : g.adjacency[v])
                    if (raw[w] < 0) {
                        raw[w] = label;
                        stack.push_back(w);
                    }
            }
        }
        std::vector<int> rank(volume.size());
        for (std::size_t k = 0; k < rank.size(); ++k) rank[k] = static_cast<int>(k);
        std::stable_sort(rank.begin(), rank.end(), [&](int a, int b) { return volume[a] > volume[b]; });
        std::vector<int> relabel(volume.size());
        for (std::size_t k = 0; k < rank.size(); ++k) relabel[rank[k]] = static_cast<int>(k);
        for (int s = 0; s < n; ++s) g.component[s] = relabel[raw[s]];
        component_volume.assign(volume.size(), 0.0);
        for (std::size_t k = 0; k < rank.size(); ++k) component_volume[k] = volume[rank[k]];
        return static_cast<int>(volume.size());
    };
    int components = label_components();

    // Length of the segment between two sphere centres that runs outside the mesh (by the
    // field's sign, whose inside the spheres were packed in), sampled at half a finest
    // cell; sampling stops once it exceeds `stop`.
    auto outside_length = [&](int i, int j, double stop) {
        const Vec3 a = g.centers.row(i).transpose(), b = g.centers.row(j).transpose();
        const double length = (g.centers.row(i) - g.centers.row(j)).norm();
        const int samples = std::max(2, static_cast<int>(std::ceil(length / step)));
        const double piece = length / samples;
        double outside = 0.0;
        for (int s = 0; s <= samples && outside <= stop; ++s)
            if (field.distance(a + (b - a) * (double(s) / samples)) >= 0.0) outside += piece;
        return outside;
    };

    // 2b. Bridges between components: sphere pairs whose segment is outside the mesh
    //     for at most bridge_gap.
    if (options.bridge_gap > 0.0 && components > 1) {
        struct Candidate {
            int i, j;
            double outside, length;
        };
        // Per component pair, only the few sphere pairs with the smallest surface gap are
        // tested. Outside is the field's sign, whose inside the spheres were packed in.
        std::vector<Candidate> all;
        for (int i = 0; i < n; ++i)
            for (int j = i + 1; j < n; ++j) {
                if (g.component[i] == g.component[j]) continue;
                const double length = (g.centers.row(i) - g.centers.row(j)).norm();
                const double gap = length - g.radii[i] - g.radii[j];
                if (gap <= options.bridge_reach) all.push_back({i, j, gap, length});
            }
        auto pair_key = [&](const Candidate& c) {
            const int a = g.component[c.i], b = g.component[c.j];
            return std::make_pair(std::min(a, b), std::max(a, b));
        };
        std::sort(all.begin(), all.end(), [&](const Candidate& x, const Candidate& y) {
            const auto kx = pair_key(x), ky = pair_key(y);
            if (kx != ky) return kx < ky;
            if (x.outside != y.outside) return x.outside < y.outside;
            return x.i != y.i ? x.i < y.i : x.j < y.j;
        });
        std::vector<Candidate> candidates;
        for (std::size_t k = 0; k < all.size();) {
            std::size_t end = k;
            while (end < all.size() && pair_key(all[end]) == pair_key(all[k])) ++end;
            for (std::size_t m = k; m < std::min(end, k + std::size_t(options.bridge_candidates)); ++m)
                candidates.push_back(all[m]);
            k = end;
        }
        parallel_for(candidates.size(), options.threads, [&](std::size_t k) {
            Candidate& c = candidates[k];
            c.outside = outside_length(c.i, c.j, options.bridge_gap);
        });
        std::vector<Candidate> kept;
        for (const Candidate& c : candidates)
            if (c.outside <= options.bridge_gap) kept.push_back(c);
        // Every tested pair within the gap becomes an edge, not just a spanning tree's:
        // pieces that touch along a seam connect along it, so chains can pass side by
        // side (a single bridge would force both legs through one sphere).
        std::size_t bridges = 0;
        for (const Candidate& c : kept) {
            auto& ai = g.adjacency[c.i];
            auto& aj = g.adjacency[c.j];
            ai.insert(std::lower_bound(ai.begin(), ai.end(), c.j), c.j);
            aj.insert(std::lower_bound(aj.begin(), aj.end(), c.i), c.i);
            ++bridges;
        }
        if (bridges > 0) components = label_components();
        g.bridges = bridges;
    }

    // 2c. Detached limbs: a component with a real share of the body's volume (a robot's
    //     arm whose shoulder plate has come apart in a pose, a cartoon's floating hands)
    //     is linked to the main body by one edge, the pair of its nearest spheres (by
    //     surface gap, within bridge_reach) whose segment runs outside least. Nearest
    //     component first, so a hand can link through the forearm linked before it.
    if (options.detached_volume > 0.0 && options.bridge_reach > 0.0) {
        const double body_volume = component_volume.empty() ? 0.0 : component_volume[0];
        while (components > 1) {
            struct Pair {
                double gap;
                int i, j;
                bool operator<(const Pair& o) const {
                    return gap != o.gap ? gap < o.gap : (i != o.i ? i < o.i : j < o.j);
                }
            };
            // Per large component, its sphere pairs with the main body, nearest first.
            std::vector<std::vector<Pair>> near(static_cast<std::size_t>(components));
            for (int i = 0; i < n; ++i) {
                const int c = g.component[i];
                if (c == 0 || component_volume[c] < options.detached_volume * body_volume) continue;
                for (int j = 0; j < n; ++j) {
                    if (g.component[j] != 0) continue;
                    const double gap = (g.centers.row(i) - g.centers.row(j)).norm() - g.radii[i] - g.radii[j];
                    if (gap <= options.bridge_reach) near[c].push_back({gap, i, j});
                }
            }
            int best = -1;
            for (int c = 1; c < components; ++c) {
                if (near[c].empty()) continue;
                std::sort(near[c].begin(), near[c].end());
                if (best < 0 || near[c].front() < near[best].front()) best = c;
            }
            if (best < 0) break;
            auto& pairs = near[best];
            pairs.resize(std::min(pairs.size(), std::size_t(std::max(1, options.bridge_candidates))));
            double least = std::numeric_limits<double>::infinity();
            Pair link = pairs.front();
            for (const Pair& p : pairs) {
                const double outside = outside_length(p.i, p.j, std::numeric_limits<double>::infinity());
                if (outside < least) least = outside, link = p; // pairs are in gap order: ties keep the nearer
            }
            auto& ai = g.adjacency[link.i];
            auto& aj = g.adjacency[link.j];
            ai.insert(std::lower_bound(ai.begin(), ai.end(), link.j), link.j);
            aj.insert(std::lower_bound(aj.begin(), aj.end(), link.i), link.i);
            ++g.links;
            components = label_components();
        }
    }

    // 3. Shortest paths: Dijkstra from every sphere, each writing only its own column
    //    (column-major storage: column s is contiguous).
    parallel_for(n, options.threads, [&](std::size_t src) {
        double* dist = g.path.data() + src * std::size_t(n);
        using Item = std::pair<double, int>;
        std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
        dist[src] = 0.0;
        heap.emplace(0.0, static_cast<int>(src));
        while (!heap.empty()) {
            const auto [d, v] = heap.top();
            heap.pop();
            if (d > dist[v]) continue;
            for (int w : g.adjacency[v]) {
                const double nd = d + (g.centers.row(v) - g.centers.row(w)).norm();
                if (nd < dist[w]) {
                    dist[w] = nd;
                    heap.emplace(nd, w);
                }
            }
        }
    });
    // Symmetrize exactly (d(a,b) and d(b,a) may differ in the last bit through summation order).
    for (int a = 0; a < n; ++a)
        for (int b = a + 1; b < n; ++b) {
            const double m = std::min(g.path(a, b), g.path(b, a));
            g.path(a, b) = g.path(b, a) = m;
        }
    report_progress(progress, "graph", 1.0);
    return g;
}

} // namespace autorig
