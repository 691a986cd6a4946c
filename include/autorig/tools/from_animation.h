#pragma once
// Rigging from an animation (library side of `autorig from-animation`, docs/from-animation.md):
// an animated mesh in, bones, skin weights and bone motion out as a skinned glTF.
#include "autorig/core/progress.h"
#include "autorig/skin/skinning_decomposition.h"

#include <string>

namespace autorig {

/// Where the animated mesh comes from: a glTF/GLB with morph-target or per-mesh animation,
/// or a pattern of frame meshes (load_frame_sequence) with an optional rest pose.
struct AnimationInput {
    std::string gltf;   ///< glTF/GLB path, or empty
    std::string frames; ///< shell pattern of frame meshes ("DIR/*.obj"), used when gltf is empty
    std::string rest;   ///< rest-pose mesh for `frames`, empty = the first frame
};

struct FromAnimationOptions {
    SkinningDecompositionOptions decomposition;
    /// Frames per second of the clip for frame-file input; glTF input keeps its key times
    /// when they increase.
    double fps = 30.0;
    std::string generator = "autorig"; ///< written to asset.generator
};

struct FromAnimationResult {
    std::string input; ///< the glTF path or the frame pattern
    SkinningMetrics metrics;
    long long vertices = 0; ///< rest vertices solved for (after welding)
    std::size_t frames = 0;
};

/// Reads the animation, decomposes it and writes `output` (.glb/.gltf) atomically.
/// Throws InputError naming the input (or OutputError) as the readers and save_gltf do;
/// InputError when an input file is the output.
FromAnimationResult rig_from_animation(const AnimationInput& input, const std::string& output,
                                       const FromAnimationOptions& options = {}, const Progress* progress = nullptr);

} // namespace autorig
