#include "autorig/discretize.h"

#include "autorig/bvh.h"
#include "autorig/errors.h"
#include "autorig/winding_number.h"

#include <string>

namespace autorig {

Discretization discretize(const Points& V, const Triangles& F, const DiscretizeOptions& options,
                          const Progress* progress, StageTimes* times) {
    const std::string name = options.source.empty() ? std::string("mesh") : options.source;
    if (F.rows() == 0) throw InputError(name + ": no triangles to discretize");
    Discretization d;
    TriangleBVH bvh;
    {
        ScopedTimer t(times, "bvh");
        bvh = TriangleBVH(V, F);
    }
    WindingNumber winding;
    {
        ScopedTimer t(times, "winding_number");
        winding = WindingNumber(V, F);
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
        log_warning(progress, name + ": " + std::to_string(r.components - 1) + " small piece(s) (" +
                                  std::to_string(small) + " of " + std::to_string(r.spheres) +
                                  " spheres) are not connected to the main body; the skeleton uses the main body");
    }
    return d;
}

} // namespace autorig
