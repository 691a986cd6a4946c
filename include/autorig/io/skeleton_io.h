#pragma once
// Skeleton files: autorig's JSON format (docs/skeleton-format.md) and Pinocchio's
// text formats.
#include "autorig/core/types.h"
#include <string>

namespace autorig {

/// Reads a skeleton file: JSON when the content starts with '{', otherwise Pinocchio's
/// text format (see parse_pinocchio_skeleton). Joints come out parents first.
/// Throws InputError naming the file for unreadable or invalid content (cycle,
/// missing parent, duplicate name, fewer than two joints, bad numbers).
Skeleton load_skeleton(const std::string& path);

/// Parses the JSON format: {"name", "space": "template"|"mesh", "joints": [{"name",
/// "parent": name|index|null, "position": [x,y,z], "symmetric": name|null, "foot",
/// "fat", "tip"}]}. `source` names the input in messages.
Skeleton parse_skeleton_json(const std::string& text, const std::string& source);

/// Parses Pinocchio's text formats (space Template):
///  - original: one joint a line, `name x y z parent`, parent `-1` for the root,
///    absolute positions, +Y up, facing +Z (the template frame);
///  - extended (skeletons/*.txt of Pinocchio's inniyah fork): `#` comments, the root line without
///    a parent, `-successor-` for "the joint on the line before", each position an
///    offset from the parent, axes X forward, Y left, Z up.
/// Neither has symmetry or foot flags: they are inferred (infer_symmetry, infer_feet);
/// joints without children are tips.
Skeleton parse_pinocchio_skeleton(const std::string& text, const std::string& source);

/// The JSON text of a skeleton (2-space indent, joints in order, parents by name).
std::string skeleton_to_json(const Skeleton& skeleton);

/// Writes skeleton_to_json atomically (the file appears whole or not at all).
/// Throws OutputError when it cannot be written.
void save_skeleton(const std::string& path, const Skeleton& skeleton);

} // namespace autorig
