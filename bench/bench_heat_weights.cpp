// Heat-weight time and peak memory on a shared character refined to a given vertex count.
// Usage: bench_heat_weights [--character NAME] [--vertices N] [--runs R] [--threads T]
// Prints one JSON object per line: vertices, faces, bones, median wall seconds (total and
// per phase), median CPU seconds of the process during the call (all threads), peak
// resident memory of the process in MB.
// The mesh is refined by longest-edge bisection (each split adds one vertex at an edge's
// midpoint), so the surface and therefore the weights stay those of the original mesh.
#include "autorig/core/skeleton.h"
#include "autorig/embed/templates.h"
#include "autorig/prep/repair.h"
#include "autorig/skin/heat_weights.h"
#include "autorig/tools/eval.h"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <queue>
#include <string>
#include <unordered_map>
#include <vector>

using namespace autorig;

namespace {

using Clock = std::chrono::steady_clock;

std::uint64_t edge_key(int a, int b) {
    if (a > b) std::swap(a, b);
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) | static_cast<std::uint32_t>(b);
}

// Splits the longest edge (of every face holding it) until the mesh has `target` vertices.
void refine(Points& V, Triangles& F, Eigen::Index target) {
    std::vector<Vec3> pts(static_cast<std::size_t>(V.rows()));
    for (Eigen::Index i = 0; i < V.rows(); ++i) pts[static_cast<std::size_t>(i)] = V.row(i).transpose();
    std::vector<std::array<int, 3>> tris(static_cast<std::size_t>(F.rows()));
    for (Eigen::Index f = 0; f < F.rows(); ++f) tris[static_cast<std::size_t>(f)] = {F(f, 0), F(f, 1), F(f, 2)};
    std::unordered_map<std::uint64_t, std::vector<int>> faces_of;
    using Item = std::pair<double, std::uint64_t>;
    std::priority_queue<Item> queue;
    auto add_edge = [&](int a, int b, int f) {
        const std::uint64_t k = edge_key(a, b);
        auto& list = faces_of[k];
        if (list.empty())
            queue.push({(pts[static_cast<std::size_t>(a)] - pts[static_cast<std::size_t>(b)]).squaredNorm(), k});
        list.push_back(f);
    };
    for (std::size_t f = 0; f < tris.size(); ++f)
        for (int k = 0; k < 3; ++k) add_edge(tris[f][k], tris[f][(k + 1) % 3], static_cast<int>(f));
    while (static_cast<Eigen::Index>(pts.size()) < target && !queue.empty()) {
        const std::uint64_t key = queue.top().second;
        queue.pop();
        auto it = faces_of.find(key);
        if (it == faces_of.end()) continue; // already split
        const std::vector<int> faces = it->second;
        faces_of.erase(it);
        const int a = static_cast<int>(key >> 32), b = static_cast<int>(key & 0xffffffffu);
        const int m = static_cast<int>(pts.size());
        pts.push_back(0.5 * (pts[static_cast<std::size_t>(a)] + pts[static_cast<std::size_t>(b)]));
        for (int f : faces) {
            std::array<int, 3> t = tris[static_cast<std::size_t>(f)];
            int r = 0;
            while (!((t[r] == a && t[(r + 1) % 3] == b) || (t[r] == b && t[(r + 1) % 3] == a))) ++r;
            const int p = t[r], q = t[(r + 1) % 3], c = t[(r + 2) % 3]; // edge p->q, opposite c
            const int g = static_cast<int>(tris.size());
            tris[static_cast<std::size_t>(f)] = {p, m, c};
            tris.push_back({m, q, c});
            // Edge q-c now belongs to g instead of f.
            for (int& x : faces_of[edge_key(q, c)])
                if (x == f) x = g;
            add_edge(p, m, f);
            add_edge(m, q, g);
            add_edge(m, c, f);
            faces_of[edge_key(m, c)].push_back(g);
        }
    }
    V.resize(static_cast<Eigen::Index>(pts.size()), 3);
    for (std::size_t i = 0; i < pts.size(); ++i) V.row(static_cast<Eigen::Index>(i)) = pts[i].transpose();
    F.resize(static_cast<Eigen::Index>(tris.size()), 3);
    for (std::size_t f = 0; f < tris.size(); ++f)
        for (int k = 0; k < 3; ++k) F(static_cast<Eigen::Index>(f), k) = tris[f][k];
}

double peak_rss_mb() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return static_cast<double>(u.ru_maxrss) / 1024.0; // Linux: kilobytes
}

double cpu_seconds() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
           1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n == 0 ? 0.0 : (n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
}

} // namespace

int main(int argc, char** argv) {
    std::string character = "cesiumman";
    Eigen::Index target = 20000;
    int runs = 3, threads = 0;
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string a = argv[i];
        if (a == "--character")
            character = argv[i + 1];
        else if (a == "--vertices")
            target = std::atol(argv[i + 1]);
        else if (a == "--runs")
            runs = std::atoi(argv[i + 1]);
        else if (a == "--threads")
            threads = std::atoi(argv[i + 1]);
        else {
            std::fprintf(stderr, "unknown option %s\n", argv[i]);
            return 1;
        }
    }
    const Reference ref = load_reference(std::string(AUTORIG_SHARED_DATA_DIR) + "/characters/" + character);
    const Skeleton rig = template_on_reference(ref, template_skeleton(ref.template_name));
    const RepairedMesh rm = repair(ref.mesh);
    Points V = rm.V;
    Triangles F = rm.F;
    refine(V, F, target);
    const double rss_before = peak_rss_mb();

    // Phase boundaries come from the progress fractions heat_weights reports.
    std::vector<std::pair<double, Clock::time_point>> marks;
    Progress progress;
    progress.on_progress = [&](const std::string&, double f) { marks.push_back({f, Clock::now()}); };
    HeatWeightsOptions options;
    options.threads = threads;
    std::vector<double> cpu, total, visibility, assembly, factor, solve;
    std::size_t bones = 0;
    for (const Joint& j : rig.joints)
        if (!j.tip) ++bones;
    for (int r = 0; r < runs; ++r) {
        marks.clear();
        const double c0 = cpu_seconds();
        const auto t0 = Clock::now();
        const Weights W = heat_weights(V, F, rig, options, &progress);
        const auto t1 = Clock::now();
        total.push_back(std::chrono::duration<double>(t1 - t0).count());
        cpu.push_back(cpu_seconds() - c0);
        auto at = [&](double f) {
            for (const auto& [g, t] : marks)
                if (g == f) return std::chrono::duration<double>(t - t0).count();
            return 0.0;
        };
        visibility.push_back(at(0.3) - at(0.0));
        assembly.push_back(at(0.4) - at(0.3));
        factor.push_back(at(0.7) - at(0.4));
        solve.push_back(at(0.95) - at(0.7));
        if (W.rows() != V.rows()) return 2;
    }
    std::printf("{\"character\": \"%s\", \"vertices\": %ld, \"faces\": %ld, \"bones\": %zu, \"threads\": %d, "
                "\"runs\": %d, \"seconds\": %.4f, \"cpu_seconds\": %.4f, \"visibility\": %.4f, \"assembly\": %.4f, "
                "\"factorization\": %.4f, "
                "\"solves\": %.4f, \"peak_rss_mb\": %.1f, \"rss_before_mb\": %.1f}\n",
                character.c_str(), static_cast<long>(V.rows()), static_cast<long>(F.rows()), bones, threads, runs,
                median(total), median(cpu), median(visibility), median(assembly), median(factor), median(solve),
                peak_rss_mb(), rss_before);
    return 0;
}
