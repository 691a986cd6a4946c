#pragma once
// A humanoid the project makes itself, for trying the tool and for tests with a known
// answer: closed primitives (ellipsoids for the trunk and head, tapered capsules for
// the neck, shoulders and limbs, rounded boxes for hands and feet) that overlap at the
// joints as game assets' separate parts often do, and the joint positions it was built
// around, in the human template's joint names.
#include "autorig/core/types.h"

namespace autorig {

struct ExampleCharacterOptions {
    double height = 1.8;         ///< metres, from the soles (y = 0) to the top of the head
    double arm_angle = 30;       ///< degrees below horizontal: 30 = A-pose, 0 = T-pose (0..80)
    double leg_spread = 5;       ///< degrees each leg leans out from vertical (0..30)
    double shoulder_width = 0.2; ///< between the shoulder joints, fraction of the height (0.1..0.4)
    double head_scale = 1;       ///< head size against an adult's (0.5..2.5; the height is kept)
    double limb_thickness = 1;   ///< scales the radii of the limbs (0.5..2)
    int segments = 24;           ///< vertices around each primitive, even, 8..256
};

struct ExampleCharacter {
    /// +Y up, facing +Z, its left at +X, soles on y = 0, mirror-symmetric in x = 0;
    /// one closed, outward-wound piece per primitive (#F = 2 #V - 4 per piece).
    Mesh mesh;
    /// The human template's joints (template_skeleton("human")) at the centres the
    /// primitives were placed around (space Mesh): the truth a rig can be scored against.
    Skeleton skeleton;
    int pieces = 0; ///< number of primitives
};

/// Builds the character. Throws InputError for an option out of its range.
ExampleCharacter example_character(const ExampleCharacterOptions& options = {});

/// The mesh as OBJ text ("v x y z" and "f a b c" lines, no normals), the same bytes for
/// the same mesh.
std::string mesh_to_obj(const Mesh& mesh, const std::string& comment = "");

} // namespace autorig
