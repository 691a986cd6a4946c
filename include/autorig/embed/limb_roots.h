#pragma once
// Where a limb leaves the body. The discrete embedding puts a chain's middle joints
// along the graph path at the template's length fractions, so the upper-arm and
// upper-leg joints land wherever the template's proportions say. The shape knows
// better. Along an arm, the surface below the arm's axis is only the arm's own
// thickness until the axis reaches the torso, where the body below runs on down: that
// is the armpit, and the upper-arm joint (the shoulder pivot, as engines' humanoid rigs
// name it) sits a little out from it. Up a leg, the surface beside the leg's axis on the
// body's side is the leg's own until the legs meet: the crotch, where artists put the
// upper-leg joint. Out along an arm, the forearm narrows to
// the wrist and the hand widens past it: the wrist is where that widening starts. Up the
// neck, the head widens the same way, and the head joint (the skull base) sits where the
// neck has widened half-way into it. A leg that stands bent shows its knee as the corner
// of its centre line, and a low-poly limb its elbow or knee as its one vertex loop.
#include "autorig/core/types.h"

#include <vector>

namespace autorig {

struct LimbRootOptions {
    double step = 0.0025; ///< sampling step along the limb, slab width, bridged gap (unit box)
    /// The body starts where the surface from the limb's axis towards it reaches this many
    /// times as far as the limb's own half-thickness (measured away from the body) ...
    double depth_ratio = 3.0;
    /// ... and at least this much farther (unit box), so thin limbs need a real body.
    double min_gain = 0.03;
    /// The pivot lies this many arm half-thicknesses out from the armpit.
    double pivot_offset = 1.0;
    /// Roots nearer the hand than this fraction of the hand-to-parent path are refused ...
    double min_fraction = 0.4;
    /// ... and leg roots nearer the ankle than this fraction of the ankle-to-hips path.
    double min_fraction_leg = 0.6;
};

struct LimbRoot {
    int joint = -1;         ///< full-skeleton joint index (an upper arm or leg)
    Vec3 position{0, 0, 0}; ///< unit box, on the path through the chain to the parent
    bool leg = false;       ///< a leg's root (the crotch), else an arm's
};

/// Limb roots: joints whose parent is a fat branching joint (three or more children), that
/// have one child and a mirror partner, and either
///  - an arm: a template bone to the child within 45 degrees of horizontal; or
///  - a leg: a bone within 45 degrees of straight down, from the root joint with a child
///    bone within 45 degrees of straight up (a biped's hips; a quadruped's legs join a
///    horizontal body, a centaur's front legs a chest, and are left alone).
/// For each, walks the path from the chain's last joint of the same kind (the hand; the
/// ankle, not the toes) up the chain to the parent through `joints`, and measures at each
/// step, in a thin slab of the surface across the path (vertical for arms, horizontal for
/// legs), how far the surface runs from the axis towards the body (down for arms, towards
/// the parent's x for legs) without a gap. On the limb that is its half-thickness r (the
/// median over 10-50 % of the way); where three steps in a row reach
/// max(depth_ratio r, r + min_gain), the body starts. An arm's root is pivot_offset r back
/// out along the path, and for an arm that hangs more than 45 degrees below horizontal (its
/// path over 10-50 % of the way) at least r across the arm under the top of the surface
/// above it (the shoulder's; the armpit of a lowered arm is far below it); a leg's is there, moved to the middle of the
/// surface's chord along z (front to back) through it. Surface only, so open, hollow and many-piece meshes work. Roots
/// within min_fraction (legs: min_fraction_leg) of the path from its start, or with no body found, are left out. V  #V
/// by 3 unit-box positions (+Y up, facing +Z, the character's left at +X), F  #F by 3; templ: the skeleton in template
/// space (for directions); joints  #J by 3 unit-box positions (an embedding's). Deterministic; O(#F) per limb plus the
/// slab's triangles per step.
std::vector<LimbRoot> find_limb_roots(const Points& V, const Triangles& F, const Skeleton& templ, const Points& joints,
                                      const LimbRootOptions& options = {});

struct WristOptions {
    double step = 0.0025;       ///< sampling step along the forearm, slab width, bridged gap (unit box)
    double reach = 0.5;         ///< look this far past the hand-tip joint (fraction of elbow -> tip)
    double cap = 0.4;           ///< surface farther from the axis is ignored (fraction of elbow -> tip)
    double forearm_from = 0.3;  ///< the forearm's narrowest is sought from here (fraction of elbow -> wrist)
    double min_widening = 1.25; ///< the hand must be at least this much wider than that
    /// The wrist: the first sample past the narrowest whose size has risen this share of the
    /// way to the widest, near where the hand starts to widen (a larger share puts it on the
    /// palm of a hand that widens gradually).
    double fraction = 0.2;
};

/// A joint placed from the shape: a wrist, a head, a knee.
struct ShapeJoint {
    int joint = -1;         ///< full-skeleton joint index (a hand, a head, a lower leg)
    Vec3 position{0, 0, 0}; ///< unit box
};

/// Wrists of the arms whose roots are in `roots` (find_limb_roots; legs are skipped), for
/// chains root -> ... -> elbow -> wrist -> tip with one child each. The template's hand is
/// a fixed share of the arm, so the first pass puts the wrist wherever the arm's length
/// says; a long hand pushes it out onto the hand. The
/// shape shows it: along the axis from the elbow to the hand tip of `joints` (and `reach`
/// beyond, until the surface ends), the limb's size in a thin slab across the axis (the
/// longer of the surface's runs through the axis along two perpendicular directions, gaps
/// up to `step` bridged, runs clipped at 2 cap) falls to the forearm's narrowest (sought
/// from forearm_from of the way to the first-pass wrist up to half way from it to the tip)
/// and rises to the hand's widest beyond it. The wrist is the first sample past the
/// narrowest where the size has risen `fraction` of the way: where the hand starts. Arms
/// whose hand is not min_widening times wider (a mitten, a stump, a fist) are left out.
/// V  #V by 3 unit-box positions (+Y up), F  #F by 3; templ: the skeleton; joints  #J by 3
/// unit-box positions (a refined embedding). Deterministic; O(#V + #F) per arm plus the
/// slab's triangles per step.
std::vector<ShapeJoint> find_wrists(const Points& V, const Triangles& F, const Skeleton& templ, const Points& joints,
                                    const std::vector<LimbRoot>& roots, const WristOptions& options = {});

struct LoopOptions {
    double from = 0.3;     ///< the loop is sought from here ...
    double to = 0.7;       ///< ... to here along root -> end (around the template's share)
    double cap = 0.5;      ///< vertices farther from the axis are not the limb's (fraction of root -> end)
    int min_vertices = 3;  ///< a loop has at least this many distinct positions around the limb ...
    int max_vertices = 64; ///< ... and a window with more is a dense limb's
};

/// Elbows and knees of low-poly limbs: the modeller's one vertex loop between the limb's
/// root and its end. The template's elbow is a fixed share of shoulder -> wrist, and a
/// straight arm's surface shows no elbow (no corner, no narrowing that holds across
/// characters). A low-poly limb does: its only vertices between upper and lower part are
/// the loop where the modeller let it bend, and artists put the joint at the loop's
/// middle. For the limbs whose roots
/// are in `roots`, chains root -> middle -> end with one child each (an arm's shoulder ->
/// elbow -> wrist, a leg's hip -> knee -> ankle): of the distinct vertex positions within
/// cap of the axis from the root's position to the end (its entry in `ends`, else its
/// `joints` row), from `from` to `to` of the way along it, at most max_vertices, those
/// seen from the `joints` middle joint without crossing the surface (the limb's own: not
/// the other leg's loop at the same height, nor a torso loop beside a hanging arm's) must
/// be one loop: at least min_vertices of them, around the limb (no angular gap of half a
/// turn about the `joints` middle joint, which lies inside it; the axis can pass outside
/// the loop), spread along the axis by no more than their mean distance from their middle
/// (a loop at a bent elbow tilts by half the bend), with no other vertex within that
/// distance of it along the axis (bare limb on both sides). The joint is the loop's
/// middle: its mean position along the axis, the middle of its extent across. A dense
/// limb (vertices all along it) or a loop not around the limb (a pad on the elbow) is
/// left out.
/// V  #V by 3 unit-box positions, F  #F by 3 (only vertices of triangles count); templ:
/// the skeleton; joints  #J by 3 unit-box positions. Deterministic; O(#V log #V) per limb,
/// and, for windows of at most max_vertices, a BVH once (O(#F log #F)) and O(#F) per
/// window vertex.
std::vector<ShapeJoint> find_limb_loops(const Points& V, const Triangles& F, const Skeleton& templ,
                                        const Points& joints, const std::vector<LimbRoot>& roots,
                                        const std::vector<ShapeJoint>& ends, const LoopOptions& options = {});

struct KneeOptions {
    double step = 0.0025;      ///< sampling step along the leg, slab width, bridged gap (unit box)
    double from = 0.15;        ///< the centre line is taken from here ...
    double to = 0.9;           ///< ... to here along hip -> ankle (the crotch and the foot left out)
    double min_bend = 10.0;    ///< degrees: straighter legs are left to the template
    double max_residual = 0.3; ///< the two-segment fit's RMS over the straight line's, at most
};

/// Knees of the legs whose roots are in `roots` (find_limb_roots; arms are skipped), for
/// chains root -> knee -> ankle with one child each. A leg that stands bent shows its knee
/// as the corner of its centre line: in thin slabs across hip -> ankle of `joints` (from
/// `from` to `to` of the way), the middle of the surface's runs through the first pass's
/// leg (gaps up to `step` bridged), fitted by two segments meeting at one sample. The
/// knee is that sample when the segments bend by at least min_bend degrees and fit at
/// least 1 / max_residual times better than one straight line (a leg standing slightly
/// bent; a straight or lumpy leg, an armoured one, is left out).
/// V  #V by 3 unit-box positions, F  #F by 3; templ: the skeleton; joints  #J by 3
/// unit-box positions. Deterministic; O(#F) per leg plus the slab's triangles per step.
std::vector<ShapeJoint> find_knees(const Points& V, const Triangles& F, const Skeleton& templ, const Points& joints,
                                   const std::vector<LimbRoot>& roots, const KneeOptions& options = {});

struct HeadOptions {
    double step = 0.0025;       ///< sampling step up the neck, slab thickness, bridged gap (unit box)
    double reach = 0.0;         ///< look this far past the head-top joint (fraction of parent -> top); 0:
                                ///< a hat's brim above the top sphere is not the head's widest
    double cap = 0.4;           ///< surface farther from the axis is ignored (fraction of parent -> top)
    double neck_from = 0.3;     ///< the neck's narrowest is sought from here (fraction of parent -> head)
    double min_widening = 1.25; ///< the head must be at least this much wider than the neck
    /// The head joint: the first sample above the narrowest whose size has risen this share
    /// of the way to the widest. The skull base is above where the jaw leaves the neck,
    /// about half-way up the neck's rise into the head.
    double fraction = 0.5;
};

/// Head joints: template joints whose only child is a tip, whose parent -> tip bone is
/// within 25 degrees of straight up, and that are not part of a limb (a biped's head on
/// its neck; a quadruped's head points forward and is left alone). For each, the size
/// profile of the surface is taken in horizontal slabs (unit box +Y) up the vertical line
/// through the joint of `joints`, from the parent's height to the tip's and `reach`
/// beyond until the surface ends, exactly as find_wrists takes it along a forearm: it
/// falls to the neck's narrowest (sought from neck_from of the way from the parent to
/// the joint up to half way from the joint to the tip) and rises to the head's widest
/// above it. The head joint is where it has risen `fraction` of the way; heads not
/// min_widening times wider than the neck (a snake, a stump) are left out.
/// V  #V by 3 unit-box positions (+Y up), F  #F by 3; templ: the skeleton; joints  #J by 3
/// unit-box positions (a refined embedding). Deterministic; O(#V + #F) per head plus the
/// slab's triangles per step.
std::vector<ShapeJoint> find_heads(const Points& V, const Triangles& F, const Skeleton& templ, const Points& joints,
                                   const HeadOptions& options = {});

} // namespace autorig
