#pragma once
// Stage 1b: samples of the medial surface (the centres of maximal inscribed balls),
// found on the finest cells of the distance field as in Pinocchio.
#include "autorig/core/progress.h"
#include "autorig/core/types.h"
#include "autorig/field/distance_field.h"

namespace autorig {

class TriangleBVH;

/// Points inside the mesh with their distance to the surface (unit box).
struct MedialSamples {
    Points points;         ///< P  #P by 3 sample positions
    Eigen::VectorXd radii; ///< R  #P exact distance of each point to the surface, > 0
};

struct MedialOptions {
    /// A finest cell holds medial surface when the distance gradients at two of its
    /// corners differ by more than this angle (the closest surface points lie on
    /// opposite sides).
    double min_angle_degrees = 120.0;
    int threads = 0; ///< 0 = all cores; the result does not depend on it
};

/// One sample per finest-level cell of `field` that the medial surface crosses: of the
/// cell's inside corners and its centre, the point farthest from the surface.
/// Gradients are those of the exact distance (direction from the closest surface point).
/// Samples come in cell order. Preconditions: `field` was built over the mesh of `bvh`,
/// !bvh.empty().
MedialSamples medial_samples(const DistanceField& field, const TriangleBVH& bvh, const MedialOptions& options = {},
                             const Progress* progress = nullptr);

} // namespace autorig
