#pragma once
// The whole job as one call: mesh file + skeleton -> rigged file. The CLI's `rig`
// and `batch` both go through here, so a batch rigs exactly as `autorig rig` does.
#include "autorig/field/discretize.h"
#include "autorig/embed/embedding.h"
#include "autorig/embed/refinement.h"
#include "autorig/core/progress.h"
#include "autorig/prep/repair.h"
#include "autorig/core/rig.h"
#include "autorig/core/types.h"
#include <string>
#include <vector>

namespace autorig {

struct PenaltyWeights; // embed/penalty_weights.h

/// A joint fixed by the user (`--pin JOINT=x,y,z`), in the input's units and frame.
struct Pin {
    std::string joint;
    Vec3 position{0, 0, 0};
};

struct RigOptions {
    std::string skeleton = "human"; ///< built-in template name, a skeleton file, or "auto" (skeletonize.h)
    std::string joints;             ///< joint positions file: weights only, no embedding
    std::string reuse;              ///< old rig (.glb/.gltf) to keep unchanged joints from; implies "auto"
    std::vector<Pin> pins;
    std::string motion;             ///< BVH or Pinocchio motion file, empty for none
    std::string up = "auto";        ///< input up axis (x|y|z|-x|-y|-z) or auto (detect_orientation)
    std::string forward = "auto";   ///< input facing direction, or auto
    int max_influences = 4;         ///< 1..8
    std::string format = "gltf";    ///< "gltf" (.glb/.gltf by extension) or "pinocchio"
    bool allow_external_uris = false;
    std::string penalty_weights;    ///< penalty-weights file (`autorig learn`), empty = built-in weights
    int threads = 0;                ///< 0 = all cores; outputs do not depend on it
};

/// The orientation used and how it was found.
struct OrientationReport {
    std::string up = "+y", forward = "+z";
    bool detected = false;   ///< found by detect_orientation (else given)
    double confidence = 1.0; ///< of the detection
    bool fell_back = false;  ///< detection unsure: the glTF convention (+y up, +z forward) was used
    std::size_t ground_pieces = 0; ///< flat pieces under the character set aside (orient_mesh)
    std::vector<std::string> notes;
};

/// Resolves options.up/forward ("auto" or an axis) for this mesh. Below
/// OrientationResult::kConfident it falls back to +Y up, +Z forward and warns through progress.
/// threads: 0 = all cores; the result does not depend on it.
OrientationReport resolve_orientation(const Points& V, const Triangles& F, const std::string& up,
                                      const std::string& forward, const Progress* progress = nullptr,
                                      int threads = 0);

/// resolve_orientation for a repaired mesh, setting its ground aside (ground.h): a candidate
/// whose normal is within 25 degrees of the up axis — given, or detected on the rest of the
/// mesh, or when that is unsure the candidate's own axis (within 10 degrees of one) — is
/// removed from `mesh` (its input vertices marked `grounded`), with a warning naming
/// `source`. No candidate, or none confirmed: exactly resolve_orientation on the whole mesh.
OrientationReport orient_mesh(RepairedMesh& mesh, const std::string& up, const std::string& forward,
                              const Progress* progress = nullptr, int threads = 0, const std::string& source = "");

/// What one rig run did, for reports.
struct RigStats {
    OrientationReport orientation;
    std::size_t vertices = 0, triangles = 0, components = 0, joints = 0, spheres = 0;
    std::size_t frames = 0; ///< animation frames written
    StageTimes times;
    std::vector<std::string> warnings;
    std::vector<std::string> outputs; ///< files written
};

/// Options as JSON (stable keys; used for sidecars, configs, reports and batch stamps).
std::string rig_options_to_json(const RigOptions& options);
/// Overlays the keys present in a JSON object on `base`. Unknown keys or wrong types ->
/// InputError naming `source`.
RigOptions rig_options_from_json(const std::string& json, const RigOptions& base, const std::string& source);

/// The joints found for one mesh: skeleton in the input's units and frame, and the search's record.
/// Stages 2 and 3 on a discretized mesh, as `rig` and `embed` run them: discrete embedding
/// and refinement, then, when the shape shows both roots of an arm or leg pair
/// (limb_roots.h) and the user pinned neither, both again with those roots pinned, the
/// template's limbs moved to the roots' width, and the hips (unless pinned) between the leg
/// roots at the template's height above them. U  #V by 3 unit-box positions, F  #F by 3,
/// disc: their discretization, bounds: U's box. Returns the refined joints (#J by 3, unit
/// box); `embedding` receives the final discrete embedding (after a second pass: of the
/// moved template, so its template_positions and penalty are that template's, and the
/// roots and hips count as pinned).
Points embed_and_refine(const Points& U, const Triangles& F, const Discretization& disc, const Skeleton& templ,
                        const Eigen::AlignedBox3d& bounds, const EmbeddingOptions& eopt,
                        const RefinementOptions& ropt, Embedding* embedding, const Progress* progress = nullptr,
                        StageTimes* times = nullptr);

struct EmbedResult {
    Skeleton skeleton;        ///< space == SkeletonSpace::Mesh
    Embedding embedding;      ///< unit-box joints before refinement, penalty terms
    DiscretizeReport discretization;
};

/// Discretize + embed + refine a repaired mesh in `frame` (templ in template space; pins
/// in the input's units and frame). Phases are added to `times`. `weights`: learned
/// penalty (and refinement) weights, or null for the built-in ones.
EmbedResult embed_repaired(const RepairedMesh& mesh, const Frame& frame, const Skeleton& templ,
                           const std::vector<Pin>& pins, int threads, const Progress* progress = nullptr,
                           StageTimes* times = nullptr, const std::string& source = "",
                           const PenaltyWeights* weights = nullptr);

/// Rigs a loaded mesh: repair, normalize, discretize, embed + refine (or read `joints`),
/// heat weights, motion retargeting. Returns the rig in the input's units and frame.
Rig rig_mesh(const Mesh& mesh, const RigOptions& options, const Progress* progress = nullptr,
             RigStats* stats = nullptr);

/// load_mesh + rig_mesh + the writer for options.format, written atomically to `output`
/// (for "pinocchio", `output` is a folder receiving skeleton.out and attachment.out).
/// Throws InputError (2), RigError (3), OutputError (4), Cancelled.
RigStats rig_file(const std::string& input, const std::string& output, const RigOptions& options,
                  const Progress* progress = nullptr);

} // namespace autorig
