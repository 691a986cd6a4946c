#pragma once
// Input of animated meshes for `from-animation`: a sequence of mesh files with the
// same vertex order, or a glTF file with morph-target or per-frame mesh animation.
#include "autorig/core/types.h"
#include <string>
#include <vector>

namespace autorig {

struct AnimatedMesh {
    Mesh rest;                        ///< rest pose (UVs/materials kept when the file has them)
    std::vector<Points> frames;       ///< #frames poses, each #rest.V by 3, rest's vertex order
    std::vector<std::string> sources; ///< #frames where each frame came from, for messages
    std::vector<double> times;        ///< #frames seconds when the input had them (glTF), else empty
};

/// Files matching a shell pattern (e.g. "DIR/*.obj"), in natural order ("f2" < "f10").
/// Throws InputError when nothing matches.
std::vector<std::string> glob_files(const std::string& pattern);

/// Loads frames with load_mesh. rest_path empty: the first file is the rest pose (and
/// frame 0); otherwise rest_path is the rest pose and is skipped among `files`.
/// Throws InputError naming the file when a frame cannot be read, has a different
/// vertex count than the rest pose, or has a non-finite coordinate.
AnimatedMesh load_frame_sequence(const std::vector<std::string>& files, const std::string& rest_path = "");

/// Reads a glTF/GLB: the first mesh with morph targets gives the rest pose (its base
/// positions, all triangle primitives) and one frame per key of an animation of its
/// morph weights (or, without such an animation, one frame per target); a file without
/// morph targets but several meshes of equal vertex count gives one frame per mesh.
/// Node transforms are not applied. Throws InputError naming the file otherwise.
AnimatedMesh load_animated_gltf(const std::string& path);

} // namespace autorig
