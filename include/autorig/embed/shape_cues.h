#pragma once
// The second pass of the embedding: joints the shape shows better than the template's
// proportions (limb roots, hips, wrists, elbows and knees, heads: limb_roots.h and
// shape_proportions.h) read off the refined first pass as pins, then the search again
// with those pins, under one policy for when the pins leave it no embedding.
#include "autorig/core/progress.h"
#include "autorig/core/types.h"
#include "autorig/embed/embedding.h"
#include "autorig/embed/refinement.h"
#include "autorig/embed/shape_proportions.h"
#include "autorig/field/discretize.h"

#include <cstddef>
#include <optional>
#include <vector>

namespace autorig {

/// What the shape shows of a first pass's joints, as pins for a second search.
struct ShapeCues {
    bool found = false; ///< a limb pair's roots, or the hips, were placed: a second search is due
    /// The template the second search embeds: limbs with pinned roots moved out (or in) to
    /// the roots' half-width, their chains with them, so the search scores them as the
    /// template's own.
    Skeleton templ;
    /// Every pin (unit box): the user's (EmbeddingOptions::pins, first), the limb roots', the
    /// hips' (pins[0, root_pins)), then wrists, elbows and knees, heads.
    std::vector<JointPin> pins;
    std::size_t root_pins = 0;
    std::vector<char> leg_pin; ///< per pin below root_pins: a leg root's or the hips' (else the user's or an arm's)
};

/// The cues of a first pass. U  #V by 3 unit-box positions, F  #F by 3, field: their
/// distance field, templ: the template the first pass embedded, joints: its refined joints
/// (#J by 3, unit box), first: its discrete embedding, bounds: U's box, eopt: its options
/// (the user's pins are never overridden). shape: what fit_template_to_shape measured when
/// templ is its result (hips pinned at the fitted height when a biped's first pass is off
/// by a quarter of crotch -> neck or more; a four-legged body's hips over its hind legs).
/// Returns found == false when no pair shows both roots and the hips need no pin (the
/// first pass stands). Phases are added to `times` as "limb_roots".
ShapeCues find_shape_cues(const Points& U, const Triangles& F, const DistanceField& field, const Skeleton& templ,
                          const Points& joints, const Embedding& first, const Eigen::AlignedBox3d& bounds,
                          const EmbeddingOptions& eopt, const ShapeProportions* shape = nullptr,
                          StageTimes* times = nullptr);

/// The second search and its refinement, with cues.pins on cues.templ: each pin set with
/// the nearest sphere per pin, then with any of the 8 nearest (pin_candidates); first
/// every pin, then the user's and the roots' (pins[0, root_pins)), then the user's and the
/// legs' roots and hips, then the arms'. A greedy completion counts only from the 8-sphere
/// searches with every pin or every root, and only when feasible (penalty <= max_penalty).
/// Precondition: cues.found, *embedding holds the first pass. Returns the refined joints
/// (#J by 3, unit box) with *embedding the search's; or nullopt, with *embedding unchanged
/// and a warning, when no set gives an embedding (the first pass stands).
std::optional<Points> pinned_search(const Discretization& disc, const ShapeCues& cues,
                                    const Eigen::AlignedBox3d& bounds, const EmbeddingOptions& eopt,
                                    const RefinementOptions& ropt, Embedding* embedding,
                                    const Progress* progress = nullptr, StageTimes* times = nullptr);

} // namespace autorig
