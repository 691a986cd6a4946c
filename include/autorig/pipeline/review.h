#pragma once
// Which rigs a person should look at: a score in [0, 1] and reasons to act on, from what the
// rig's own search and detections report (docs/review.md). A batch of hundreds of characters
// is checked by opening the flagged ones only.
#include "autorig/embed/embedding.h"
#include "autorig/prep/orient_mesh.h"

#include <string>
#include <vector>

namespace autorig {

/// One reason to look at a rig.
struct ReviewReason {
    std::string code;    ///< stable identifier ("search_gave_up", "limbs_share", ...; docs/review.md)
    std::string message; ///< what was seen and what to do, in the user's terms
    double severity = 0; ///< in (0, 1]: how strongly it points at a wrong rig
};

struct Review {
    bool needed = false;               ///< score <= ReviewOptions::flag_at
    double score = 1.0;                ///< in [0, 1]: the product of (1 - severity) over the reasons
    std::vector<ReviewReason> reasons; ///< most severe first
    double penalty_per_bone = 0;       ///< the embedding's weighted penalty per reduced bone (0: none searched)
};

struct ReviewOptions {
    /// A rig is flagged when its score is at or below this: one reason of severity 0.5 or
    /// more, or two weaker ones, flag it.
    double flag_at = 0.5;
    /// Weighted penalty per bone of the reduced skeleton above which the fit is called poor:
    /// twice what right rigs of the built-in templates reach on the training characters, well
    /// under what the worst wrong ones read.
    double max_penalty_per_bone = 0.4;
    /// A template chosen from the shape with a confidence below this is worth a look.
    double min_template_confidence = 0.25;
    /// An orientation detected with a confidence below this (but above the fall-back
    /// threshold) adds a weak reason.
    double min_orientation_confidence = 0.5;
};

/// What a rig run knows about how it placed its skeleton.
struct ReviewInput {
    /// The discrete embedding of the template (null for joints given with --joints or the
    /// automatic skeleton, which were not searched for).
    const Embedding* embedding = nullptr;
    /// The orientation the rig used (given or detected).
    OrientationReport orientation;
    bool template_detected = false; ///< chosen with --skeleton detect
    double template_confidence = 1; ///< choose_template's confidence (0 when it fell back)
};

/// The review of one rig from its search record: an incomplete search, penalty terms that a
/// right embedding keeps at zero (limbs through the same spheres, a zero-length bone, a chain
/// end short of an extremity, joints crowded in the graph), a penalty above what right rigs
/// reach, an unsure orientation or template. Deterministic; cheap (no geometry).
Review review_rig(const ReviewInput& input, const ReviewOptions& options = {});

} // namespace autorig
