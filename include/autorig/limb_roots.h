#pragma once
// Where an arm leaves the body. The discrete embedding puts a chain's middle joints
// along the graph path at the template's length fractions, so the upper-arm joint lands
// wherever the template's shoulder width says, anywhere from the neck base to well out
// on the arm. The shape itself knows better: along the arm, the mesh below the arm's
// axis is only the arm's own thickness until the axis reaches the torso, where the
// body below runs on to the hips. That transition is the armpit; the upper-arm joint
// (the shoulder pivot, as engines' humanoid rigs name it) sits above it.
#include "autorig/types.h"

#include <vector>

namespace autorig {

struct LimbRootOptions {
    double step = 0.0025;     ///< sampling step along the arm, column width, bridged gap (unit box)
    /// The torso starts where the surface under the arm's axis reaches this many times as
    /// far down as the arm's own half-thickness (measured on its outer half) ...
    double depth_ratio = 3.0;
    /// ... and at least this much farther (unit box), so thin arms need a real torso.
    double min_gain = 0.03;
    /// The pivot lies this many arm half-thicknesses out from the armpit.
    double pivot_offset = 1.0;
    /// Roots nearer the hand than this fraction of the hand-to-parent path are refused.
    double min_fraction = 0.4;
};

struct LimbRoot {
    int joint = -1;                ///< full-skeleton joint index (an upper arm)
    Vec3 position{0, 0, 0};        ///< unit box, on the path elbow -> joint -> parent
};

/// Arm roots: joints whose parent is a fat branching joint (three or more children),
/// that have one child, a mirror partner, and a template bone to that child within 45
/// degrees of horizontal (arms of a human or a centaur, not legs). For each, walks the
/// path hand -> ... -> joint -> parent through `joints` (the hand is a chain end the
/// search placed; middle joints only follow the template's proportions) and measures, in
/// a thin vertical column of the surface at each step, how far down the surface runs
/// from the axis without a gap. On the arm that is its half-thickness r (the median over
/// 10-50 % of the way); where three steps in a row reach max(depth_ratio r, r + min_gain),
/// the torso starts (the armpit), and the root is pivot_offset r back out along the path.
/// Surface only, so open, hollow and many-piece meshes work. Joints with no torso found,
/// or with the root within min_fraction of the path from the hand, are left out.
/// V  #V by 3 unit-box positions (+Y up, the character's left at +X), F  #F by 3;
/// templ: the skeleton in template space (for directions); joints  #J by 3 unit-box
/// positions (an embedding's). Deterministic; O(#F) per step along the arm.
std::vector<LimbRoot> find_limb_roots(const Points& V, const Triangles& F, const Skeleton& templ,
                                      const Points& joints, const LimbRootOptions& options = {});

} // namespace autorig
