// Rig quality does not depend on how a character was authored: each shared character,
// rotated to Z-up and to face -Z and +X, is found by auto orientation and embeds as
// well as upright (issue 8: within 0.02 of the height on mean joint error); and each
// human character re-posed through its artist's own skin embeds near the posed joints.
#include "test_util.h"

#include "autorig/core/skeleton.h"
#include "autorig/embed/templates.h"
#include "autorig/field/discretize.h"
#include "autorig/pipeline/pipeline.h"
#include "autorig/prep/normalize.h"
#include "autorig/prep/repair.h"
#include "autorig/tools/eval.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <map>
#include <string>

using namespace autorig;
using autorig::test::require_shared;
using autorig::test::shared_data;

namespace {

struct Run {
    double mean_error = 0.0; // over mapped joints, / height
    double max_error = 0.0;
    std::string worst; // the joint with max_error
    OrientationReport orientation;
};

// Embeds `V` (the reference mesh authored with `up`/`forward`) with auto orientation and
// scores the joints, rotated back into the reference frame, against the artist's.
Run embed_and_score(const Reference& ref, Axis up, Axis forward) {
    const Eigen::Matrix3d R = orientation_rotation(up, forward); // authored -> canonical (= reference)
    Mesh mesh = ref.mesh;
    mesh.V = ref.mesh.V * R; // reference -> authored, row-wise
    const RepairedMesh rm = repair(mesh);
    Run run;
    run.orientation = resolve_orientation(rm.V, rm.F);
    NormalizeOptions no;
    no.up = run.orientation.up;
    no.forward = run.orientation.forward;
    const Frame frame = normalize(rm.V, no);
    const EmbedResult er = embed_repaired(rm, frame, template_skeleton(ref.template_name), {}, 0);
    const double height = reference_height(ref);
    double sum = 0;
    int count = 0;
    for (const auto& [tj, aj] : ref.joint_map) {
        if (aj.empty()) continue;
        const int r = er.skeleton.find(tj), a = ref.artist_joint(tj);
        REQUIRE(r >= 0);
        REQUIRE(a >= 0);
        const Vec3 back = R * er.skeleton.joints[r].position; // authored -> reference
        const double e = (back - ref.skeleton.joints[a].position).norm() / height;
        sum += e;
        if (e > run.max_error) run.max_error = e, run.worst = tj;
        ++count;
    }
    run.mean_error = count ? sum / count : 0.0;
    return run;
}

// The reference re-posed through its artist's own skin: each artist joint in `turn` is
// rotated about its rest position, its descendants following; vertices move by linear
// blend skinning with the artist's weights, joints with their parents (bench/repose.py
// does the same for the bench tables).
Reference posed(const Reference& ref, const std::map<int, Eigen::Matrix3d>& turn) {
    const auto& J = ref.skeleton.joints;
    std::vector<Eigen::Affine3d> G(J.size());
    for (std::size_t j = 0; j < J.size(); ++j) {
        const Vec3 p = J[j].position;
        const auto it = turn.find(static_cast<int>(j));
        const Eigen::Matrix3d R = it == turn.end() ? Eigen::Matrix3d::Identity() : it->second;
        const Eigen::Affine3d local = Eigen::Translation3d(p) * Eigen::Affine3d(R) * Eigen::Translation3d(-p);
        G[j] = J[j].parent < 0 ? local : G[static_cast<std::size_t>(J[j].parent)] * local;
    }
    Reference out = ref;
    for (std::size_t j = 0; j < J.size(); ++j) out.skeleton.joints[j].position = G[j] * J[j].position;
    const Eigen::Index n = ref.mesh.V.rows();
    Points acc = Points::Zero(n, 3);
    Eigen::VectorXd total = Eigen::VectorXd::Zero(n);
    for (Eigen::Index k = 0; k < ref.weights.outerSize(); ++k)
        for (Weights::InnerIterator it(ref.weights, k); it; ++it) {
            const Eigen::Index v = it.row();
            const Vec3 rest = ref.mesh.V.row(v).transpose();
            acc.row(v) += it.value() * (G[static_cast<std::size_t>(it.col())] * rest).transpose();
            total[v] += it.value();
        }
    for (Eigen::Index v = 0; v < n; ++v)
        if (total[v] > 0.0) out.mesh.V.row(v) = acc.row(v) / total[v];
    return out;
}

// Rotations turning both limbs of a pair about their roots: the bone from `root` to `next`
// (template joints, "left"/"right" prefixed; the artist joints the map names) turns by
// `degrees` toward `target(side)`.
template <class Target>
std::map<int, Eigen::Matrix3d> turn_pair(const Reference& ref, const std::string& root, const std::string& next,
                                         double degrees, Target target) {
    std::map<int, Eigen::Matrix3d> turn;
    for (const std::string side : {"left", "right"}) {
        const int a = ref.artist_joint(side + root), b = ref.artist_joint(side + next);
        REQUIRE(a >= 0);
        REQUIRE(b >= 0);
        const Vec3 bone = ref.skeleton.joints[b].position - ref.skeleton.joints[a].position;
        const Vec3 axis = bone.cross(target(side)).normalized();
        turn[a] = Eigen::AngleAxisd(degrees * M_PI / 180.0, axis).toRotationMatrix();
    }
    return turn;
}

} // namespace

TEST_CASE("rotated characters are found by auto orientation and embed as well as upright") {
    if (!require_shared("characters")) return;
    const std::pair<Axis, Axis> frames[] = {
        {Axis::PosZ, Axis::NegY}, {Axis::PosY, Axis::NegZ}, {Axis::PosY, Axis::PosX}};
    for (const char* name : {"cesiumman", "brainstem", "riggedfigure", "fox"}) {
        const Reference ref = load_reference(shared_data(std::string("characters/") + name));
        const Run upright = embed_and_score(ref, Axis::PosY, Axis::PosZ);
        INFO(name << " upright: mean joint error " << upright.mean_error);
        CHECK(upright.orientation.up == Axis::PosY);
        CHECK(upright.orientation.forward == Axis::PosZ);
        for (const auto& [up, forward] : frames) {
            const Run r = embed_and_score(ref, up, forward);
            INFO("authored with up " << to_string(up) << ", facing " << to_string(forward) << ": found up "
                                     << to_string(r.orientation.up) << ", forward " << to_string(r.orientation.forward)
                                     << ", mean error " << r.mean_error);
            CHECK(r.orientation.up == up);
            CHECK(r.orientation.forward == forward);
            CHECK_FALSE(r.orientation.fell_back);
            CHECK(std::abs(r.mean_error - upright.mean_error) <= 0.02);
        }
    }
}

TEST_CASE("human characters re-posed through their artists' skins embed near the posed joints") {
    if (!require_shared("characters")) return;
    // Arms raised and lowered 20 degrees, legs 10 degrees apart: CesiumMan and RiggedFigure
    // (A-pose) stay within 0.025 of their height on mean joint error (upright 0.013-0.014;
    // measured 0.013-0.017). Lowered 40 degrees (67 below horizontal, nearly at the sides)
    // their armpits are far under their shoulders and the arm roots were found there
    // (upper arms 0.104 and 0.107 off) until a hanging arm's root was also held one
    // half-thickness under the shoulder's top (0.053 and 0.076). BrainStem (T-pose, 391 plates) is the hard one: with
    // its legs 10 degrees apart the arm roots read off its first pass leave an arm no allowed direction and every
    // pinned search failed (0.080, first pass kept) until the legs' pins were tried alone (0.037). Its other poses
    // swing with round-off as its own file does (docs/quality.md), so they are not scored here.
    const Vec3 up(0, 1, 0);
    for (const char* name : {"cesiumman", "riggedfigure", "brainstem"}) {
        const Reference ref = load_reference(shared_data(std::string("characters/") + name));
        const Vec3 left = (ref.skeleton.joints[ref.artist_joint("leftUpperLeg")].position -
                           ref.skeleton.joints[ref.artist_joint("rightUpperLeg")].position)
                              .normalized();
        const auto outward = [&](const std::string& side) -> Vec3 { return side == "left" ? left : Vec3(-left); };
        const auto upward = [&](const std::string&) { return up; };
        std::vector<std::pair<std::string, std::map<int, Eigen::Matrix3d>>> poses;
        const bool brainstem = std::string(name) == "brainstem";
        if (!brainstem) {
            poses.emplace_back("arms up 20", turn_pair(ref, "UpperArm", "LowerArm", 20.0, upward));
            poses.emplace_back("arms down 20", turn_pair(ref, "UpperArm", "LowerArm", -20.0, upward));
            poses.emplace_back("arms down 40", turn_pair(ref, "UpperArm", "LowerArm", -40.0, upward));
        }
        poses.emplace_back("legs apart 10", turn_pair(ref, "UpperLeg", "LowerLeg", 10.0, outward));
        for (const auto& [pose, turn] : poses) {
            const Reference p = posed(ref, turn);
            const Run r = embed_and_score(p, Axis::PosY, Axis::PosZ);
            INFO(name << ", " << pose << ": found up " << to_string(r.orientation.up) << ", forward "
                      << to_string(r.orientation.forward) << ", mean joint error " << r.mean_error << ", max "
                      << r.max_error << " (" << r.worst << ")");
            CHECK(r.orientation.up == Axis::PosY);
            CHECK(r.orientation.forward == Axis::PosZ);
            const bool low = pose == "arms down 40";
            CHECK(r.mean_error <= (brainstem ? 0.05 : low ? 0.03 : 0.025));
            CHECK(r.max_error <= (low ? 0.09 : 0.10));
        }
    }
}

TEST_CASE("BrainStem with its arms raised 10 degrees keeps its right arm: the plates that come apart are linked") {
    if (!require_shared("characters")) return;
    // Raised through the artist's skin, the right arm's plates part at the shoulder by more
    // than a bridge spans (0.047 of the box between sphere surfaces): the arm, gun and all
    // (4% of the body's volume), was a separate component and the skeleton's right arm
    // went into the chest (forearm 0.37 of the height off).
    const Reference ref = load_reference(shared_data("characters/brainstem"));
    const Reference p =
        posed(ref, turn_pair(ref, "UpperArm", "LowerArm", 10.0, [](const std::string&) { return Vec3(0, 1, 0); }));
    const RepairedMesh rm = repair(p.mesh);
    const Frame frame = normalize(rm.V);
    const Points U = frame.to_unit(rm.V);
    const Discretization d = discretize(U, rm.F);
    CHECK(d.report.links >= 1);
    CHECK(d.report.main_spheres >= 0.95 * d.report.spheres);
    Eigen::AlignedBox3d mesh_box(U.colwise().minCoeff().transpose(), U.colwise().maxCoeff().transpose());
    Eigen::AlignedBox3d main_box;
    for (int i = 0; i < d.graph.centers.rows(); ++i)
        if (d.graph.component[i] == 0) main_box.extend(Vec3(d.graph.centers.row(i).transpose()));
    CHECK(main_box.sizes().x() > 0.8 * mesh_box.sizes().x());
    DiscretizeOptions off;
    off.graph.detached_volume = 0.0;
    const Discretization o = discretize(U, rm.F, off);
    CHECK(o.report.main_spheres < 0.95 * o.report.spheres); // the arm apart without the links
}

TEST_CASE("the Fox with its front legs swung forward is still found facing forward and embeds as at rest") {
    if (!require_shared("characters")) return;
    // Swung 20 degrees forward (a stride), the front paws leave the lowest slab: the toes
    // cue then read the hind paws against the front ones (-0.22 of the length), and at the
    // upright weight it outvoted the head end (0.43 of the height higher): the Fox was
    // "found" facing -Z with confidence 0.95 and rigged back to front (mean error 0.72).
    const Reference ref = load_reference(shared_data("characters/fox"));
    const Run rest = embed_and_score(ref, Axis::PosY, Axis::PosZ);
    const Reference p = posed(
        ref, turn_pair(ref, "FrontUpperLeg", "FrontLowerLeg", 20.0, [](const std::string&) { return Vec3(0, 0, 1); }));
    const Run r = embed_and_score(p, Axis::PosY, Axis::PosZ);
    INFO("at rest " << rest.mean_error << "; swung: found up " << to_string(r.orientation.up) << ", forward "
                    << to_string(r.orientation.forward) << ", mean joint error " << r.mean_error << ", max "
                    << r.max_error << " (" << r.worst << ")");
    CHECK(r.orientation.up == Axis::PosY);
    CHECK(r.orientation.forward == Axis::PosZ);
    CHECK(r.mean_error <= rest.mean_error + 0.01);
    CHECK(r.max_error <= 0.10);
}

TEST_CASE("CesiumMan with a band of its chest removed, front and back, still embeds") {
    if (!require_shared("characters")) return;
    const Reference ref = load_reference(shared_data("characters/cesiumman"));
    const double height = reference_height(ref);
    // The torso's half-width: twice the artist's shoulder joint's offset from the hips (its
    // shoulder sits at the neck base); the arms beyond keep their faces.
    const auto artist = [&](const char* j) {
        return ref.skeleton.joints[static_cast<std::size_t>(ref.artist_joint(j))].position;
    };
    const Vec3 hips = artist("hips"), chest = artist("chest");
    const double half = 2.0 * std::abs(artist("leftUpperArm").x() - hips.x());
    // A band 12 % of the height tall below the chest joint: every face of the torso in it.
    const double lo = chest.y() - 0.12 * height, hi = chest.y();
    Mesh holed = ref.mesh;
    std::vector<Eigen::Index> kept;
    for (Eigen::Index f = 0; f < ref.mesh.F.rows(); ++f) {
        Vec3 c = Vec3::Zero();
        for (int k = 0; k < 3; ++k) c += ref.mesh.V.row(ref.mesh.F(f, k)).transpose() / 3.0;
        const bool cut = c.y() >= lo && c.y() <= hi && std::abs(c.x() - hips.x()) <= half;
        if (!cut) kept.push_back(f);
    }
    const Eigen::Index removed = ref.mesh.F.rows() - static_cast<Eigen::Index>(kept.size());
    INFO("faces removed: " << removed << " of " << ref.mesh.F.rows());
    REQUIRE(removed > ref.mesh.F.rows() / 50); // a real hole, not a few faces
    holed.F.resize(static_cast<Eigen::Index>(kept.size()), 3);
    if (ref.mesh.face_material.size()) holed.face_material.resize(static_cast<Eigen::Index>(kept.size()));
    for (std::size_t f = 0; f < kept.size(); ++f) {
        holed.F.row(static_cast<Eigen::Index>(f)) = ref.mesh.F.row(kept[f]);
        if (ref.mesh.face_material.size())
            holed.face_material[static_cast<Eigen::Index>(f)] = ref.mesh.face_material[kept[f]];
    }

    const RepairedMesh rm = repair(holed);
    NormalizeOptions no;
    no.up = Axis::PosY;
    no.forward = Axis::PosZ;
    const Frame frame = normalize(rm.V, no);
    const EmbedResult er = embed_repaired(rm, frame, template_skeleton(ref.template_name), {}, 0);
    double sum = 0, worst = 0;
    int count = 0;
    for (const auto& [tj, aj] : ref.joint_map) {
        if (aj.empty()) continue;
        const int r = er.skeleton.find(tj), a = ref.artist_joint(tj);
        REQUIRE(r >= 0);
        const double e = (er.skeleton.joints[static_cast<std::size_t>(r)].position -
                          ref.skeleton.joints[static_cast<std::size_t>(a)].position)
                             .norm() /
                         height;
        INFO(tj << ": " << e);
        CHECK(e <= 0.1); // embedded ok: every mapped joint within a tenth of the height
        sum += e, worst = std::max(worst, e), ++count;
    }
    INFO("mean " << sum / count << ", worst " << worst);
    CHECK(sum / count <= 0.04);
}
