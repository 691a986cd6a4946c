#pragma once
// The whole job as one call: mesh file + skeleton -> rigged file. The CLI's `rig`
// and `batch` both go through here, so a batch rigs exactly as `autorig rig` does;
// `embed` and `skeletonize` run the same steps up to their own output.
#include "autorig/core/progress.h"
#include "autorig/core/rig.h"
#include "autorig/core/types.h"
#include "autorig/embed/embedding.h"
#include "autorig/embed/refinement.h"
#include "autorig/embed/shape_proportions.h"
#include "autorig/embed/skeletonize.h"
#include "autorig/embed/template_choice.h"
#include "autorig/field/discretize.h"
#include "autorig/pipeline/prepare_mesh.h"
#include "autorig/pipeline/review.h"
#include "autorig/pipeline/rig_options.h"
#include <optional>
#include <string>
#include <vector>

namespace autorig {

struct PenaltyWeights; // embed/penalty_weights.h

/// Reads the penalty-weights file options.penalty_weights names, if any, so that a malformed
/// one fails before any work (InputError naming it).
void check_penalty_weights(const RigOptions& options);

/// What one rig run did, for reports.
/// The template a rig used: given by the user, or chosen from the shape (`--skeleton detect`).
struct TemplateReport {
    std::string name;                          ///< built-in template name, or the skeleton file's name
    bool detected = false;                     ///< chosen by choose_template
    double confidence = 1.0;                   ///< choose_template's confidence; 1 for a given template
    std::vector<TemplateCandidate> candidates; ///< best first; empty for a given template
};

struct RigStats {
    OrientationReport orientation;
    TemplateReport templ; ///< empty name for --joints and --skeleton auto
    std::size_t vertices = 0, triangles = 0, components = 0, joints = 0, spheres = 0;
    std::size_t frames = 0; ///< animation frames written
    StageTimes times;
    std::vector<std::string> warnings;
    std::vector<std::string> outputs; ///< files written
    Review review;                    ///< whether a person should look at the rig, and why
    std::optional<ReuseReport> reuse; ///< --reuse: the old joints kept and those placed afresh
};

/// The joints found for one mesh: skeleton in the input's units and frame, and the search's record.
/// Stages 2 and 3 on a discretized mesh, as `rig` and `embed` run them: discrete embedding
/// and refinement, then, when the shape shows both roots of an arm or leg pair
/// (limb_roots.h) and the user pinned neither, both again with those roots pinned, the
/// template's limbs moved to the roots' width, and the hips (unless pinned) between the leg
/// roots at the template's height above them. U  #V by 3 unit-box positions, F  #F by 3,
/// disc: their discretization, bounds: U's box. Returns the refined joints (#J by 3, unit
/// box); `embedding` receives the final discrete embedding (after a second pass: of the
/// moved template, so its template_positions and penalty are that template's, and the
/// roots and hips count as pinned). shape: what fit_template_to_shape measured when `templ`
/// is its result; when it was applied, the hips (unless pinned) are pinned in the second
/// pass at templ's hips height, a fraction of the character's, even with no leg roots shown.
Points embed_and_refine(const Points& U, const Triangles& F, const Discretization& disc, const Skeleton& templ,
                        const Eigen::AlignedBox3d& bounds, const EmbeddingOptions& eopt, const RefinementOptions& ropt,
                        Embedding* embedding, const Progress* progress = nullptr, StageTimes* times = nullptr,
                        const ShapeProportions* shape = nullptr);

struct EmbedResult {
    Skeleton skeleton;   ///< space == SkeletonSpace::Mesh
    Embedding embedding; ///< unit-box joints before refinement, penalty terms
    DiscretizeReport discretization;
};

/// Discretize + embed + refine a repaired mesh in `frame` (templ in template space; pins
/// in the input's units and frame). Phases are added to `times`. `weights`: learned
/// penalty (and refinement) weights, or null for the built-in ones.
EmbedResult embed_repaired(const RepairedMesh& mesh, const Frame& frame, const Skeleton& templ,
                           const std::vector<Pin>& pins, int threads, const Progress* progress = nullptr,
                           StageTimes* times = nullptr, const std::string& source = "",
                           const PenaltyWeights* weights = nullptr);

/// embed_repaired of a prepared mesh with options.pins and options.threads, as `rig` and
/// `embed` run it.
EmbedResult embed_mesh(const PreparedMesh& mesh, const Skeleton& templ, const RigOptions& options,
                       const PenaltyWeights* weights, const Progress* progress = nullptr, StageTimes* times = nullptr);

/// Rigs a loaded mesh: prepare_mesh, then embed + refine the template (or read `joints`, or
/// build the skeleton from the shape), heat weights, motion retargeting. Returns the rig in
/// the input's units and frame.
Rig rig_mesh(const Mesh& mesh, const RigOptions& options, const Progress* progress = nullptr,
             RigStats* stats = nullptr);

/// load_input_mesh + rig_mesh + the writer for options.format, written atomically to
/// `output` (for Pinocchio's format, `output` is a folder receiving skeleton.out and
/// attachment.out). Throws InputError (2), RigError (3), OutputError (4), Cancelled.
RigStats rig_file(const std::string& input, const std::string& output, const RigOptions& options,
                  const Progress* progress = nullptr);

/// What embed_file did.
struct EmbedStats {
    OrientationReport orientation;
    TemplateReport templ;
    EmbedResult result;
    StageTimes times;
    Review review;
};

/// `autorig embed`: the template options.skeleton placed in the mesh at `input` as rig_mesh
/// places it (reading options.pins, prepare, penalty_weights and threads), the joints
/// written to `output` as a skeleton file in the input's frame.
EmbedStats embed_file(const std::string& input, const std::string& output, const RigOptions& options,
                      const Progress* progress = nullptr);

/// What skeletonize_file did.
struct SkeletonizeStats {
    OrientationReport orientation;
    Skeleton skeleton; ///< space == SkeletonSpace::Mesh
    SkeletonizeReport report;
    StageTimes times;
};

/// `autorig skeletonize`: prepare_mesh + skeletonize_mesh, the skeleton written to `output`.
SkeletonizeStats skeletonize_file(const std::string& input, const std::string& output, const PrepareOptions& prepare,
                                  const SkeletonizeOptions& options, int threads, const Progress* progress = nullptr);

} // namespace autorig
