#include "autorig/sphere_graph.h"

#include "autorig/bvh.h"
#include "autorig/parallel.h"

#include <algorithm>
#include <functional>
#include <limits>
#include <queue>

namespace autorig {

SphereGraph build_sphere_graph(const MedialSamples& spheres, const TriangleBVH& bvh, const SphereGraphOptions& options,
                               const Progress* progress) {
    const int n = static_cast<int>(spheres.points.rows());
    SphereGraph g;
    g.centers = spheres.points;
    g.radii = spheres.radii;
    g.adjacency.assign(n, {});
    g.component.assign(n, -1);
    g.path.setConstant(n, n, std::numeric_limits<double>::infinity());
    if (n == 0) return g;

    // 1. Edges: overlapping pairs (j > i) whose segment stays inside (crosses no triangle).
    std::vector<std::vector<int>> forward(n);
    parallel_for(n, options.threads, [&](std::size_t si) {
        const int i = static_cast<int>(si);
        const Vec3 ci = g.centers.row(i).transpose();
        for (int j = i + 1; j < n; ++j) {
            const Vec3 cj = g.centers.row(j).transpose();
            const double reach = g.radii[i] + g.radii[j];
            if ((ci - cj).squaredNorm() >= reach * reach) continue;
            if (bvh.segment_hits(ci, cj, 0.0, 1.0)) continue;
            forward[i].push_back(j);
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
