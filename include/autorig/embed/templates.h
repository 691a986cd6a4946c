#pragma once
// The built-in skeleton templates. A template is given in the template frame: +Y up,
// facing +Z, the character's own left at +X; only directions and proportions matter
// (the embedding scales it to the character).
#include "autorig/core/types.h"
#include <string>
#include <vector>

namespace autorig {

/// Names of the built-in templates: "human", "quadruped", "horse", "centaur".
const std::vector<std::string>& template_names();

/// A built-in template (space Template, joints parents first, hips at index 0).
/// Human: hips, spine, chest, head, headTop, left/right UpperLeg, LowerLeg, Foot, Toes,
/// ToesTip, left/right UpperArm, LowerArm, Hand, HandTip (`leftUpperArm`, ...).
/// Quadruped and horse: hips, spine, chest, neck, head, headTip, tail, tailTip,
/// left/right Front/Hind UpperLeg, LowerLeg, Foot, FootTip (`leftHindLowerLeg`, ...).
/// Centaur: a horse body with a human torso, arms and head on its chest.
/// Throws InputError for an unknown name.
Skeleton template_skeleton(const std::string& name);

/// Templates to embed larger than this are refused: the search's work grows with the
/// template's chains, and templates of this method have tens of joints, not hundreds.
constexpr int kMaxTemplateJoints = 256;

/// A built-in template name (template_names()) or else a skeleton file path (skeleton_io.h).
/// A bare word (no '.', no '/') naming no file is InputError listing the templates; a file
/// of more than kMaxTemplateJoints joints is InputError.
Skeleton skeleton_from_argument(const std::string& name_or_path);

} // namespace autorig
