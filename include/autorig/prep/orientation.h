#pragma once
// Finding which way is up and which way a character faces, from the shape alone.
//
// 1. Left-right axis: of the three coordinate axes, the one whose mirror plane (through
//    the surface centroid) maps the surface onto itself best: characters are bilaterally
//    symmetric.
// 2. Up: of the four directions perpendicular to it, the one whose lowest slab stands on
//    feet — contact away from the symmetry plane (two feet, four paws) — rather than on a
//    head, a back, a nose or a tail, which sit on the plane.
// 3. Forward: feet point forward from the legs above them (toes ahead of the heels), and
//    the heavier, higher end of a long body is its head.
// Each step reports a margin; the overall confidence is the smallest, and a caller should
// warn below `OrientationResult::kConfident`.
#include "autorig/core/types.h"
#include <string>
#include <vector>

namespace autorig {

struct OrientationOptions {
    int samples = 6000; ///< surface samples (area-weighted, fixed seed)
    double slab = 0.04; ///< foot slab thickness as a fraction of the extent along up
    /// Restrict the search: std::nullopt-like via `fixed_up`/`fixed_forward` flags.
    bool fixed_up = false;
    Axis up = Axis::PosY; ///< used when fixed_up
    bool fixed_forward = false;
    Axis forward = Axis::PosZ; ///< used when fixed_forward
    int threads = 0;           ///< 0 = all cores; the result does not depend on it
    /// Pieces (vertex-connected) whose bounding boxes come within this fraction of the
    /// mesh's diagonal of each other stand together; orientation reads the largest such
    /// cluster by area when it holds at least half the area, so a prop standing apart (a
    /// crate beside the character) does not decide the mirror plane. 0 reads everything.
    double apart = 0.02;
};

struct OrientationResult {
    Axis up = Axis::PosY;
    Axis forward = Axis::PosZ;
    double symmetry_error = 0;      ///< mean mirror distance / bbox diagonal of the chosen plane
    double up_confidence = 0;       ///< 0..1
    double forward_confidence = 0;  ///< 0..1
    double confidence = 0;          ///< min of the three steps' confidences, 0..1
    std::vector<std::string> notes; ///< what decided each step, for reports
    static constexpr double kConfident = 0.3;
};

/// V  #V by 3, F  #F by 3 (any units and frame; the repaired mesh is best).
/// Precondition: #F > 0, V finite.
/// Reads the largest cluster of pieces standing together (OrientationOptions::apart).
OrientationResult detect_orientation(const Points& V, const Triangles& F, const OrientationOptions& options = {});

} // namespace autorig
