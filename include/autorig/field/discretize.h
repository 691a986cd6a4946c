#pragma once
// Stage 1 as one call: distance field, medial samples, sphere packing and graph,
// with the shared acceleration structures built once and every phase timed.
#include "autorig/core/progress.h"
#include "autorig/field/distance_field.h"
#include "autorig/field/medial.h"
#include "autorig/field/sphere_graph.h"
#include "autorig/field/sphere_packing.h"

#include <string>

namespace autorig {

struct DiscretizeOptions {
    DistanceFieldOptions field;
    MedialOptions medial;
    SpherePackingOptions packing;
    SphereGraphOptions graph;
    /// Multi-piece meshes: faces lying inside another piece (eyes in a head, a robot's
    /// overlapping plates) do not bound the body; they are left out of the distances
    /// (not of inside/outside), so spheres and edges can cross them.
    bool drop_interior_faces = true;
    /// Thread count for every phase (overrides the phases' own); 0 = all cores.
    int threads = 0;
    /// Names the mesh in messages (usually its file path).
    std::string source;
};

struct DiscretizeReport {
    std::size_t mesh_pieces = 0;    ///< edge-connected pieces of the input
    std::size_t interior_faces = 0; ///< faces inside another piece, left out of the distances
    std::size_t cells = 0;          ///< octree cells
    std::size_t finest_cells = 0;   ///< leaves at the finest level
    std::size_t evaluations = 0;    ///< exact distance evaluations
    std::size_t medial_samples = 0;
    std::size_t spheres = 0;
    std::size_t edges = 0;
    std::size_t bridges = 0;      ///< of those, edges joining nearly touching pieces
    std::size_t links = 0;        ///< of those, edges linking detached large pieces to the body
    std::size_t components = 0;   ///< graph components
    std::size_t main_spheres = 0; ///< spheres in component 0 (the main body)
    /// Spheres of each other component (small pieces: eyes, buttons, thin parts), largest first.
    std::vector<std::size_t> small_piece_spheres;
};

struct Discretization {
    DistanceField field;
    MedialSamples samples; ///< before packing
    SphereGraph graph;     ///< packed spheres and their graph
    DiscretizeReport report;
};

/// V  #V by 3 positions in the unit box (Frame::to_unit of the repaired mesh), F  #F by 3.
/// Phases are added to `times` as "winding_number", "interior_faces" (multi-piece meshes
/// only), "bvh", "distance_field", "medial",
/// "sphere_packing", "graph". Small pieces are reported through `progress` (a warning),
/// not fatal. Throws InputError when F is empty, RigError when no sphere fits inside the
/// mesh (nothing encloses a volume).
Discretization discretize(const Points& V, const Triangles& F, const DiscretizeOptions& options = {},
                          const Progress* progress = nullptr, StageTimes* times = nullptr);

} // namespace autorig
