#pragma once
// Finds the Frame (core/frame.h) of a mesh: the similarity transform between the user's
// frame and the unit box that the discretization works in.
#include "autorig/core/frame.h"

namespace autorig {

struct NormalizeOptions {
    Axis up = Axis::PosY;      ///< the input's up axis
    Axis forward = Axis::PosZ; ///< the direction the character faces in the input
};

/// Frame for these points (#V by 3, input space). Precondition: at least one point,
/// all finite. A zero-size box gets scale 1.
Frame normalize(const Points& V, const NormalizeOptions& options = {});

} // namespace autorig
