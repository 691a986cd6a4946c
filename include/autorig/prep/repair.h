#pragma once
// Mesh repair: the cleaned surface the pipeline works on, with maps back to the
// user's vertices. Never rejects a mesh for being open, multi-piece or non-manifold.
#include "autorig/core/progress.h"
#include "autorig/core/types.h"

namespace autorig {

struct RepairOptions {
    /// Vertices closer than this fraction of the bounding-box diagonal are welded.
    double weld_tolerance = 1e-6;
};

struct RepairReport {
    std::size_t input_vertices = 0;
    std::size_t input_faces = 0;
    std::size_t welded_vertices = 0;       ///< input vertices merged into another
    std::size_t degenerate_faces = 0;      ///< faces dropped: repeated vertex or zero area
    std::size_t duplicate_faces = 0;       ///< faces dropped: same three vertices as another
    std::size_t unreferenced_vertices = 0; ///< input vertices no kept face uses
    std::size_t vertices = 0;              ///< after repair
    std::size_t faces = 0;                 ///< after repair
    std::size_t components = 0;            ///< edge-connected pieces
    std::size_t boundary_edges = 0;        ///< edges with one face
    std::size_t nonmanifold_edges = 0;     ///< edges with three or more faces
    bool closed = false;                   ///< no boundary and no non-manifold edge
    double area = 0.0;
    double volume = 0.0; ///< |signed volume|, meaningful when nearly closed
    Vec3 bbox_min{0, 0, 0}, bbox_max{0, 0, 0};
    std::vector<std::size_t> component_faces; ///< faces per component, largest first
};

struct RepairedMesh {
    Points V;                       ///< V  #V by 3 welded positions (input frame and units)
    Triangles F;                    ///< F  #F by 3 kept faces
    std::vector<int> to_input;      ///< #V   the lowest input vertex welded into each vertex
    std::vector<int> from_input;    ///< #Vin repaired vertex of each input vertex, -1 if dropped
    std::vector<int> face_to_input; ///< #F   input face of each kept face
    Eigen::VectorXi component;      ///< #F   component of each face; 0 is the largest (by area)
    /// #Vin, or empty: 1 for input vertices of a piece set aside as ground (ground.h),
    /// which the skinning binds rigidly to the root joint.
    std::vector<char> grounded;
    RepairReport report;
};

/// Welds, drops degenerate/duplicate faces and unreferenced vertices, and measures topology.
/// Precondition: mesh.F indices are in range and mesh.V is finite (load_mesh guarantees it).
RepairedMesh repair(const Mesh& mesh, const RepairOptions& options = {}, const Progress* progress = nullptr);

} // namespace autorig
