#pragma once
// Stage 1c: a sparse set of medial spheres that still fills the body.
#include "autorig/medial.h"

namespace autorig {

struct SpherePackingOptions {
    /// Samples with a smaller radius (unit box) are not used as centres; 0 keeps all.
    double min_radius = 0.0;
};

/// Greedy packing: samples in order of decreasing radius (ties: lower index first),
/// each kept as a centre unless it lies strictly inside an already kept sphere.
/// Returns the kept samples, largest radius first.
MedialSamples pack_spheres(const MedialSamples& samples, const SpherePackingOptions& options = {});

} // namespace autorig
