#include "autorig/embed/shape_cues.h"

#include "autorig/core/errors.h"
#include "autorig/embed/limb_roots.h"
#include "autorig/embed/refinement.h"

#include <algorithm>
#include <optional>

namespace autorig {

namespace {

// Hips of a first pass farther than this share of the measured crotch -> neck span from
// the fitted template's are pinned there.
constexpr double kHipsSlack = 0.25;

} // namespace

ShapeCues find_shape_cues(const Points& U, const Triangles& F, const DistanceField& field, const Skeleton& templ,
                          const Points& joints, const Embedding& first, const Eigen::AlignedBox3d& bounds,
                          const EmbeddingOptions& eopt, const ShapeProportions* shape, StageTimes* times) {
    ShapeCues cues;
    // The limb roots the shape shows (limb_roots.h), pinned when both limbs of a pair show
    // one and the user pinned neither: the arms then start where the
    // shoulders are (and the chest is found between them), the legs at the crotch. The
    // roots are read off the refined first pass, which is closer than the discrete one.
    std::vector<LimbRoot> roots;
    {
        ScopedTimer t(times, "limb_roots");
        roots = find_limb_roots(U, F, templ, joints);
    }
    const auto joint = [&](int j) -> const Joint& { return templ.joints[static_cast<std::size_t>(j)]; };
    const auto user_pinned = [&](int j) {
        return std::any_of(eopt.pins.begin(), eopt.pins.end(),
                           [&](const JointPin& p) { return p.joint == joint(j).name; });
    };
    // Found items (roots, wrists) whose joints are mirror partners, neither pinned by the
    // user: (left-or-lower index, partner) pairs in the order found.
    const auto mirror_pairs = [&](const auto& items) {
        std::vector<std::pair<std::size_t, std::size_t>> out;
        for (std::size_t a = 0; a < items.size(); ++a) {
            const int m = joint(items[a].joint).symmetric;
            if (m < items[a].joint || user_pinned(items[a].joint) || user_pinned(m)) continue;
            for (std::size_t b = 0; b < items.size(); ++b)
                if (items[b].joint == m) out.emplace_back(a, b);
        }
        return out;
    };
    // Pairs with both roots found; positions stepped inside (a root on a hollow or open
    // shell can lie just outside, and refinement keeps pinned joints where they are).
    struct Pair {
        const LimbRoot* side[2];
        Vec3 at[2];
    };
    std::vector<Pair> pairs;
    for (const auto& [a, b] : mirror_pairs(roots))
        pairs.push_back({{&roots[a], &roots[b]},
                         {step_inside(field, roots[a].position, 0.0, 1e-3, 32),
                          step_inside(field, roots[b].position, 0.0, 1e-3, 32)}});
    // The root's (hips') height from a template fitted to the measured crotch, a fraction of
    // the character's height: in a short body the largest spheres, and the roots found,
    // sit high above where the legs join.
    // Only a gross misplacement is corrected (hips a quarter of the torso or more off): a
    // pin in the narrow pelvis just above the crotch can over-constrain the legs' search,
    // and a small offset is the refinement's to settle.
    const double hips_level = bounds.min().y() + joint(0).position.y() * bounds.sizes().y();
    const bool hips_from_shape =
        shape && shape->applied && shape->crotch_found && !user_pinned(0) &&
        std::abs(joints(0, 1) - hips_level) > kHipsSlack * (shape->neck - shape->crotch) * bounds.sizes().y();
    // Four legs: the hips over the hind legs measured (shape_proportions.h), at the
    // template's offset along z from those legs' knees and hocks; height and side from the
    // first pass. The discrete hips otherwise sit in the largest spheres, which can be
    // anywhere in a long body. The chest is left alone: a stride swings the front legs.
    const auto template_scale = [&]() {
        const Points& scaled = first.template_positions;
        Eigen::Index far = 0;
        scaled.rowwise().norm().maxCoeff(&far);
        const double tnorm = joint(static_cast<int>(far)).position.norm();
        return tnorm > 0.0 ? scaled.row(far).norm() / tnorm : 1.0;
    };
    std::vector<JointPin> body_pins;
    if (shape && shape->legs_found && !user_pinned(0)) {
        const int knee = templ.find("leftHindLowerLeg"), hock = templ.find("leftHindFoot");
        if (knee >= 0 && hock >= 0) {
            const double legs_z = 0.5 * (joint(knee).position.z() + joint(hock).position.z());
            const Vec3 at(joints(0, 0), joints(0, 1),
                          shape->hind_z + (joint(0).position.z() - legs_z) * template_scale());
            body_pins.push_back({joint(0).name, step_inside(field, at, 0.0, 1e-3, 32)});
        }
    }
    if (pairs.empty() && !hips_from_shape && body_pins.empty()) return cues;

    // The template's limbs moved out (or in) to the roots' half-width, their chains with
    // them: the search then scores the pinned limbs as the template's own, not as bones
    // too long or too short, and needs far fewer expansions.
    const double scale = template_scale();
    Skeleton wide = templ;
    std::vector<JointPin> pins = eopt.pins;         // the user's first
    std::vector<char> leg_pin(eopt.pins.size(), 0); // per pin: a leg root's or the hips'
    for (const Pair& pr : pairs) {
        const double half = 0.5 * std::abs(pr.at[0].x() - pr.at[1].x()) / scale;
        for (int s = 0; s < 2; ++s) {
            const int j = pr.side[s]->joint;
            pins.push_back({joint(j).name, pr.at[s]});
            leg_pin.push_back(pr.side[s]->leg);
            const double dx = (joint(j).position.x() >= 0 ? half : -half) - joint(j).position.x();
            std::vector<char> below(templ.joints.size(), 0); // j and its descendants (parents come first)
            below[static_cast<std::size_t>(j)] = 1;
            for (std::size_t k = 0; k < templ.joints.size(); ++k) {
                const int parent = templ.joints[k].parent;
                if (parent >= 0 && below[static_cast<std::size_t>(parent)]) below[k] = 1;
                if (below[k]) wide.joints[k].position.x() += dx;
            }
        }
    }
    // Leg roots also say where the hips are: between them, the template's height above
    // (the discrete hips otherwise sit in the largest spheres, which may be anywhere in
    // the belly), unless pinned already (by the user, or for another pair of legs).
    for (const Pair& pr : pairs) {
        const int parent = joint(pr.side[0]->joint).parent;
        if (!pr.side[0]->leg ||
            std::any_of(pins.begin(), pins.end(), [&](const JointPin& p) { return p.joint == joint(parent).name; }))
            continue;
        const Vec3 mid = 0.5 * (pr.at[0] + pr.at[1]);
        const Vec3 tmid = 0.5 * (joint(pr.side[0]->joint).position + joint(pr.side[1]->joint).position);
        Vec3 at = mid + (joint(parent).position - tmid) * scale;
        if (hips_from_shape && parent == 0) at.y() = hips_level;
        pins.push_back({joint(parent).name, step_inside(field, at, 0.0, 1e-3, 32)});
        leg_pin.push_back(1);
    }
    if (hips_from_shape &&
        std::none_of(pins.begin(), pins.end(), [&](const JointPin& p) { return p.joint == joint(0).name; })) {
        const Vec3 at(joints(0, 0), hips_level, joints(0, 2));
        pins.push_back({joint(0).name, step_inside(field, at, 0.0, 1e-3, 32)});
        leg_pin.push_back(1);
    }
    for (const JointPin& bp : body_pins)
        if (std::none_of(pins.begin(), pins.end(), [&](const JointPin& p) { return p.joint == bp.joint; })) {
            pins.push_back(bp);
            leg_pin.push_back(1);
        }
    const std::size_t root_pins = pins.size(); // the user's, the roots', the hips'
    // Wrists where the hands widen (limb_roots.h), for arms whose roots are pinned, when
    // both wrists of a pair show one and the user pinned neither. They are read off the
    // first pass; the elbow then follows at the template's share of shoulder -> wrist.
    const auto pinned_roots = [&](bool legs) { // each at its pin (stepped inside)
        std::vector<LimbRoot> out;
        for (const Pair& pr : pairs)
            if (pr.side[0]->leg == legs)
                for (int s = 0; s < 2; ++s) out.push_back({pr.side[s]->joint, pr.at[s], pr.side[s]->leg});
        return out;
    };
    const std::vector<LimbRoot> arm_roots = pinned_roots(false);
    std::vector<ShapeJoint> wrists;
    if (!arm_roots.empty()) {
        ScopedTimer t(times, "limb_roots");
        wrists = find_wrists(U, F, templ, joints, arm_roots);
    }
    // A found position stepped inside the field, or nothing when it cannot be (a wrist
    // between two pieces of a shell may stay out).
    const auto inside = [&](const Vec3& at) -> std::optional<Vec3> {
        const Vec3 p = step_inside(field, at, 0.0, 1e-3, 32);
        if (field.distance(p) >= 0.0) return std::nullopt;
        return p;
    };
    // Both of a mirror pair pinned, or neither.
    const auto pin_pairs = [&](const std::vector<ShapeJoint>& found) {
        for (const auto& [a, b] : mirror_pairs(found)) {
            const std::optional<Vec3> pa = inside(found[a].position), pb = inside(found[b].position);
            if (!pa || !pb) continue;
            pins.push_back({joint(found[a].joint).name, *pa});
            pins.push_back({joint(found[b].joint).name, *pb});
        }
    };
    pin_pairs(wrists);
    // Low-poly limbs' elbows and knees at their one vertex loop (limb_roots.h), the axis
    // from the pinned root; otherwise the elbow follows at the template's share of
    // shoulder -> wrist.
    if (!arm_roots.empty()) {
        ScopedTimer t(times, "limb_roots");
        pin_pairs(find_limb_loops(U, F, templ, joints, arm_roots, wrists));
    }
    // Knees at the corner of a bent leg's centre line (limb_roots.h), for legs whose roots
    // are pinned, when both knees of a pair show one and the user pinned neither.
    const std::vector<LimbRoot> leg_roots = pinned_roots(true);
    std::vector<ShapeJoint> knees;
    if (!leg_roots.empty()) {
        ScopedTimer t(times, "limb_roots");
        knees = find_knees(U, F, templ, joints, leg_roots);
    }
    pin_pairs(knees);
    // A straight low-poly leg shows no corner; its knee loop, if it has one. The corner
    // fit goes first: on bent legs it beats the loop's middle (docs/limb-roots.md "Elbows
    // and knees of low-poly limbs").
    std::vector<LimbRoot> straight;
    for (const LimbRoot& r : leg_roots)
        if (std::none_of(knees.begin(), knees.end(),
                         [&](const ShapeJoint& k) { return joint(k.joint).parent == r.joint; }))
            straight.push_back(r);
    if (!straight.empty()) {
        ScopedTimer t(times, "limb_roots");
        pin_pairs(find_limb_loops(U, F, templ, joints, straight, {}));
    }
    // Heads where the neck has widened into them (limb_roots.h), read off the first pass
    // likewise; the template head otherwise sits at a share of the path to the head-top
    // joint, which ends at the top sphere's centre, and falls in the neck, below where
    // artists put the head joint.
    std::vector<ShapeJoint> heads;
    {
        ScopedTimer t(times, "limb_roots");
        heads = find_heads(U, F, templ, joints);
    }
    for (const ShapeJoint& h : heads) {
        if (user_pinned(h.joint)) continue;
        // Side to side, midway between the shoulders: the first pass's head can lean to one
        // side, and the profile's axis goes through it.
        Vec3 at = h.position;
        for (const Pair& pr : pairs)
            if (!pr.side[0]->leg) at.x() = 0.5 * (pr.at[0].x() + pr.at[1].x());
        if (const std::optional<Vec3> p = inside(at)) pins.push_back({joint(h.joint).name, *p});
    }
    cues.templ = std::move(wide);
    cues.pins = std::move(pins);
    cues.root_pins = root_pins;
    cues.leg_pin = std::move(leg_pin);
    cues.found = true;
    return cues;
}

std::optional<Points> pinned_search(const Discretization& disc, const ShapeCues& cues,
                                    const Eigen::AlignedBox3d& bounds, const EmbeddingOptions& eopt,
                                    const RefinementOptions& ropt, Embedding* embedding, const Progress* progress,
                                    StageTimes* times) {
    // The second search with every pin. Pins can leave no embedding the search reaches
    // within its budget (a slightly poorer first pass moves the roots read off it), or
    // none at all: a pinned joint takes the sphere nearest its pin, and when every path
    // from there leaves through a thin sphere that another bone's path takes, everything
    // is pruned. So each pin set is tried with the nearest sphere, then with any of the 8
    // nearest; first with every pin, then with the user's and the roots' only, then with
    // the user's and the legs' roots and hips only, then the arms' (an arm root read off a
    // poor first pass can leave its arm no direction the template allows); failing all,
    // the first pass stands, an optimal embedding of its own problem. A greedy completion
    // is kept only from the 8-sphere searches with every pin or every root, and only when
    // feasible (penalty within max_penalty): there it beats the first pass, while through
    // single nearest spheres, or with one limb group's pins, it can put two joints on one
    // sphere or a joint far off. A discarded search's warnings are not passed on.
    const Embedding first = *embedding;
    HeldLog log(progress);
    EmbeddingOptions again = eopt;
    const Skeleton& wide = cues.templ;
    const std::vector<JointPin>& all_pins = cues.pins;
    const std::size_t root_pins = cues.root_pins;
    const std::vector<char>& leg_pin = cues.leg_pin;
    std::vector<std::vector<JointPin>> pin_sets{all_pins};
    if (all_pins.size() > root_pins)
        pin_sets.emplace_back(all_pins.begin(), all_pins.begin() + std::ptrdiff_t(root_pins));
    const std::size_t whole_sets = pin_sets.size(); // every pin, every root; then one limb group each
    for (const char legs : {1, 0}) {
        std::vector<JointPin> set(eopt.pins);
        for (std::size_t k = eopt.pins.size(); k < root_pins; ++k)
            if (leg_pin[k] == legs) set.push_back(all_pins[k]);
        if (set.size() > eopt.pins.size() && set.size() < root_pins) pin_sets.push_back(std::move(set));
    }
    for (std::size_t attempt = 0; attempt < 2 * pin_sets.size(); ++attempt) {
        // Odd: each pinned joint may take any of the 8 spheres nearest its pin
        // (EmbeddingOptions::pin_candidates).
        again.pins = pin_sets[attempt / 2];
        again.pin_candidates = attempt % 2 == 0 ? eopt.pin_candidates : 8;
        log.held.clear();
        try {
            ScopedTimer t(times, "embedding");
            *embedding = embed_skeleton(disc, wide, bounds, again, &log.quiet);
        } catch (const RigError&) { // every embedding pruned with these pins
            check_cancel(progress);
            continue;
        }
        check_cancel(progress);
        const bool greedy = embedding->bound_weight == 0.0 && first.bound_weight != 0.0;
        const bool whole = attempt / 2 < whole_sets;
        if (greedy && !(whole && again.pin_candidates > 1 && embedding->penalty <= again.max_penalty)) continue;
        log.pass_on(progress);
        if (again.pins.size() < all_pins.size()) {
            std::string left;
            for (const JointPin& p : all_pins)
                if (std::none_of(again.pins.begin(), again.pins.end(),
                                 [&](const JointPin& q) { return q.joint == p.joint; }))
                    left += (left.empty() ? "" : ", ") + p.joint;
            log_info(progress, "joints placed by the template rather than from the shape: " + left +
                                   " (the search with every joint the shape shows pinned found no embedding within "
                                   "its budget)");
        }
        ScopedTimer t(times, "refinement");
        return refine_embedding(disc, wide, *embedding, ropt, progress);
    }
    log_warning(progress, "the shoulders and hips seen in the shape could not be used, so the limbs are where the "
                          "template alone put them: check the arms and legs, and pin a hand or foot with --pin if one "
                          "is wrong (the second search, with the limb roots pinned, found no embedding within its "
                          "budget)");
    *embedding = first;
    return std::nullopt;
}

} // namespace autorig
