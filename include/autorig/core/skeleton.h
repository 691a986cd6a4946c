#pragma once
// Skeletons: building one from named joints, validation, and the flags a format may lack.
#include "autorig/core/types.h"
#include <string>
#include <vector>

namespace autorig {

/// A joint as read from a file, before names are resolved to indices.
struct JointSpec {
    std::string name;
    std::string parent;    ///< empty for the root
    std::string symmetric; ///< name of the mirror joint, empty if none
    Vec3 position{0, 0, 0};
    bool foot = false;
    bool fat = false;
    int tip = -1; ///< 1 / 0, or -1: a joint without children is a tip
};

/// Skeletons larger than this are refused: rigs with face and finger bones stay in the
/// hundreds, and every joint costs a heat solve.
constexpr int kMaxSkeletonJoints = 4096;
/// Joint coordinates beyond this are refused: no character needs them, and the skin's
/// matrices built from them overflow the 32-bit floats a glTF stores.
constexpr double kMaxJointCoordinate = 1e15;

/// Resolves names into a Skeleton with joints parents first. Joints keep their given
/// order where it is already parents-first (a stable topological order otherwise).
/// Symmetry is made mutual (naming one side is enough).
/// Throws InputError (message starting with `source`) for fewer than two joints or more
/// than kMaxSkeletonJoints, a position beyond kMaxJointCoordinate, an
/// empty or duplicate name, a missing parent or partner, no root or several roots,
/// a cycle, or a non-finite position.
Skeleton build_skeleton(const std::string& name, const std::vector<JointSpec>& joints, SkeletonSpace space,
                        const std::string& source);

/// Checks the invariants of Skeleton (parents first, root at 0, unique non-empty
/// names, mutual symmetry, finite positions, at least two joints).
/// Throws InputError starting with `source` when one fails.
void validate_skeleton(const Skeleton& skeleton, const std::string& source = "skeleton");

/// Pairs joints whose positions mirror each other through the plane x = 0 (within
/// `tolerance` times the skeleton's size) and whose parents are the same joint or a
/// mirrored pair; for formats without symmetry information. Existing pairs are kept.
void infer_symmetry(Skeleton& skeleton, double tolerance = 0.02);

/// Marks as feet the chain ends (joints without children) that lie within
/// `tolerance` times the skeleton's height of its lowest joint; for formats without
/// foot flags. Does nothing when some joint is already a foot.
void infer_feet(Skeleton& skeleton, double tolerance = 0.05);

/// Indices of the joints without children.
std::vector<int> leaf_joints(const Skeleton& skeleton);

} // namespace autorig
