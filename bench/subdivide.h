#pragma once
// Mesh enlargement for benchmarks: 1-to-4 midpoint splits while they fit, then 1-to-3
// centroid splits of the first faces up to an exact count (both keep a closed mesh closed).
#include "autorig/core/types.h"

#include <map>
#include <vector>

namespace autorig::bench {

inline void midpoint_subdivide(Points& V, Triangles& F) {
    std::map<std::pair<int, int>, int> mid;
    std::vector<Vec3> verts(V.rows());
    for (int i = 0; i < V.rows(); ++i) verts[i] = V.row(i).transpose();
    auto midpoint = [&](int a, int b) {
        const auto key = std::make_pair(std::min(a, b), std::max(a, b));
        auto it = mid.find(key);
        if (it != mid.end()) return it->second;
        verts.push_back(0.5 * (verts[a] + verts[b]));
        const int id = static_cast<int>(verts.size()) - 1;
        mid.emplace(key, id);
        return id;
    };
    Triangles out(F.rows() * 4, 3);
    for (int f = 0; f < F.rows(); ++f) {
        const int a = F(f, 0), b = F(f, 1), c = F(f, 2);
        const int ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
        out.row(4 * f + 0) << a, ab, ca;
        out.row(4 * f + 1) << ab, b, bc;
        out.row(4 * f + 2) << ca, bc, c;
        out.row(4 * f + 3) << ab, bc, ca;
    }
    V.resize(static_cast<int>(verts.size()), 3);
    for (std::size_t i = 0; i < verts.size(); ++i) V.row(static_cast<int>(i)) = verts[i].transpose();
    F = out;
}

inline void centroid_split(Points& V, Triangles& F, int count) {
    const int nv = static_cast<int>(V.rows()), nf = static_cast<int>(F.rows());
    V.conservativeResize(nv + count, 3);
    F.conservativeResize(nf + 2 * count, 3);
    for (int k = 0; k < count; ++k) {
        const int a = F(k, 0), b = F(k, 1), c = F(k, 2), m = nv + k;
        V.row(m) = (V.row(a) + V.row(b) + V.row(c)) / 3.0;
        F.row(k) << a, b, m;
        F.row(nf + 2 * k) << b, c, m;
        F.row(nf + 2 * k + 1) << c, a, m;
    }
}

/// Subdivides (V, F) to exactly `target` triangles (target >= #F, same parity as #F).
inline void subdivide_to(Points& V, Triangles& F, long target) {
    while (F.rows() * 4 <= target) midpoint_subdivide(V, F);
    centroid_split(V, F, static_cast<int>((target - F.rows()) / 2));
}

} // namespace autorig::bench
