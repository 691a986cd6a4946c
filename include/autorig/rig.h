#pragma once
// A rigged character: what gltf_export writes and what eval/preview read back.
#include "autorig/normalize.h"
#include "autorig/types.h"
#include <vector>

namespace autorig {

struct Rig {
    Mesh mesh;          ///< the user's mesh, vertex order kept, input units and frame
    Frame frame;        ///< input -> canonical (+Y up, +Z forward); exporters write canonical space
    Skeleton skeleton;  ///< joints in the input's units and frame (space == SkeletonSpace::Mesh)
    Weights weights;    ///< W  #mesh.V by #skeleton.joints
    std::vector<AnimationClip> clips; ///< local joint transforms in canonical space
};

} // namespace autorig
