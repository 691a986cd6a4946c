#pragma once
// A rigged character: what gltf_export writes and what eval/preview read back.
#include "autorig/core/frame.h"
#include "autorig/core/types.h"
#include <vector>

namespace autorig {

struct Rig {
    Mesh mesh;                        ///< the user's mesh, vertex order kept, input units and frame
    Frame frame;                      ///< input -> canonical (+Y up, +Z forward); exporters write canonical space
    Skeleton skeleton;                ///< joints in the input's units and frame (space == SkeletonSpace::Mesh)
    Weights weights;                  ///< W  #mesh.V by #skeleton.joints
    std::vector<AnimationClip> clips; ///< local joint transforms in canonical space
    /// #mesh.V, 1 for the vertices of pieces set aside as the ground (ground.h), or empty.
    /// Faces whose three vertices are ground are written to an unskinned "ground" node,
    /// so that a floor or base stays put when the skeleton moves; their weights (1 on the
    /// root) are only what the shared vertex buffer holds.
    std::vector<char> ground;
};

} // namespace autorig
