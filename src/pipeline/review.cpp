#include "autorig/pipeline/review.h"

#include <algorithm>
#include <cstdio>

namespace autorig {

namespace {

std::string fixed(double v, int digits = 2) {
    char b[32];
    std::snprintf(b, sizeof b, "%.*f", digits, v);
    return b;
}

} // namespace

Review review_rig(const ReviewInput& in, const ReviewOptions& o) {
    Review r;
    auto add = [&r](const char* code, double severity, std::string message) {
        r.reasons.push_back({code, std::move(message), severity});
    };
    if (const Embedding* e = in.embedding) {
        if (e->bound_weight == 0.0)
            add("search_gave_up", 0.8,
                "the skeleton search gave up and finished the rig by guesswork: limbs may be in the wrong "
                "place; pin a hand or foot with --pin, or try another template with -s");
        else if (e->bound_weight > 1.0)
            add("search_approximate", 0.6,
                "the skeleton search ran out of time and settled for a placement up to " + fixed(e->bound_weight, 0) +
                    " times worse than the best: check the limbs; pinning a hand or foot with --pin "
                    "narrows the search");
        // Terms a right embedding keeps at zero: each names a way the skeleton went astray.
        const PenaltyVector& t = e->terms;
        if (t[kVertexSharing] > 0)
            add("limbs_share", 0.6,
                "two limbs of the skeleton run through the same part of the body (one folded into "
                "another, or both in one leg): check the arms and legs; pin the misplaced limb's end with --pin");
        if (t[kZeroLength] > 0)
            add("bone_collapsed", 0.7,
                "a bone of the template found no room in the body and has no length: the shape has no "
                "part for it; try another template with -s, or pin its joints with --pin");
        if (t[kExtremity] > 0)
            add("end_short_of_tip", 0.6,
                "a hand, foot, head or tail stops short of the end of the limb it is in: that limb is "
                "probably in the wrong part of the body; pin its end with --pin");
        if (t[kShortDistance] > 0)
            add("joints_crowded", 0.6,
                "joints that are far apart in the skeleton lie next to each other in the body (a limb "
                "rooted in the wrong place or bent back on itself): check the limbs' roots");
        const std::size_t bones = e->reduced.joint.empty() ? 0 : e->reduced.joint.size() - 1;
        if (bones > 0) {
            const double per_bone = e->penalty / static_cast<double>(bones);
            r.penalty_per_bone = per_bone;
            if (per_bone > o.max_penalty_per_bone)
                add("poor_fit", std::min(1.0, 0.5 + 0.5 * (per_bone - o.max_penalty_per_bone) / o.max_penalty_per_bone),
                    "the skeleton fits this shape poorly (penalty " + fixed(per_bone) +
                        " per bone; right rigs stay under " + fixed(o.max_penalty_per_bone) +
                        "): check the rig; another template (-s) may fit better");
        }
    }
    const OrientationReport& orient = in.orientation;
    if (orient.detected && orient.fell_back)
        add("orientation_unsure", 0.6,
            "the character's up and forward axes were not clear (confidence " + fixed(orient.confidence) +
                "), so +Y up and +Z forward were assumed: give --up and --forward");
    else if (orient.detected && orient.confidence < o.min_orientation_confidence)
        add("orientation_weak", 0.3,
            "the character's up and forward axes were found with low confidence (" + fixed(orient.confidence) +
                "): if the rig lies on its side or faces backwards, give --up and --forward");
    if (in.template_detected && in.template_confidence <= 0.0)
        add("template_fallback", 0.6,
            "the template chosen from the shape did not fit and the other one was used: check the rig, or "
            "choose a template with -s");
    else if (in.template_detected && in.template_confidence < o.min_template_confidence)
        add("template_unsure", 0.3,
            "the template was chosen from the shape with low confidence (" + fixed(in.template_confidence) +
                "): if the character stands on four legs or two, choose with -s quadruped or -s human");

    std::stable_sort(r.reasons.begin(), r.reasons.end(),
                     [](const ReviewReason& a, const ReviewReason& b) { return a.severity > b.severity; });
    for (const ReviewReason& k : r.reasons) r.score *= 1.0 - k.severity;
    r.needed = r.score <= o.flag_at;
    return r;
}

} // namespace autorig
