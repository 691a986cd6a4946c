#pragma once
// The whole job as one call: mesh file + skeleton -> rigged file. The CLI's `rig`
// and `batch` both go through here, so a batch rigs exactly as `autorig rig` does.
#include "autorig/progress.h"
#include "autorig/rig.h"
#include "autorig/types.h"
#include <string>
#include <vector>

namespace autorig {

/// A joint fixed by the user (`--pin JOINT=x,y,z`), in the input's units and frame.
struct Pin {
    std::string joint;
    Vec3 position{0, 0, 0};
};

struct RigOptions {
    std::string skeleton = "human"; ///< built-in template name, or a skeleton file
    std::string joints;             ///< joint positions file: weights only, no embedding
    std::vector<Pin> pins;
    std::string motion;             ///< BVH or Pinocchio motion file, empty for none
    std::string up = "y";           ///< input up axis (x|y|z|-x|-y|-z)
    std::string forward = "z";      ///< input facing direction
    int max_influences = 4;         ///< 1..8
    std::string format = "gltf";    ///< "gltf" (.glb/.gltf by extension) or "pinocchio"
    bool allow_external_uris = false;
    int threads = 0;                ///< 0 = all cores; outputs do not depend on it
};

/// What one rig run did, for reports.
struct RigStats {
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
