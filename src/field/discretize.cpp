#include "autorig/field/discretize.h"

#include "autorig/core/bvh.h"
#include "autorig/core/errors.h"
#include "autorig/core/parallel.h"
#include "autorig/core/winding_number.h"

#include <algorithm>
#include <string>
#include <vector>

namespace autorig {

namespace {

/// Edge-connected piece of every face, by union-find over the faces' vertices.
std::vector<int> face_pieces(int vertices, const Triangles& F, std::size_t* count) {
    std::vector<int> parent(vertices);
    for (int i = 0; i < vertices; ++i) parent[i] = i;
    auto find = [&](int x) {
        while (parent[x] != x) x = parent[x] = parent[parent[x]];
        return x;
    };
    for (int f = 0; f < F.rows(); ++f)
        for (int k = 1; k < 3; ++k) {
            const int a = find(F(f, 0)), b = find(F(f, k));
            if (a != b) parent[std::max(a, b)] = std::min(a, b);
        }
    std::vector<int> label(vertices, -1);
    std::vector<int> piece(F.rows());
    int n = 0;
    for (int f = 0; f < F.rows(); ++f) {
        const int root = find(F(f, 0));
        if (label[root] < 0) label[root] = n++;
        piece[f] = label[root];
    }
    *count = static_cast<std::size_t>(n);
    return piece;
}

} // namespace

Discretization discretize(const Points& V, const Triangles& F, const DiscretizeOptions& options,
                          const Progress* progress, StageTimes* times) {
    const std::string name = options.source.empty() ? std::string("mesh") : options.source;
    if (F.rows() == 0) throw InputError(name + ": no triangles to discretize");
    Discretization d;
    WindingNumber winding;
    {
        ScopedTimer t(times, "winding_number");
        winding = WindingNumber(V, F);
    }
    const std::vector<int> piece = face_pieces(static_cast<int>(V.rows()), F, &d.report.mesh_pieces);
    Triangles boundary_faces;
    const Triangles* distance_faces = &F;
    if (options.drop_interior_faces && d.report.mesh_pieces > 1) {
        ScopedTimer t(times, "interior_faces");
        // Only pieces whose box overlaps another piece's box can have faces inside another.
        std::vector<Eigen::AlignedBox3d> box(d.report.mesh_pieces);
        for (int f = 0; f < F.rows(); ++f)
            for (int k = 0; k < 3; ++k) box[piece[f]].extend(Vec3(V.row(F(f, k)).transpose()));
        std::vector<char> overlapping(box.size(), 0);
        for (std::size_t a = 0; a < box.size(); ++a)
            for (std::size_t b = a + 1; b < box.size(); ++b)
                if (box[a].intersects(box[b])) overlapping[a] = overlapping[b] = 1;
        // A face is interior when the union is still inside just in front of it. A coarse
        // far field suffices for a threshold this far from both 0 and 1.
        const WindingNumber coarse(V, F, 1.25);
        const double eps = 1e-4;
        std::vector<char> keep(F.rows(), 1);
        // Seconds on a large mesh of many pieces: polls the cancel flag as it goes.
        parallel_for(static_cast<std::size_t>(F.rows()), options.threads, [&](std::size_t f) {
            if ((f & 1023) == 0) check_cancel(progress);
            if (!overlapping[piece[f]]) return;
            const Vec3 a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
            const Vec3 n = (b - a).cross(c - a);
            if (!(n.norm() > 0.0)) return;
            keep[f] = coarse((a + b + c) / 3.0 + eps * n.normalized()) < 0.6;
        });
        std::vector<int> kept;
        for (int f = 0; f < F.rows(); ++f)
            if (keep[f]) kept.push_back(f);
        // Keep everything if the test would leave nothing (e.g. every piece inside out).
        if (!kept.empty() && kept.size() < static_cast<std::size_t>(F.rows())) {
            boundary_faces.resize(static_cast<Eigen::Index>(kept.size()), 3);
            for (std::size_t k = 0; k < kept.size(); ++k)
                boundary_faces.row(static_cast<Eigen::Index>(k)) = F.row(kept[k]);
            distance_faces = &boundary_faces;
            d.report.interior_faces = static_cast<std::size_t>(F.rows()) - kept.size();
        }
    }
    TriangleBVH bvh;
    {
        ScopedTimer t(times, "bvh");
        bvh = TriangleBVH(V, *distance_faces);
    }
    {
        ScopedTimer t(times, "distance_field");
        DistanceFieldOptions o = options.field;
        o.threads = options.threads;
        d.field = build_distance_field(bvh, winding, o, progress);
    }
    {
        ScopedTimer t(times, "medial");
        MedialOptions o = options.medial;
        o.threads = options.threads;
        d.samples = medial_samples(d.field, bvh, o, progress);
    }
    MedialSamples packed;
    {
        ScopedTimer t(times, "sphere_packing");
        packed = pack_spheres(d.samples, options.packing);
    }
    if (packed.points.rows() == 0)
        throw RigError(name + ": no medial sphere fits inside the mesh (it encloses no volume at this resolution)");
    {
        ScopedTimer t(times, "graph");
        SphereGraphOptions o = options.graph;
        o.threads = options.threads;
        d.graph = build_sphere_graph(packed, d.field, bvh, o, progress);
    }

    DiscretizeReport& r = d.report;
    r.cells = d.field.cells().size();
    r.finest_cells = d.field.finest_leaves().size();
    r.evaluations = d.field.evaluations_;
    r.medial_samples = static_cast<std::size_t>(d.samples.points.rows());
    r.spheres = static_cast<std::size_t>(d.graph.centers.rows());
    for (const auto& list : d.graph.adjacency) r.edges += list.size();
    r.edges /= 2;
    r.bridges = d.graph.bridges;
    r.links = d.graph.links;
    std::vector<std::size_t> per_component;
    for (int c : d.graph.component) {
        if (c >= static_cast<int>(per_component.size())) per_component.resize(c + 1, 0);
        ++per_component[c];
    }
    r.components = per_component.size();
    r.main_spheres = per_component.empty() ? 0 : per_component[0];
    for (std::size_t c = 1; c < per_component.size(); ++c) r.small_piece_spheres.push_back(per_component[c]);
    if (r.components > 1) {
        std::size_t small = 0;
        for (auto s : r.small_piece_spheres) small += s;
        log_warning(progress, name + ": " + std::to_string(r.components - 1) +
                                  " small piece(s) do not touch the body, and the skeleton is placed in the body "
                                  "alone: if a piece is a limb or the head, join it to the body (" +
                                  std::to_string(small) + " of " + std::to_string(r.spheres) +
                                  " medial spheres are in the pieces)");
    }
    return d;
}

} // namespace autorig
