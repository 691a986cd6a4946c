#pragma once
// Stage 1c: a sparse set of medial spheres that still fills the body.
#include "autorig/field/medial.h"

namespace autorig {

struct SpherePackingOptions {
    /// Samples with a smaller radius (unit box) are not used as centres; 0 keeps all.
    /// The default, twice the distance field's tolerance, is Pinocchio's "well inside"
    /// rule: it drops the dust of tiny spheres in thin plates, fingers and cloth.
    double min_radius = 0.006;
    /// At most this many centres (the largest), which bounds the #S by #S path table.
    int max_spheres = 4000;
};

/// Greedy packing: samples in order of decreasing radius (ties: lower index first),
/// each kept as a centre unless it lies strictly inside an already kept sphere.
/// Returns the kept samples, largest radius first. The first sample is kept even when
/// smaller than min_radius, so a mesh with any volume gives at least one sphere.
MedialSamples pack_spheres(const MedialSamples& samples, const SpherePackingOptions& options = {});

} // namespace autorig
