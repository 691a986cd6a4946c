#pragma once
// The orientation a run uses: given axes, or detect_orientation (orientation.h) with a
// fallback when it is unsure, and a floor the character stands on set aside first
// (ground.h), since left in it would outvote the feet.
#include "autorig/core/progress.h"
#include "autorig/core/types.h"
#include "autorig/prep/repair.h"

#include <optional>
#include <string>
#include <vector>

namespace autorig {

/// The orientation used and how it was found.
struct OrientationReport {
    Axis up = Axis::PosY, forward = Axis::PosZ;
    bool detected = false;         ///< found by detect_orientation (else given)
    double confidence = 1.0;       ///< of the detection
    bool fell_back = false;        ///< detection unsure: the glTF convention (+y up, +z forward) was used
    std::size_t ground_pieces = 0; ///< flat pieces under the character set aside (orient_mesh)
    std::vector<std::string> notes;
};

/// The orientation of V  #V by 3, F  #F by 3: `up`/`forward` as given, the missing ones
/// detected. Below OrientationResult::kConfident it falls back to +Y up, +Z forward (or
/// the given axis) and warns through progress. threads: 0 = all cores; the result does
/// not depend on it.
OrientationReport resolve_orientation(const Points& V, const Triangles& F, std::optional<Axis> up = {},
                                      std::optional<Axis> forward = {}, const Progress* progress = nullptr,
                                      int threads = 0);

/// resolve_orientation for a repaired mesh, setting its ground aside (ground.h): a candidate
/// whose normal is within 25 degrees of the up axis — given, or detected on the rest of the
/// mesh, or when that is unsure the candidate's own axis (within 10 degrees of one) — is
/// removed from `mesh` (its input vertices marked `grounded`), with a warning naming
/// `source`. No candidate, or none confirmed: exactly resolve_orientation on the whole mesh.
OrientationReport orient_mesh(RepairedMesh& mesh, std::optional<Axis> up = {}, std::optional<Axis> forward = {},
                              const Progress* progress = nullptr, int threads = 0, const std::string& source = "");

} // namespace autorig
