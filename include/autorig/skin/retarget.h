#pragma once
// Motion retargeting: a captured motion (motion.h) onto a rig's skeleton (docs/motion.md).
#include "autorig/core/rig.h"
#include "autorig/core/types.h"
#include "autorig/io/motion.h"
#include <map>
#include <string>

namespace autorig {

struct RetargetOptions {
    /// Rig joint name -> motion joint name; overrides the automatic correspondence
    /// (an empty motion name leaves that rig joint unmapped). Names must exist.
    std::map<std::string, std::string> joint_map;
    /// Turn the motion about the vertical so that in its first frame the character
    /// faces the rig's forward (+Z).
    bool face_forward = true;
    /// Move the root: horizontal displacement from the first frame and height above
    /// the capture's ground, both scaled by the leg-length ratio. Off: the root stays.
    bool root_motion = true;
    /// Clip name; the motion's name when empty.
    std::string name;
};

/// How the correspondence was found, for the caller to report.
struct RetargetReport {
    std::vector<std::string> by_structure; ///< motion roles found from the skeleton's shape, not its names
    std::vector<std::string> unmapped;     ///< rig joints (not tips) no motion joint drives; they follow their parent
};

/// Which motion joint drives each rig joint (-1: none; the joint follows its parent).
/// Roles are found on both sides by name tables and skeleton structure; motion roles the
/// names leave open come from the hierarchy and the captured poses (docs/motion.md);
/// `options.joint_map` overrides them. Throws InputError (naming the motion file) when
/// a mapped name does not exist, or when not even the hips can be matched.
std::vector<int> map_joints(const MotionClip& motion, const Skeleton& rig, const RetargetOptions& options = {},
                            RetargetReport* report = nullptr);

/// Retargets `motion` onto `rig` (joints in canonical space: +Y up, facing +Z, in the
/// rig's units). Each mapped rig bone follows its motion bone's world-space rotation
/// relative to the motion's rest pose, after a per-bone alignment of the two rest
/// poses (so an A-pose rig plays a T-pose capture); unmapped joints keep their rest
/// pose relative to the parent. Root translation as in RetargetOptions::root_motion.
/// Result: one frame per motion frame at the motion's frame time; local rotations
/// (unit quaternions) and translations of every rig joint, relative to the parent,
/// for joint nodes whose rest rotation is the identity (as save_gltf writes them).
/// Throws InputError as map_joints, and for a motion without frames.
AnimationClip retarget(const MotionClip& motion, const Skeleton& rig, const RetargetOptions& options = {},
                       RetargetReport* report = nullptr);

/// retarget() onto rig.skeleton after rotating its joints into canonical space by
/// rig.frame.rotation; the result is what Rig::clips holds and save_gltf writes.
AnimationClip retarget_to_rig(const MotionClip& motion, const Rig& rig, const RetargetOptions& options = {},
                              RetargetReport* report = nullptr);

} // namespace autorig
