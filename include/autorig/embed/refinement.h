#pragma once
// Stage 3: continuous refinement of the embedded joints by gradient descent on
// Pinocchio's four-term penalty.
#include "autorig/core/progress.h"
#include "autorig/core/types.h"
#include "autorig/embed/embedding.h"
#include "autorig/field/discretize.h"

namespace autorig {

struct RefinementOptions {
    int iterations = 10; ///< outer rounds (one global step, then one per bone)
    /// Bones near the surface, off the medial surface. Tuned by leave-one-out over the
    /// quality suite's characters (docs/learning.md); a stronger pull drags joints to side sheets.
    double surface_weight = 3000.0;
    double length_weight = 0.25;  ///< bones shorter than the template's
    double angle_weight = 2.0;    ///< bones turned away from the template's direction
    double symmetry_weight = 1.0; ///< mirror bones of different lengths
    /// Mirror-image joints (left/right) also pulled towards mirrored positions across
    /// the plane x = hips.x, with this weight per squared unit-box distance.
    double mirror_weight = 50.0;
    /// Bone samples deeper than this inside the mesh (unit box) are not pulled to the
    /// medial surface.
    double surface_depth = 0.05;
};

/// The four terms of one configuration (unweighted sums over bones), for reports.
struct RefinementTerms {
    double surface = 0, length = 0, angle = 0, symmetry = 0;
};

/// Refines joint positions (#J by 3, unit box) inside the mesh of `discretization`.
/// `templ`: #J by 3 template positions scaled to the character (Embedding::template_positions);
/// `fixed`: #J joints that must not move (pins), or empty. Joints that end up outside the
/// mesh are pushed back in along the distance gradient. Deterministic.
Points refine_joints(const Discretization& discretization, const Skeleton& skeleton, const Points& joints,
                     const Points& templ, const std::vector<bool>& fixed, const RefinementOptions& options = {},
                     const Progress* progress = nullptr);

/// refine_joints on an embedding's joints.
Points refine_embedding(const Discretization& discretization, const Skeleton& skeleton, const Embedding& embedding,
                        const RefinementOptions& options = {}, const Progress* progress = nullptr);

/// The penalty of a configuration (same terms as refine_joints).
RefinementTerms refinement_terms(const Discretization& discretization, const Skeleton& skeleton, const Points& joints,
                                 const Points& templ, const RefinementOptions& options = {});

} // namespace autorig
