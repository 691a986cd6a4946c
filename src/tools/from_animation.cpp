#include "autorig/tools/from_animation.h"

#include "autorig/core/file_util.h"
#include "autorig/io/animation_io.h"
#include "autorig/io/gltf_export.h"

namespace autorig {

FromAnimationResult rig_from_animation(const AnimationInput& input, const std::string& output,
                                       const FromAnimationOptions& options, const Progress* progress) {
    FromAnimationResult result;
    AnimatedMesh anim;
    if (!input.gltf.empty()) {
        result.input = input.gltf;
        check_output_not_input(input.gltf, output);
        anim = load_animated_gltf(input.gltf);
    } else {
        result.input = input.frames;
        const std::vector<std::string> files = glob_files(input.frames);
        for (const auto& f : files) check_output_not_input(f, output);
        anim = load_frame_sequence(files, input.rest);
    }
    const SkinningDecomposition d =
        decompose_animation(anim.rest.V, anim.rest.F, anim.frames, options.decomposition, progress);
    Rig rig = decomposition_to_rig(d, anim.rest, options.fps);
    // A glTF's own key times, when they can be a clip's (strictly increasing).
    if (anim.times.size() == anim.frames.size() && !anim.times.empty()) {
        bool increasing = true;
        for (std::size_t k = 1; k < anim.times.size(); ++k)
            increasing = increasing && anim.times[k] > anim.times[k - 1];
        if (increasing) rig.clips[0].times = anim.times;
    }
    GltfExportOptions go;
    go.max_influences = options.decomposition.max_influences;
    go.generator = options.generator;
    save_gltf(output, rig, go);
    result.metrics = d.metrics;
    result.vertices = static_cast<long long>(d.rest.rows());
    result.frames = anim.frames.size();
    return result;
}

} // namespace autorig
