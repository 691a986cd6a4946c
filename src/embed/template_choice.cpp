#include "autorig/embed/template_choice.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

namespace autorig {

namespace {

int root(std::vector<int>& parent, int x) {
    while (parent[static_cast<std::size_t>(x)] != x)
        x = parent[static_cast<std::size_t>(x)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
    return x;
}

} // namespace

TemplateChoice choose_template(const Points& V, const Triangles& F, const TemplateChoiceOptions& options) {
    TemplateChoice out;
    const Vec3 lo = V.colwise().minCoeff().transpose(), hi = V.colwise().maxCoeff().transpose();
    const double height = hi.y() - lo.y();
    const double top = lo.y() + options.slab * height;

    // Area-weighted samples: each face gets samples in proportion to its area, placed on a
    // fixed lattice of barycentric points, so the answer does not depend on a seed.
    double total_area = 0.0;
    std::vector<double> area(static_cast<std::size_t>(F.rows()));
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
        const Vec3 a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
        area[static_cast<std::size_t>(f)] = 0.5 * (b - a).cross(c - a).norm();
        total_area += area[static_cast<std::size_t>(f)];
    }
    struct Sample {
        double x, z, w;
    };
    std::vector<Sample> low;
    if (total_area > 0.0) {
        const double per_area = options.samples / total_area;
        for (Eigen::Index f = 0; f < F.rows(); ++f) {
            const Vec3 a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
            if (std::min({a.y(), b.y(), c.y()}) > top) continue;
            const double fa = area[static_cast<std::size_t>(f)];
            // k by k lattice of sub-triangle centres: k^2 samples, about per_area * fa of them.
            const int k = std::max(1, static_cast<int>(std::ceil(std::sqrt(per_area * fa))));
            const double w = fa / (k * k);
            for (int i = 0; i < k; ++i)
                for (int j = 0; j < k - i; ++j)
                    for (int up = 0; up < 2; ++up) {
                        if (up && j == k - i - 1) continue;
                        const double u = (i + (up ? 2.0 : 1.0) / 3.0) / k, v = (j + (up ? 2.0 : 1.0) / 3.0) / k;
                        const Vec3 p = a + u * (b - a) + v * (c - a);
                        if (p.y() <= top) low.push_back({p.x(), p.z(), w});
                    }
        }
    }
    // Contacts: samples joined when within `join` of each other across the ground (a grid
    // of cells of that size, neighbours compared).
    const double join = options.join * std::max({hi.x() - lo.x(), hi.z() - lo.z(), 1e-12});
    std::map<std::pair<long long, long long>, std::vector<int>> grid;
    for (std::size_t i = 0; i < low.size(); ++i)
        grid[{static_cast<long long>(std::floor(low[i].x / join)), static_cast<long long>(std::floor(low[i].z / join))}]
            .push_back(static_cast<int>(i));
    std::vector<int> parent(low.size());
    std::iota(parent.begin(), parent.end(), 0);
    for (const auto& [cell, members] : grid)
        for (long long dx = -1; dx <= 1; ++dx)
            for (long long dz = -1; dz <= 1; ++dz) {
                const auto it = grid.find({cell.first + dx, cell.second + dz});
                if (it == grid.end()) continue;
                for (int i : members)
                    for (int j : it->second) {
                        if (j <= i) continue;
                        const double ex = low[static_cast<std::size_t>(i)].x - low[static_cast<std::size_t>(j)].x;
                        const double ez = low[static_cast<std::size_t>(i)].z - low[static_cast<std::size_t>(j)].z;
                        if (ex * ex + ez * ez <= join * join)
                            parent[static_cast<std::size_t>(root(parent, i))] = root(parent, j);
                    }
            }
    std::map<int, double> weight;
    double slab_area = 0.0;
    for (std::size_t i = 0; i < low.size(); ++i) {
        weight[root(parent, static_cast<int>(i))] += low[i].w;
        slab_area += low[i].w;
    }
    for (const auto& [r, w] : weight) out.shares.push_back(slab_area > 0.0 ? w / slab_area : 0.0);
    std::sort(out.shares.begin(), out.shares.end(), std::greater<double>());
    out.contacts = static_cast<int>(
        std::count_if(out.shares.begin(), out.shares.end(), [&](double s) { return s >= options.min_share; }));

    const double third = out.shares.size() >= 3 ? out.shares[2] : 0.0;
    const double quadruped = std::min(1.0, third / (2.0 * options.min_share));
    out.candidates = {{"human", 1.0 - quadruped}, {"quadruped", quadruped}};
    std::stable_sort(out.candidates.begin(), out.candidates.end(),
                     [](const TemplateCandidate& a, const TemplateCandidate& b) { return a.score > b.score; });
    out.name = out.candidates[0].name;
    out.confidence = out.candidates[0].score - out.candidates[1].score;
    return out;
}

} // namespace autorig
