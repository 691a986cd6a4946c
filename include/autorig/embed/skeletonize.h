#pragma once
// Automatic skeletons (docs/skeletonize.md): a curve skeleton contracted from the
// medial spheres and their graph, simplified by a radius-aware Douglas-Peucker as in
// RigMesh (Borosan et al. 2012), for shapes no template fits. Also re-rigging after an
// edit: joints whose surroundings did not change keep their old positions and names.
#include "autorig/core/progress.h"
#include "autorig/core/rig.h"
#include "autorig/core/types.h"
#include "autorig/field/discretize.h"
#include "autorig/prep/normalize.h"
#include "autorig/prep/repair.h"

#include <string>
#include <vector>

namespace autorig {

struct SkeletonizeOptions {
    /// Douglas-Peucker: a curve point is kept as a joint when its sphere deviates from the
    /// cone between the branch's two kept ends (centre offset + radius difference) by more
    /// than `tolerance` times its own radius.
    double tolerance = 0.6;
    /// Bones shorter than this (unit box: fraction of the largest bounding-box side) are
    /// merged: the inner joint goes, or two junctions become one. Tips always stay.
    double min_bone = 0.03;
    /// At most this many joints (tips included); 0 = no limit. Over it, the least
    /// significant inner joints go first, then the shortest end branches.
    int max_joints = 0;
    /// An end branch is a spur (left out) when its reach beyond the junction (path length
    /// to its farthest sphere plus that sphere's radius) is under `spur` times the
    /// junction's local radius.
    double spur = 2.0;
    /// Curve points: spheres of a branch grouped in bands of geodesic distance from the
    /// root `band` times the band's largest radius wide; a point is the r^3-weighted centroid.
    double band = 0.5;
    /// Passes of (1/4, 1/2, 1/4) smoothing of each branch's curve (ends fixed) before the
    /// simplification; 0 = none.
    int smoothing = 1;
    /// Tip joints go this fraction of the way from the branch's last curve point to the surface.
    double tip_reach = 0.95;
};

struct SkeletonizeReport {
    std::size_t spheres = 0;   ///< spheres of the main component used
    std::size_t spurs = 0;     ///< end branches left out as spurs
    std::size_t junctions = 0; ///< joints with two or more children (the root included)
    std::size_t tips = 0;
    std::size_t merged = 0;  ///< joints removed by min_bone
    std::size_t dropped = 0; ///< joints removed by max_joints
    int root_sphere = -1;    ///< sphere the geodesic distances are measured from
};

/// Curve skeleton of the main graph component (component 0) of `disc`, in the unit box
/// (disc's frame: +Y up, facing +Z). Joints are parents first: `root` at index 0, then
/// per branch `branchK_1`, `branchK_2`, ... from its start to its end (a junction or a
/// tip). Tips (`tip` true) sit near the surface past each branch's last curve point.
/// Symmetry and feet are inferred (infer_symmetry about x = 0.5, infer_feet); joints in
/// the thickest parts are `fat`. Space is SkeletonSpace::Mesh (of the unit box).
/// Deterministic: the same discretization gives the same skeleton.
/// Throws RigError when the main component cannot give two joints, InputError for
/// options out of range.
Skeleton skeletonize(const Discretization& disc, const SkeletonizeOptions& options = {},
                     const Progress* progress = nullptr, SkeletonizeReport* report = nullptr);

/// The same skeleton with unit-box positions mapped to the input's units and frame.
Skeleton skeleton_to_input(const Skeleton& unit, const Frame& frame);

/// discretize + skeletonize for a repaired mesh in `frame`; the skeleton in the input's
/// units and frame (space Mesh, name "auto"). Phases are added to `times` (the
/// discretization's and "skeletonize").
Skeleton skeletonize_mesh(const RepairedMesh& mesh, const Frame& frame, const SkeletonizeOptions& options = {},
                          int threads = 0, const Progress* progress = nullptr, StageTimes* times = nullptr,
                          const std::string& source = "", SkeletonizeReport* report = nullptr);

struct ReuseOptions {
    /// A surface point has not changed when it lies within this distance (fraction of the
    /// larger bounding-box diagonal) of the other mesh's surface.
    double surface_tolerance = 1e-4;
    /// The surroundings of a joint: the ball of `region` times its local radius (distance
    /// to the old surface; for a tip, its parent's).
    double region = 2.0;
    /// A new joint takes an unchanged old joint's place within `match` times that local radius.
    double match = 1.0;
};

struct ReuseReport {
    std::size_t kept = 0;          ///< joints with their old position and name
    std::size_t recomputed = 0;    ///< joints placed afresh
    std::size_t unchanged_old = 0; ///< old joints whose surroundings did not change
    std::vector<std::string> kept_names, new_names;
};

/// Re-rigging after an edit. `fresh` is the automatic skeleton of the edited mesh
/// (V  #V by 3, F  #F by 3; all in the input's units and frame, as the old rig's mesh
/// and skeleton). An old joint is unchanged when every old and new surface vertex in its
/// surroundings lies on the other mesh's surface; it is kept (position, name, parent,
/// flags) when it and all its ancestors are unchanged. What changed comes from `fresh`:
/// fresh joints are paired with nearby kept joints (closest first, one to one, tips with
/// tips); each fresh branch hanging from a paired joint is grafted, from its first joint
/// in changed surroundings, onto the nearest of that joint's old counterpart and the kept
/// joints that lost children. A grafted joint standing for a lost old joint (closest first,
/// one to one, tips with tips, no farther from it than it was from its nearest kept
/// ancestor) takes the old name; other grafted joints keep their fresh names unless an old
/// joint had the name (then `_2`, `_3`, ...). Kept joints left without children become tips. When the old root changed,
/// the result is `fresh`. An unchanged mesh gives back the old skeleton exactly. Throws
/// InputError when the old rig has no mesh or an invalid skeleton.
Skeleton reuse_skeleton(const Rig& old_rig, const Points& V, const Triangles& F, const Skeleton& fresh,
                        const ReuseOptions& options = {}, ReuseReport* report = nullptr);

} // namespace autorig
