#pragma once
// Output in the formats of Pinocchio's demo program, for users of its tools.
#include "autorig/core/rig.h"
#include <string>

namespace autorig {

/// Writes Pinocchio's `skeleton.out`: one line per joint, "index x y z parent"
/// (positions in the mesh's input units and frame, parent -1 for the root), joints in
/// rig.skeleton order. Atomic; throws OutputError when the file cannot be written.
void save_pinocchio_skeleton(const std::string& path, const Rig& rig);

/// Writes Pinocchio's `attachment.out`: one line per vertex (mesh order), one weight per
/// bone, each rounded to 4 decimals and followed by a space. Pinocchio's bone b joins
/// joint b+1 to its parent, so there are #joints-1 columns. Our weight columns belong to
/// joints (a joint's weight moves with the segments to its children); a joint with one
/// child gives its weight to that bone, and one with several children gives each
/// vertex's weight to the child bone nearest to the vertex.
/// Precondition: rig.weights is #V by #joints with at least two joints.
void save_pinocchio_attachment(const std::string& path, const Rig& rig);

/// Both files, `skeleton.out` and `attachment.out`, in folder `dir` (created if needed).
void save_pinocchio(const std::string& dir, const Rig& rig);

} // namespace autorig
