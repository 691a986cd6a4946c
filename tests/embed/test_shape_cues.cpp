// The second pass's cues (find_shape_cues) and its search (pinned_search) on a shared character.
#include "autorig/embed/embedding.h"
#include "autorig/embed/refinement.h"
#include "autorig/embed/shape_cues.h"
#include "autorig/embed/templates.h"
#include "autorig/field/discretize.h"
#include "autorig/pipeline/prepare_mesh.h"
#include "test_util.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <string>

using namespace autorig;

namespace {

const JointPin* pin_of(const std::vector<JointPin>& pins, const std::string& joint) {
    const auto it = std::find_if(pins.begin(), pins.end(), [&](const JointPin& p) { return p.joint == joint; });
    return it == pins.end() ? nullptr : &*it;
}

} // namespace

TEST_CASE("shape cues: a human's limb roots and hips become pins, the user's kept first, and the search holds them") {
    if (!test::require_shared("characters")) return;
    PrepareOptions po;
    po.up = Axis::PosY;
    po.forward = Axis::PosZ;
    const PreparedMesh prepared = prepare_mesh(test::shared_data("characters/cesiumman.obj"), po);
    const RepairedMesh& mesh = prepared.repaired;
    const Points U = prepared.frame.to_unit(mesh.V);
    const Discretization disc = discretize(U, mesh.F);
    const Eigen::AlignedBox3d bounds(U.colwise().minCoeff().transpose(), U.colwise().maxCoeff().transpose());
    const Skeleton templ = template_skeleton("human");

    for (const bool user : {false, true}) {
        INFO((user ? "with" : "without") << " a user's pin on the left hand");
        EmbeddingOptions eopt;
        Embedding first = embed_skeleton(disc, templ, bounds, eopt);
        Points joints = refine_embedding(disc, templ, first, RefinementOptions{});
        const int hand = templ.find("leftHand");
        if (user) {
            // The first pass's hand, a little in: a pin the cues must leave alone.
            eopt.pins.push_back({"leftHand", joints.row(hand).transpose()});
            first = embed_skeleton(disc, templ, bounds, eopt);
            joints = refine_embedding(disc, templ, first, RefinementOptions{});
        }
        const ShapeCues cues = find_shape_cues(U, mesh.F, disc.field, templ, joints, first, bounds, eopt);
        REQUIRE(cues.found);
        REQUIRE(cues.root_pins <= cues.pins.size());
        CHECK(cues.leg_pin.size() == cues.root_pins);
        CHECK(cues.templ.joints.size() == templ.joints.size());
        // The user's pins first and unchanged, and no second pin for the same joint.
        for (std::size_t k = 0; k < eopt.pins.size(); ++k) {
            CHECK(cues.pins[k].joint == eopt.pins[k].joint);
            CHECK(cues.pins[k].position == eopt.pins[k].position);
            CHECK(cues.leg_pin[k] == 0);
        }
        for (const JointPin& p : cues.pins)
            CHECK(std::count_if(cues.pins.begin(), cues.pins.end(),
                                [&](const JointPin& q) { return q.joint == p.joint; }) == 1);
        // Both arm and both leg roots and the hips, among the root pins; legs and hips marked.
        for (const char* j : {"leftUpperArm", "rightUpperArm", "leftUpperLeg", "rightUpperLeg", "hips"}) {
            INFO(j);
            const JointPin* p = pin_of(cues.pins, j);
            REQUIRE(p);
            const std::size_t k = static_cast<std::size_t>(p - cues.pins.data());
            CHECK(k < cues.root_pins);
            CHECK(bool(cues.leg_pin[k]) == (std::string(j).find("Arm") == std::string::npos));
            CHECK(disc.field.distance(p->position) < 0.0); // stepped inside
        }
        // The moved template keeps each joint's height and depth: only limbs move out or in.
        for (std::size_t j = 0; j < templ.joints.size(); ++j) {
            CHECK(cues.templ.joints[j].position.y() == templ.joints[j].position.y());
            CHECK(cues.templ.joints[j].position.z() == templ.joints[j].position.z());
        }
        // The search with every pin embeds, and refinement keeps the pinned roots near their pins.
        Embedding embedding = first;
        const std::optional<Points> again =
            pinned_search(disc, cues, bounds, eopt, RefinementOptions{}, &embedding, nullptr, nullptr);
        REQUIRE(again);
        REQUIRE(again->rows() == static_cast<Eigen::Index>(templ.joints.size()));
        for (std::size_t k = 0; k < cues.root_pins; ++k) {
            const int j = templ.find(cues.pins[k].joint);
            INFO(cues.pins[k].joint);
            CHECK((Vec3(again->row(j).transpose()) - cues.pins[k].position).norm() < 0.02);
        }
    }
}
