#pragma once
// Motion input: BVH and Pinocchio's motion text format (docs/motion.md).
#include "autorig/core/types.h"
#include <string>
#include <vector>

namespace autorig {

/// One joint of a motion's own skeleton.
struct MotionJoint {
    std::string name;
    int parent = -1;      ///< parents first; -1 for the root
    Vec3 offset{0, 0, 0}; ///< rest-pose translation from the parent (root: rest position)
    Eigen::Quaterniond rest_rotation = Eigen::Quaterniond::Identity(); ///< rest-pose local rotation
    bool end_site = false; ///< a chain end with no channels (BVH "End Site")
};

/// A captured motion on its own skeleton, in the capture's units, Y up.
/// Local transforms are x -> R x + t relative to the parent joint.
struct MotionClip {
    std::string name;                                       ///< file stem
    std::string source;                                     ///< path, for messages
    std::string format;                                     ///< "bvh" or "pinocchio"
    std::vector<MotionJoint> joints;                        ///< parents first
    double frame_time = 1.0 / 30.0;                         ///< seconds per frame, > 0
    std::vector<std::vector<Eigen::Quaterniond>> rotations; ///< [frame][joint] local rotation
    std::vector<std::vector<Vec3>> translations;            ///< [frame][joint] local translation

    std::size_t frame_count() const { return rotations.size(); }
    int find(const std::string& joint_name) const; ///< index or -1 (exact name)
    /// World rotations and positions of every joint in frame f, or in the rest pose
    /// when f is negative.
    void world_pose(long f, std::vector<Eigen::Quaterniond>& rotation, std::vector<Vec3>& position) const;
};

/// Reads a BVH file (HIERARCHY + MOTION; channels in any order; rotations in degrees,
/// applied in the listed order; position channels replace the OFFSET component).
/// Throws InputError naming the file and line for a malformed hierarchy, a frame with
/// the wrong number of values, a non-number, NaN/infinity, or a frame count that
/// differs from "Frames:".
MotionClip load_bvh(const std::string& path);

/// Reads Pinocchio's motion text format (docs/motion.md): one frame
/// per line, 114 numbers = 19 joints x (axis-angle rotation, translation), 120 frames
/// per second, rotations relative to the built-in reference pose. The capture's Z-up
/// frame is turned into Y up. Joints get BVH-like names (Hips, LeftUpLeg, ...).
/// Throws InputError naming the file and line for a wrong column count, a non-number
/// or NaN, or a file without frames.
MotionClip load_pinocchio_motion(const std::string& path);

/// BVH when the file starts with "HIERARCHY" (after white space), Pinocchio's format
/// otherwise (extension .txt). Throws InputError when it is neither, and for a mesh's
/// extension (mesh_extensions()) before reading the file.
MotionClip load_motion(const std::string& path);

} // namespace autorig
