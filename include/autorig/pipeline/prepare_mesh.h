#pragma once
// One preparation of a character mesh for every command that reads one (rig, batch, embed,
// skeletonize, info, learn): load, repair, set the ground aside, orient and normalize, so
// that they all see the same surface in the same frame.
#include "autorig/core/frame.h"
#include "autorig/core/progress.h"
#include "autorig/core/types.h"
#include "autorig/prep/orient_mesh.h"
#include "autorig/prep/repair.h"

#include <optional>
#include <string>
#include <vector>

namespace autorig {

struct PrepareOptions {
    std::optional<Axis> up;           ///< the input's up axis; empty: detected (orient_mesh)
    std::optional<Axis> forward;      ///< the direction the character faces; empty: detected
    bool allow_external_uris = false; ///< let a glTF input read buffers outside its folder
};

/// A mesh ready for the stages: as loaded, repaired without its ground, and its frame.
struct PreparedMesh {
    Mesh mesh;             ///< as loaded (what the rig's weights refer to)
    RepairedMesh repaired; ///< welded and cleaned, ground pieces set aside
    Frame frame;           ///< input <-> unit box, with the orientation used
    OrientationReport orientation;
    std::vector<std::string> warnings; ///< warned while preparing (also passed on to progress)
};

/// load_mesh(path) with options.allow_external_uris, timed as "load": prepare_mesh(path)'s
/// first step, on its own for callers that read other inputs before the rest.
Mesh load_input_mesh(const std::string& path, const PrepareOptions& options = {}, StageTimes* times = nullptr);

/// Repair (timed "repair"), orient_mesh with options.up/forward (timed "orientation"), then
/// normalize. Throws InputError naming mesh.source when no face survives the repair.
/// threads: 0 = all cores; the result does not depend on it.
PreparedMesh prepare_mesh(Mesh mesh, const PrepareOptions& options, int threads = 0, const Progress* progress = nullptr,
                          StageTimes* times = nullptr);

/// load_input_mesh + prepare_mesh.
PreparedMesh prepare_mesh(const std::string& path, const PrepareOptions& options = {}, int threads = 0,
                          const Progress* progress = nullptr, StageTimes* times = nullptr);

} // namespace autorig
