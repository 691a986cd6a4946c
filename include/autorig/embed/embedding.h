#pragma once
// Stage 2: discrete embedding of a skeleton template into the sphere graph (A* over
// partial embeddings of the reduced skeleton, as in Pinocchio), then the removed
// joints put back along the graph paths.
#include "autorig/core/progress.h"
#include "autorig/core/types.h"
#include "autorig/field/discretize.h"

#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace autorig {

/// The nine terms of the discrete penalty, in this order (Pinocchio's).
enum PenaltyTerm {
    kShortBones = 0,          ///< graph path much shorter than the template chain
    kWrongDirection,          ///< reduced bone (and siblings) pointing away from the template's
    kLengthAsymmetry,         ///< a bone and its mirror with different lengths
    kVertexSharing,           ///< bone chains running through the same spheres
    kFeet,                    ///< feet above the bottom of the character
    kZeroLength,              ///< reduced bone on a single sphere
    kWrongDirectionUnreduced, ///< bones of the full skeleton pointing the wrong way
    kExtremity,               ///< chain ends that are not at an extremity of the graph
    kShortDistance,           ///< joints close in the graph but far apart along the skeleton
    kPenaltyTermCount
};
using PenaltyVector = std::array<double, kPenaltyTermCount>;

/// Names of the terms ("short_bones", "wrong_direction", ...), for reports and files.
const std::array<const char*, kPenaltyTermCount>& penalty_term_names();

/// A joint the user placed: the embedding keeps it there (position in the unit box).
struct JointPin {
    std::string joint;
    Vec3 position{0, 0, 0};
};

struct EmbeddingOptions {
    /// Weights of the nine terms (Pinocchio's relative weights, in PenaltyTerm order);
    /// finite and >= 0 (InputError otherwise).
    PenaltyVector weights{0.27, 0.23, 0.07, 0.46, 0.14, 0.12, 0.72, 0.05, 0.33};
    /// Partial embeddings whose weighted penalty (plus lower bound) exceeds this are
    /// pruned, and so is any candidate one term of which alone exceeds it. Scales with
    /// the weights (Pinocchio's 1 with weights ten times smaller).
    double max_penalty = 10.0;
    /// The template is scaled so that its height is this fraction of the character's
    /// (Pinocchio's templates fill about 3/4 of the character's box).
    double template_scale = 0.75;
    /// Fat joints (hips, chest) are only placed in this many largest spheres.
    int fat_candidates = 50;
    /// Search budget: after this many expansions the search starts again with its lower
    /// bound weighted by 2, then 4 (the same budget each; a warning is logged), and after
    /// that the best partial embedding is completed greedily.
    std::size_t max_expansions = 20000;
    /// Joints fixed by the user.
    std::vector<JointPin> pins;
    /// Spheres a pinned joint may take in the search: the this many centres nearest to
    /// the pin, nearest first (the joint itself is placed at the pin afterwards). 1 is
    /// the sharpest; more let the search go round a nearest sphere that every path
    /// leaves through a thin sphere another bone's path takes.
    int pin_candidates = 1;
    int threads = 0; ///< 0 = all cores; the result does not depend on it
};

/// One bone per chain: the joints that are not in the middle of a chain (root, chain
/// ends, branch points), plus pinned joints.
struct ReducedSkeleton {
    std::vector<int> joint;              ///< #R full-skeleton index of each reduced joint (0 = root)
    std::vector<int> parent;             ///< #R reduced parent, -1 for the root; parents first
    std::vector<int> symmetric;          ///< #R reduced mirror joint or -1
    std::vector<std::vector<int>> chain; ///< #R full joints from the parent (excluded) down to this one
    std::vector<int> reduced_of;         ///< #J reduced index of each full joint, or -1
    std::vector<bool> leaf;              ///< #R no reduced children
};

/// keep: extra full-joint indices to keep (pins). Precondition: validate_skeleton passes.
ReducedSkeleton reduce_skeleton(const Skeleton& skeleton, const std::vector<int>& keep = {});

struct Embedding {
    Points joints;             ///< #J by 3 joint positions in the unit box (skeleton order)
    Points template_positions; ///< #J by 3 template scaled to the character (unit-box lengths)
    std::vector<bool> pinned;  ///< #J joint fixed by a pin
    ReducedSkeleton reduced;
    std::vector<int> spheres;   ///< #R graph sphere of each reduced joint
    PenaltyVector terms{};      ///< unweighted penalty terms of the solution
    double penalty = 0.0;       ///< weighted sum
    std::size_t expansions = 0; ///< A* nodes expanded (every search together)
    /// 1: optimal; w > 1: the optimal search ran out of budget and the weighted search
    /// found this one, within w times the optimal penalty; 0: the weighted searches ran
    /// out too and the best partial embedding was completed greedily.
    double bound_weight = 1.0;
    bool optimal() const { return bound_weight == 1.0; } ///< the optimal search finished within budget
};

/// The embedding problem of one skeleton in one sphere graph; holds what is reused
/// across candidates (reduced skeleton, scaled template, candidate spheres, cached
/// pair penalties). For the learner: penalty_vector of any candidate embedding.
class EmbeddingProblem {
public:
    /// graph: the sphere graph (unit box); bounds: the mesh's bounding box in the unit
    /// box (for the template scale and the ground); skeleton in template space.
    /// Throws InputError for an unknown pinned joint, RigError when the graph's main
    /// component is empty.
    EmbeddingProblem(const SphereGraph& graph, const Skeleton& skeleton, const Eigen::AlignedBox3d& bounds,
                     const EmbeddingOptions& options = {});
    ~EmbeddingProblem();
    EmbeddingProblem(const EmbeddingProblem&) = delete;
    EmbeddingProblem& operator=(const EmbeddingProblem&) = delete;

    const ReducedSkeleton& reduced() const;
    /// Candidate spheres of each reduced joint.
    const std::vector<std::vector<int>>& candidates() const;
    /// The nine unweighted terms of a full discrete embedding (one sphere per reduced
    /// joint), summed over bones in order; an impossible bone adds 1e10 to its term.
    PenaltyVector penalty_vector(const std::vector<int>& spheres) const;
    /// Weighted sum of a penalty vector with the options' weights.
    double weighted(const PenaltyVector& terms) const;
    /// A* search; fills spheres, expansions, exhaustive (a full embedding was reached
    /// within the budget). Partial embeddings are taken in order of g + bound_weight h, h
    /// the lower bound of what is left: 1 gives the optimal embedding, w > 1 (weighted
    /// A*) one whose penalty is at most w times the optimal one, usually after far fewer
    /// expansions. When the budget runs out, with `greedy` the best partial embedding is
    /// completed greedily, else an empty vector is returned (embed_skeleton logs which).
    /// Throws RigError when every embedding is pruned. Precondition: bound_weight >= 1.
    std::vector<int> search(std::size_t* expansions = nullptr, bool* exhaustive = nullptr,
                            const Progress* progress = nullptr, double bound_weight = 1.0, bool greedy = true);
    /// Full-skeleton joint positions: reduced joints at their spheres' centres, the
    /// others along the graph paths at the template's length fractions; pins exact.
    Points place_joints(const std::vector<int>& spheres) const;
    /// Template positions scaled to the character (#J by 3).
    const Points& template_positions() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/// Discrete embedding: reduced skeleton, A* search, joints put back along the paths.
/// bounds: the mesh's bounding box in the unit box. Skeleton in template space.
Embedding embed_skeleton(const Discretization& discretization, const Skeleton& skeleton,
                         const Eigen::AlignedBox3d& bounds, const EmbeddingOptions& options = {},
                         const Progress* progress = nullptr);

} // namespace autorig
