#pragma once
// Choosing the built-in template from the shape (`--skeleton detect`): a character standing
// on two feet is rigged with the human template, one standing on three or more (four paws, or
// feet and a tail lying on the ground) with the quadruped's.
#include "autorig/core/types.h"

#include <string>
#include <vector>

namespace autorig {

struct TemplateChoiceOptions {
    /// Height of the ground slab whose surface is read, as a fraction of the height: low
    /// enough to leave out ankles and knees that come near each other, high enough to hold
    /// a foot lifted a little or a paw on tiptoe.
    double slab = 0.03;
    /// Surface within this fraction of the larger horizontal extent is one contact: enough to
    /// join the toes of one foot, not the two feet of a standing figure.
    double join = 0.03;
    /// A contact counts when it holds at least this share of the slab's area, so that a strap,
    /// a cape's hem or a heel's edge is not a foot.
    double min_share = 0.05;
    int samples = 20000; ///< area-weighted surface samples (fixed positions: deterministic)
};

struct TemplateCandidate {
    std::string name;
    double score = 0.0; ///< in [0, 1]; the candidates' scores sum to 1
};

struct TemplateChoice {
    std::string name;                          ///< the chosen template ("human" or "quadruped")
    double confidence = 0.0;                   ///< difference of the two best scores, in [0, 1]
    std::vector<TemplateCandidate> candidates; ///< best first
    int contacts = 0;                          ///< ground contacts counted
    std::vector<double> shares;                ///< every contact's share of the slab's area, largest first
};

/// Chooses a template for a character from where it touches the ground.
/// V  #V by 3 positions in canonical space (+Y up, +Z forward: Frame::to_canonical),
/// F  #F by 3 triangles (the repaired mesh, its ground pieces set aside).
/// The quadruped's score is the third largest contact's share over twice min_share (capped
/// at 1), the human's the rest: two feet give the human template, four paws the quadruped.
/// Precondition: F non-empty, V finite.
TemplateChoice choose_template(const Points& V, const Triangles& F, const TemplateChoiceOptions& options = {});

} // namespace autorig
