#pragma once
// Stage 1c/1d output: packed medial spheres and the graph of overlapping ones.
#include "autorig/core/progress.h"
#include "autorig/core/types.h"
#include "autorig/field/medial.h"
#include <vector>

namespace autorig {

/// Spheres inside the mesh, in the unit box, and which of them overlap with the
/// connecting segment inside. This is what the discrete embedding searches.
struct SphereGraph {
    Points centers;                          ///< C  #S by 3 sphere centres (unit box), decreasing radius
    Eigen::VectorXd radii;                   ///< R  #S distance of each centre to the surface
    std::vector<std::vector<int>> adjacency; ///< #S sorted neighbour lists
    Eigen::MatrixXd path;                    ///< D  #S by #S shortest-path lengths along edges; +inf if disconnected
    std::vector<int> component;              ///< #S connected component of each sphere, 0 = the largest
    std::size_t bridges = 0; ///< edges joining pieces across small gaps (SphereGraphOptions::bridge_gap)
    std::size_t links = 0;   ///< edges joining detached large pieces to the body (SphereGraphOptions::detached_volume)
};

class TriangleBVH;
class DistanceField;

struct SphereGraphOptions {
    /// Also connect non-overlapping spheres as in Pinocchio: when no other centre lies in
    /// the sphere with their segment as diameter (Gabriel condition) and every point of
    /// the segment is deeper inside than `gabriel_depth` times the smaller radius.
    /// Keeps thin, sparsely sampled parts (wrists, ankles) connected.
    bool gabriel_edges = true;
    double gabriel_depth = 0.5;
    /// Pieces that nearly touch are one body (a robot's plates, a head modelled apart
    /// from its neck): spheres of different graph components are joined by a bridge
    /// edge when their segment runs outside the mesh (by the field's sign) for at most
    /// this length (unit box). 0 turns bridging off.
    double bridge_gap = 0.025;
    /// Bridges are only sought between spheres whose surfaces are at most this far apart.
    double bridge_reach = 0.08;
    /// Sphere pairs tested per pair of components (those with the smallest surface gap),
    /// so bridges follow the seam where two pieces meet without testing every pair.
    int bridge_candidates = 16;
    /// A piece still apart after bridging whose volume (sum of r^3) is at least this share
    /// of the main body's, and whose spheres come within bridge_reach of the body's, is
    /// linked to it by one edge (a limb whose plates came apart, floating hands); smaller
    /// pieces (eyes, buttons) stay apart. 0 turns linking off.
    double detached_volume = 0.01;
    int threads = 0; ///< 0 = all cores; the result does not depend on it
};

/// Stage 1d: edges between overlapping spheres (|ci - cj| < ri + rj) whose connecting
/// segment crosses no triangle of `bvh`, plus the Gabriel edges above. Then bridges
/// between components (see bridge_gap) and links of detached large pieces (see
/// detached_volume); all-pairs shortest paths along the edges
/// (Euclidean edge lengths, Dijkstra from every sphere); components ranked by volume
/// (sum of r^3), so component 0 is the main body.
/// Precondition: spheres in the unit box of the mesh of `bvh` and `field`, e.g. from pack_spheres.
SphereGraph build_sphere_graph(const MedialSamples& spheres, const DistanceField& field, const TriangleBVH& bvh,
                               const SphereGraphOptions& options = {}, const Progress* progress = nullptr);

} // namespace autorig
