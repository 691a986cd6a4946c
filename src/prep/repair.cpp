#include "autorig/prep/repair.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <unordered_map>

namespace autorig {

namespace {

struct UnionFind {
    std::vector<int> parent;
    explicit UnionFind(int n) : parent(static_cast<std::size_t>(n)) { std::iota(parent.begin(), parent.end(), 0); }
    int find(int x) {
        while (parent[static_cast<std::size_t>(x)] != x) {
            parent[static_cast<std::size_t>(x)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
            x = parent[static_cast<std::size_t>(x)];
        }
        return x;
    }
    void unite(int a, int b) {
        a = find(a);
        b = find(b);
        if (a != b) parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
    }
};

struct CellKey {
    std::int64_t x, y, z;
    bool operator==(const CellKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct CellHash {
    std::size_t operator()(const CellKey& k) const {
        // Unsigned arithmetic: wrapping is the point of a hash, and signed overflow is undefined.
        return static_cast<std::size_t>(static_cast<std::uint64_t>(k.x) * 73856093ULL ^
                                        static_cast<std::uint64_t>(k.y) * 19349663ULL ^
                                        static_cast<std::uint64_t>(k.z) * 83492791ULL);
    }
};

// Representative (lowest index) of every input vertex, welding within `tol`.
std::vector<int> weld(const Points& V, double tol) {
    const auto n = static_cast<int>(V.rows());
    std::vector<int> rep(static_cast<std::size_t>(n));
    if (!(tol > 0)) {
        // Exact duplicates only.
        std::vector<int> order(static_cast<std::size_t>(n));
        std::iota(order.begin(), order.end(), 0);
        std::sort(order.begin(), order.end(), [&](int a, int b) {
            for (int k = 0; k < 3; ++k)
                if (V(a, k) != V(b, k)) return V(a, k) < V(b, k);
            return a < b;
        });
        for (std::size_t i = 0; i < order.size(); ++i) {
            const int v = order[i];
            rep[static_cast<std::size_t>(v)] =
                (i > 0 && V.row(v) == V.row(order[i - 1])) ? rep[static_cast<std::size_t>(order[i - 1])] : v;
        }
        return rep;
    }
    std::unordered_map<CellKey, std::vector<int>, CellHash> grid;
    grid.reserve(static_cast<std::size_t>(n));
    const double inv = 1.0 / tol, tol2 = tol * tol;
    // Cells counted from the box's corner: far from the origin (georeferenced or CAD data at
    // 1e9 and beyond) the absolute cell index would leave the int64 range; from the corner
    // it stays within the box's size over the tolerance, clamped for a tolerance that
    // small against the box.
    const Vec3 lo = V.colwise().minCoeff().transpose();
    const auto cell = [&](int v, int k) {
        const double c = std::floor((V(v, k) - lo[k]) * inv);
        return static_cast<std::int64_t>(std::min(c, 9.0e18));
    };
    for (int v = 0; v < n; ++v) {
        const CellKey c{cell(v, 0), cell(v, 1), cell(v, 2)};
        int found = -1;
        for (int dx = -1; dx <= 1 && found < 0; ++dx)
            for (int dy = -1; dy <= 1 && found < 0; ++dy)
                for (int dz = -1; dz <= 1 && found < 0; ++dz) {
                    auto it = grid.find(CellKey{c.x + dx, c.y + dy, c.z + dz});
                    if (it == grid.end()) continue;
                    for (int r : it->second)
                        if ((V.row(r) - V.row(v)).squaredNorm() <= tol2 && (found < 0 || r < found)) found = r;
                }
        if (found >= 0) {
            rep[static_cast<std::size_t>(v)] = found;
        } else {
            rep[static_cast<std::size_t>(v)] = v;
            grid[c].push_back(v);
        }
    }
    return rep;
}

} // namespace

RepairedMesh repair(const Mesh& mesh, const RepairOptions& options, const Progress* progress) {
    RepairedMesh out;
    RepairReport& r = out.report;
    const auto nv_in = static_cast<int>(mesh.V.rows());
    const auto nf_in = static_cast<int>(mesh.F.rows());
    r.input_vertices = static_cast<std::size_t>(nv_in);
    r.input_faces = static_cast<std::size_t>(nf_in);
    if (nv_in == 0) return out;

    const Vec3 lo = mesh.V.colwise().minCoeff().transpose(), hi = mesh.V.colwise().maxCoeff().transpose();
    const double diag = (hi - lo).stableNorm(); // the plain norm overflows for boxes past 1e154
    report_progress(progress, "repair", 0.0);

    const std::vector<int> rep = weld(mesh.V, options.weld_tolerance * diag);
    for (int v = 0; v < nv_in; ++v)
        if (rep[static_cast<std::size_t>(v)] != v) ++r.welded_vertices;

    // Faces on representatives; drop degenerate and duplicate ones (first occurrence kept).
    // Area against the box's diagonal squared, measured on edges divided by the diagonal so
    // that neither side overflows or underflows at extreme scales.
    const double area_eps = 1e-14, inv_diag = diag > 0 ? 1.0 / diag : 0.0;
    std::vector<std::array<int, 3>> faces;
    std::vector<int> face_src;
    faces.reserve(static_cast<std::size_t>(nf_in));
    std::vector<std::pair<std::array<int, 3>, int>> keys;
    keys.reserve(static_cast<std::size_t>(nf_in));
    for (int f = 0; f < nf_in; ++f) {
        std::array<int, 3> t{rep[static_cast<std::size_t>(mesh.F(f, 0))], rep[static_cast<std::size_t>(mesh.F(f, 1))],
                             rep[static_cast<std::size_t>(mesh.F(f, 2))]};
        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
            ++r.degenerate_faces;
            continue;
        }
        const Vec3 a = mesh.V.row(t[0]), b = mesh.V.row(t[1]), c = mesh.V.row(t[2]);
        if (((b - a) * inv_diag).cross((c - a) * inv_diag).norm() <= area_eps) {
            ++r.degenerate_faces;
            continue;
        }
        std::array<int, 3> s = t;
        std::sort(s.begin(), s.end());
        keys.emplace_back(s, static_cast<int>(faces.size()));
        faces.push_back(t);
        face_src.push_back(f);
    }
    std::sort(keys.begin(), keys.end());
    std::vector<char> keep(faces.size(), 1);
    for (std::size_t i = 1; i < keys.size(); ++i)
        if (keys[i].first == keys[i - 1].first) {
            keep[static_cast<std::size_t>(keys[i].second)] = 0; // keys sorted by index within equal triples
            ++r.duplicate_faces;
        }

    // Compact vertices: only those used by kept faces, in input order.
    std::vector<int> new_index(static_cast<std::size_t>(nv_in), -1);
    for (std::size_t f = 0; f < faces.size(); ++f)
        if (keep[f])
            for (int k = 0; k < 3; ++k) new_index[static_cast<std::size_t>(faces[f][static_cast<std::size_t>(k)])] = 0;
    int nv = 0;
    for (int v = 0; v < nv_in; ++v)
        if (new_index[static_cast<std::size_t>(v)] == 0) {
            new_index[static_cast<std::size_t>(v)] = nv++;
            out.to_input.push_back(v);
        }
    out.V.resize(nv, 3);
    for (int i = 0; i < nv; ++i) out.V.row(i) = mesh.V.row(out.to_input[static_cast<std::size_t>(i)]);
    out.from_input.resize(static_cast<std::size_t>(nv_in));
    for (int v = 0; v < nv_in; ++v) {
        out.from_input[static_cast<std::size_t>(v)] =
            new_index[static_cast<std::size_t>(rep[static_cast<std::size_t>(v)])];
        if (out.from_input[static_cast<std::size_t>(v)] < 0) ++r.unreferenced_vertices;
    }

    int nf = 0;
    for (std::size_t f = 0; f < faces.size(); ++f) nf += keep[f];
    out.F.resize(nf, 3);
    out.face_to_input.reserve(static_cast<std::size_t>(nf));
    int fi = 0;
    for (std::size_t f = 0; f < faces.size(); ++f) {
        if (!keep[f]) continue;
        for (int k = 0; k < 3; ++k)
            out.F(fi, k) = new_index[static_cast<std::size_t>(faces[f][static_cast<std::size_t>(k)])];
        out.face_to_input.push_back(face_src[f]);
        ++fi;
    }
    r.vertices = static_cast<std::size_t>(nv);
    r.faces = static_cast<std::size_t>(nf);
    report_progress(progress, "repair", 0.5);

    // Edge incidence: boundary (1 face) and non-manifold (3+ faces) edges.
    std::vector<std::uint64_t> edges;
    edges.reserve(static_cast<std::size_t>(nf) * 3);
    for (int f = 0; f < nf; ++f)
        for (int k = 0; k < 3; ++k) {
            const auto a = static_cast<std::uint64_t>(out.F(f, k)),
                       b = static_cast<std::uint64_t>(out.F(f, (k + 1) % 3));
            edges.push_back(std::min(a, b) << 32 | std::max(a, b));
        }
    std::sort(edges.begin(), edges.end());
    for (std::size_t i = 0; i < edges.size();) {
        std::size_t j = i;
        while (j < edges.size() && edges[j] == edges[i]) ++j;
        if (j - i == 1)
            ++r.boundary_edges;
        else if (j - i > 2)
            ++r.nonmanifold_edges;
        i = j;
    }
    r.closed = r.boundary_edges == 0 && r.nonmanifold_edges == 0 && nf > 0;

    // Components: faces sharing a vertex belong together; ordered by area, largest first.
    UnionFind uf(nv);
    for (int f = 0; f < nf; ++f) {
        uf.unite(out.F(f, 0), out.F(f, 1));
        uf.unite(out.F(f, 1), out.F(f, 2));
    }
    std::unordered_map<int, int> root_to_comp;
    std::vector<double> comp_area;
    std::vector<std::size_t> comp_faces;
    std::vector<int> comp_first;
    Eigen::VectorXi raw(nf);
    double volume6 = 0;
    for (int f = 0; f < nf; ++f) {
        const int root = uf.find(out.F(f, 0));
        auto it = root_to_comp.find(root);
        int c;
        if (it == root_to_comp.end()) {
            c = static_cast<int>(comp_area.size());
            root_to_comp.emplace(root, c);
            comp_area.push_back(0);
            comp_faces.push_back(0);
            comp_first.push_back(f);
        } else {
            c = it->second;
        }
        raw[f] = c;
        const Vec3 a = out.V.row(out.F(f, 0)), b = out.V.row(out.F(f, 1)), cc = out.V.row(out.F(f, 2));
        const double area = 0.5 * (b - a).cross(cc - a).norm();
        comp_area[static_cast<std::size_t>(c)] += area;
        comp_faces[static_cast<std::size_t>(c)] += 1;
        r.area += area;
        volume6 += a.dot(b.cross(cc));
    }
    std::vector<int> order(comp_area.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int a, int b) {
        if (comp_area[static_cast<std::size_t>(a)] != comp_area[static_cast<std::size_t>(b)])
            return comp_area[static_cast<std::size_t>(a)] > comp_area[static_cast<std::size_t>(b)];
        return comp_first[static_cast<std::size_t>(a)] < comp_first[static_cast<std::size_t>(b)];
    });
    std::vector<int> rank(order.size());
    for (std::size_t i = 0; i < order.size(); ++i) rank[static_cast<std::size_t>(order[i])] = static_cast<int>(i);
    out.component.resize(nf);
    for (int f = 0; f < nf; ++f) out.component[f] = rank[static_cast<std::size_t>(raw[f])];
    r.components = comp_area.size();
    for (int c : order) r.component_faces.push_back(comp_faces[static_cast<std::size_t>(c)]);
    r.volume = std::abs(volume6) / 6.0;
    if (nv > 0) {
        r.bbox_min = out.V.colwise().minCoeff().transpose();
        r.bbox_max = out.V.colwise().maxCoeff().transpose();
    }
    report_progress(progress, "repair", 1.0);
    return out;
}

} // namespace autorig
