#pragma once
// The human template's joint names in the conventions engines and retargeting tools match
// by name: Mixamo, Unity Humanoid and VRM humanoid bones (docs/skeleton-format.md).
#include "autorig/core/rig.h"
#include <string>
#include <vector>

namespace autorig {

/// The conventions `rename_joints` knows: "mixamo", "unity", "vrm".
const std::vector<std::string>& joint_name_conventions();

/// The name `convention` gives the human template joint `joint`, or "" when it has no
/// counterpart there (the chain tips in Unity and VRM). Throws InputError for an unknown
/// convention (the message lists the known ones).
std::string convention_name(const std::string& convention, const std::string& joint);

/// Renames the skeleton's joints that have a counterpart in `convention`; returns the names
/// of the joints left as they were.
std::vector<std::string> rename_joints(Skeleton& skeleton, const std::string& convention);

} // namespace autorig
