#pragma once
// Stage 4: skin weights by heat diffusion (Baran & Popović 2007, "bone heat").
//
// For every vertex i, d_i is the distance to the nearest bone segment that the vertex
// can see (the segment from the vertex to its closest point on the bone crosses no
// triangle); a vertex that sees no bone takes the nearest bone regardless. With the
// heat H_i = c / d_i^2 and p_i^j the share of joint j among those nearest bones, each
// joint's weight column solves
//     (-Δ + H) w^j = H p^j,
// Δ the cotangent Laplacian with barycentric vertex areas A. Multiplying through by A
// gives the symmetric positive-definite system (L + A H) w^j = A H p^j, L the cotangent
// stiffness matrix; one sparse Cholesky factorization serves every joint and the
// per-joint solves run in parallel. A H and L are both scale-free, so the weights do
// not depend on the mesh's units; every vertex has H > 0, so no piece of the mesh is
// left without weights. See docs/heat-weights.md.
#include "autorig/core/progress.h"
#include "autorig/core/types.h"
#include <vector>

namespace autorig {

struct RepairedMesh;

struct HeatWeightsOptions {
    /// c in H = c / d^2: larger values follow the nearest bone more closely, smaller
    /// ones blend more. Must be > 0.
    double heat_constant = 1.0;
    /// K: influences kept per vertex, 1..8 (glTF JOINTS_0 holds 4, JOINTS_1 4 more).
    int max_influences = 4;
    /// Weights below this are dropped before renormalization (the largest one is always kept).
    double prune_threshold = 0.01;
    int threads = 0; ///< 0 = all cores; the result does not depend on it
};

/// One bone of a skeleton: the segment a -> b whose heat goes to `joint`'s column.
struct Bone {
    int joint = -1; ///< the column (parent joint of the pair; never a tip)
    Vec3 a{0, 0, 0}, b{0, 0, 0};
};

/// Bones of a skeleton: one per (parent -> child) pair, owned by the parent. A joint
/// that has no child and is not a tip (a chain end the skeleton did not mark) gets a
/// short bone continuing its parent's direction by half the parent bone's length, so
/// that it owns the skin beyond it. A skeleton of one joint gets a point bone.
/// Joints whose column is never used (tips) own no bone.
std::vector<Bone> skeleton_bones(const Skeleton& skeleton);

/// Skin weights by heat diffusion.
/// V  #V by 3 surface positions, F  #F by 3 triangles (the repaired mesh: welded, but
///    possibly open, multi-piece and non-manifold; degenerate triangles are tolerated and
///    unreferenced vertices get the weights of their nearest bone).
/// skeleton  joints in the same space and units as V (SkeletonSpace::Mesh), parents first.
/// Returns W  #V by #skeleton.joints: rows non-negative and summing to 1, at most
/// options.max_influences non-zeros per row, empty columns for tip joints.
/// Throws InputError for invalid options or an empty skeleton, RigError when no joint
/// can own weights (every joint a tip); Cancelled through progress->cancel.
Weights heat_weights(const Points& V, const Triangles& F, const Skeleton& skeleton,
                     const HeatWeightsOptions& options = {}, const Progress* progress = nullptr);

/// Weights of the repaired mesh's vertices carried to the user's vertex order: each input
/// vertex takes the row of the vertex it was welded into; an input vertex that repair
/// dropped (used by no kept face) takes its nearest bone's joint with weight 1, and one of
/// a piece set aside as ground (mesh.grounded) the root joint, 0, with weight 1.
/// W  #mesh.V by #joints (from heat_weights on mesh.V, mesh.F);
/// V_input  #Vin by 3 the user's positions (same space as the skeleton).
/// Returns #Vin by #joints.
Weights weights_to_input(const Weights& W, const RepairedMesh& mesh, const Points& V_input, const Skeleton& skeleton);

/// Keeps the at most k largest weights of each row (ties: lower joint index first), drops
/// those below `prune_threshold` (never the row's largest), clamps negatives to zero and
/// renormalizes rows to sum 1. Keeping the largest weights minimises the L1 change of
/// the row (twice the dropped mass), which bounds the change of every skinned position.
/// A row that is all zero stays zero. W  #V by #joints.
Weights limit_influences(const Weights& W, int k, double prune_threshold = 0.0);

} // namespace autorig
