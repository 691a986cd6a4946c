// Discrete embedding + refinement on the shared characters and the Pinocchio demo meshes.
#include "autorig/core/errors.h"
#include "autorig/core/skeleton.h"
#include "autorig/embed/embedding.h"
#include "autorig/embed/limb_roots.h"
#include "autorig/embed/refinement.h"
#include "autorig/embed/templates.h"
#include "autorig/field/discretize.h"
#include "autorig/io/mesh_io.h"
#include "autorig/io/skeleton_io.h"
#include "autorig/pipeline/pipeline.h"
#include "autorig/prep/normalize.h"
#include "autorig/prep/repair.h"
#include "test_util.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <random>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>

using namespace autorig;

namespace {

struct Prepared {
    RepairedMesh mesh;
    Frame frame;
    Points U;
    Discretization disc;
    Eigen::AlignedBox3d bounds;
};

// Discretization is the slow part; each mesh is discretized once per test run.
// Repaired, normalized (up, forward given) and discretized, as the pipeline does it.
Prepared prepare_mesh(const Mesh& m, Axis up = Axis::PosY, Axis forward = Axis::PosZ) {
    Prepared p;
    p.mesh = repair(m);
    NormalizeOptions no;
    no.up = up;
    no.forward = forward;
    p.frame = normalize(p.mesh.V, no);
    p.U = p.frame.to_unit(p.mesh.V);
    p.disc = discretize(p.U, p.mesh.F);
    p.bounds = Eigen::AlignedBox3d(p.U.colwise().minCoeff().transpose(), p.U.colwise().maxCoeff().transpose());
    return p;
}

const Prepared& prepare(const std::string& path, Axis up = Axis::PosY, Axis forward = Axis::PosZ) {
    static std::map<std::string, std::unique_ptr<Prepared>> cache;
    const std::string key = path + to_string(up) + to_string(forward);
    auto it = cache.find(key);
    if (it != cache.end()) return *it->second;
    auto p = std::make_unique<Prepared>(prepare_mesh(load_mesh(path), up, forward));
    return *cache.emplace(key, std::move(p)).first->second;
}

std::string character(const std::string& name) { return autorig::test::shared_data("characters/" + name); }

struct Result {
    Embedding embedding;
    Points unit;  // refined, unit box
    Points input; // refined, input frame
    double seconds = 0;
};

Result run(const Prepared& p, const Skeleton& sk, const EmbeddingOptions& eo = {}) {
    Result r;
    auto t0 = std::chrono::steady_clock::now();
    // As `rig` and `embed` run it: with the arm-root second pass.
    r.unit = embed_and_refine(p.U, p.mesh.F, p.disc, sk, p.bounds, eo, RefinementOptions{}, &r.embedding);
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.input.resize(r.unit.rows(), 3);
    for (Eigen::Index j = 0; j < r.unit.rows(); ++j)
        r.input.row(j) = p.frame.to_input(r.unit.row(j).transpose()).transpose();
    return r;
}

// Ground truth of a shared character: template joint name -> artist joint position.
std::map<std::string, Vec3> ground_truth(const std::string& name) {
    std::ifstream jf(character(name + ".joints.json")), mf(character(name + ".map.json"));
    REQUIRE(jf.good());
    REQUIRE(mf.good());
    nlohmann::json joints = nlohmann::json::parse(jf), map = nlohmann::json::parse(mf);
    std::map<std::string, Vec3> artist, out;
    for (const auto& j : joints["joints"])
        artist[j["name"].get<std::string>()] =
            Vec3(j["position"][0].get<double>(), j["position"][1].get<double>(), j["position"][2].get<double>());
    for (auto& [tname, aname] : map["joints"].items()) {
        if (aname.is_null()) continue;
        REQUIRE(artist.count(aname.get<std::string>()) == 1);
        out[tname] = artist[aname.get<std::string>()];
    }
    return out;
}

void check_inside(const Prepared& p, const Result& r, const Skeleton& sk) {
    for (std::size_t j = 0; j < sk.joints.size(); ++j) {
        INFO("joint " << sk.joints[j].name);
        CHECK(p.disc.field.distance(r.unit.row(static_cast<Eigen::Index>(j)).transpose()) < 0.0);
    }
}

// Left joints on the character's left (+X canonical) of their partner; pairs mirror
// each other through the plane of the hips within `tol` (unit box).
void check_sides(const Result& r, const Skeleton& sk, double tol) {
    const double cx = r.unit(0, 0);
    for (std::size_t j = 0; j < sk.joints.size(); ++j) {
        const Joint& a = sk.joints[j];
        if (a.name.rfind("left", 0) != 0 || a.symmetric < 0) continue;
        INFO("pair " << a.name << " / " << sk.joints[a.symmetric].name);
        Vec3 l = r.unit.row(static_cast<Eigen::Index>(j)).transpose();
        Vec3 rr = r.unit.row(a.symmetric).transpose();
        CHECK(l.x() > rr.x());
        CHECK(l.x() > cx);
        Vec3 mirrored(2 * cx - rr.x(), rr.y(), rr.z());
        // Tips end where the geometry ends, and the two hands need not be modelled alike
        // (BrainStem's hand tips are 0.066 from mirrored): twice the tolerance for them.
        CHECK((l - mirrored).norm() < (a.tip ? 2 * tol : tol));
    }
}

} // namespace

TEST_CASE("reduced skeleton: one bone per chain") {
    Skeleton human = template_skeleton("human");
    ReducedSkeleton red = reduce_skeleton(human);
    // hips, chest and the five chain ends.
    REQUIRE(red.joint.size() == 7);
    CHECK(human.joints[red.joint[0]].name == "hips");
    std::vector<std::string> names;
    for (int j : red.joint) names.push_back(human.joints[j].name);
    for (const char* n : {"chest", "headTop", "leftHandTip", "rightHandTip", "leftToesTip", "rightToesTip"})
        CHECK(std::find(names.begin(), names.end(), n) != names.end());
    std::size_t covered = 1;
    for (std::size_t r = 1; r < red.joint.size(); ++r) {
        covered += red.chain[r].size();
        CHECK(red.chain[r].back() == red.joint[r]);
        CHECK(red.parent[r] < static_cast<int>(r));
    }
    CHECK(covered == human.joints.size());
    // Pinned joints stay in the reduced skeleton.
    ReducedSkeleton pinned = reduce_skeleton(human, {human.find("leftLowerArm")});
    CHECK(pinned.joint.size() == 8);
    CHECK(pinned.reduced_of[human.find("leftLowerArm")] >= 0);
}

void check_human(const std::vector<const char*>& names) {
    const Skeleton sk = template_skeleton("human");
    double sum = 0, worst = 0;
    int count = 0;
    for (const char* name : names) {
        INFO(name);
        const Prepared& p = prepare(character(std::string(name) + ".obj"));
        const double height = p.mesh.V.col(1).maxCoeff() - p.mesh.V.col(1).minCoeff();
        Result r = run(p, sk);
        std::printf("embed %s: %.3f s (penalty %.3f, %zu expansions)\n", name, r.seconds, r.embedding.penalty,
                    r.embedding.expansions);
        for (const auto& [joint, gt] : ground_truth(name)) {
            int j = sk.find(joint);
            REQUIRE(j >= 0);
            double err = (r.input.row(j).transpose() - gt).norm() / height;
            INFO(joint << " error " << err << " of the height");
            CHECK(err < 0.10);
            sum += err;
            worst = std::max(worst, err);
            ++count;
        }
        check_inside(p, r, sk);
        check_sides(r, sk, 0.05);
    }
    std::printf("human joint error / height: mean %.3f, worst %.3f over %d joints\n", sum / count, worst, count);
}

TEST_CASE("human template on the shared human characters: joints near the artist's, inside, mirrored") {
    if (!autorig::test::require_shared("characters")) return;
    check_human({"cesiumman", "riggedfigure"});
}

// BrainStem is 391 separate pieces with a hollow torso; its shoulders are found by the
// arm-root pass (limb_roots.h).
TEST_CASE("human template on brainstem (multi-piece robot)") {
    if (!autorig::test::require_shared("characters")) return;
    check_human({"brainstem"});
}

namespace {

// A shared character's first pass (embedding and refinement alone: what embed_and_refine
// reads the limb roots and wrists from) and the roots found on it.
struct FirstPass {
    const Prepared* p = nullptr;
    double height = 0;
    Points joints;
    std::vector<LimbRoot> roots;
};

FirstPass first_pass(const std::string& name, const Skeleton& sk) {
    FirstPass fp;
    fp.p = &prepare(character(name + ".obj"));
    fp.height = fp.p->mesh.V.col(1).maxCoeff() - fp.p->mesh.V.col(1).minCoeff();
    fp.joints = refine_embedding(fp.p->disc, sk, embed_skeleton(fp.p->disc, sk, fp.p->bounds));
    fp.roots = find_limb_roots(fp.p->U, fp.p->mesh.F, sk, fp.joints);
    return fp;
}

// Joints found from the shape, each a `part` joint (LowerLeg, LowerArm), within `within`
// of the height of the artist's and nearer it than `ratio` times the first pass's joint.
void check_nearer(const FirstPass& fp, const std::string& name, const Skeleton& sk,
                  const std::vector<ShapeJoint>& found_joints, const std::string& part, double within, double ratio) {
    const auto truth = ground_truth(name);
    for (const ShapeJoint& k : found_joints) {
        const std::string& joint = sk.joints[static_cast<std::size_t>(k.joint)].name;
        INFO(joint);
        REQUIRE(joint.find(part) != std::string::npos);
        const double found = (fp.p->frame.to_input(k.position) - truth.at(joint)).norm() / fp.height;
        const double before =
            (fp.p->frame.to_input(fp.joints.row(k.joint).transpose()) - truth.at(joint)).norm() / fp.height;
        INFO("found " << found << ", first pass " << before);
        CHECK(found < within);
        CHECK(found < ratio * before);
    }
}

struct BoxMesh {
    Points V = Points(0, 3);
    Triangles F = Triangles(0, 3);
};

// Adds a box from x0 to x1 whose half-sizes (y around 0.5, z around 0) go from h0, w0 to h1, w1.
void box(BoxMesh& m, double x0, double x1, double h0, double h1, double w0, double w1) {
    const Eigen::Index b = m.V.rows();
    m.V.conservativeResize(b + 8, 3);
    for (int i = 0; i < 8; ++i) {
        const bool far = i & 1;
        const double x = far ? x1 : x0, h = far ? h1 : h0, w = far ? w1 : w0;
        m.V.row(b + i) << x, (i & 2 ? h : -h) + 0.5, (i & 4 ? w : -w);
    }
    const int q[6][4] = {{0, 2, 6, 4}, {1, 5, 7, 3}, {0, 4, 5, 1}, {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 6, 7, 5}};
    const Eigen::Index f = m.F.rows();
    m.F.conservativeResize(f + 12, 3);
    for (int k = 0; k < 6; ++k) {
        m.F.row(f + 2 * k) << int(b + q[k][0]), int(b + q[k][1]), int(b + q[k][2]);
        m.F.row(f + 2 * k + 1) << int(b + q[k][0]), int(b + q[k][2]), int(b + q[k][3]);
    }
}

// Square rings of half-size h through `centre` (corners centre -/+ h a -/+ h b), joined
// ring to ring and closed at the ends.
BoxMesh tube(const std::vector<Vec3>& centre, const Vec3& a, const Vec3& b, double h) {
    BoxMesh m;
    const int n = static_cast<int>(centre.size());
    m.V.resize(4 * n, 3);
    for (int i = 0; i < n; ++i)
        for (int c = 0; c < 4; ++c)
            m.V.row(4 * i + c) = (centre[i] + a * (c == 1 || c == 2 ? h : -h) + b * (c >= 2 ? h : -h)).transpose();
    std::vector<Eigen::Vector3i> tris;
    for (int i = 0; i + 1 < n; ++i)
        for (int c = 0; c < 4; ++c) {
            const int p = 4 * i + c, q = 4 * i + (c + 1) % 4;
            tris.emplace_back(p, q, q + 4);
            tris.emplace_back(p, q + 4, p + 4);
        }
    for (int end : {0, n - 1}) {
        tris.emplace_back(4 * end, 4 * end + 1, 4 * end + 2);
        tris.emplace_back(4 * end, 4 * end + 2, 4 * end + 3);
    }
    m.F.resize(static_cast<Eigen::Index>(tris.size()), 3);
    for (std::size_t t = 0; t < tris.size(); ++t) m.F.row(static_cast<Eigen::Index>(t)) = tris[t].transpose();
    return m;
}

} // namespace

TEST_CASE("limb roots: found on both arms and legs of the human characters, near the artist's joints, mirrored") {
    if (!autorig::test::require_shared("characters")) return;
    const Skeleton sk = template_skeleton("human");
    for (const char* name : {"cesiumman", "brainstem", "riggedfigure"}) {
        INFO(name);
        const FirstPass fp = first_pass(name, sk);
        const Prepared& p = *fp.p;
        const double height = fp.height;
        const Points& first = fp.joints;
        const std::vector<LimbRoot>& roots = fp.roots;
        REQUIRE(roots.size() == 4);
        const auto truth = ground_truth(name);
        std::map<std::string, Vec3> found;
        for (const LimbRoot& lr : roots) {
            const std::string& joint = sk.joints[static_cast<std::size_t>(lr.joint)].name;
            INFO(joint);
            found[joint] = lr.position;
            const Vec3 at = p.frame.to_input(lr.position);
            // The embedding's tolerance (the artists disagree on the shoulder: neck base to
            // shoulder ball); a leg's root is the crotch, within 0.03 of the artist's hip
            // joint in height (its x is the first pass's leg axis).
            const bool leg = joint.find("Leg") != std::string::npos;
            CHECK((at - truth.at(joint)).norm() / height < 0.10);
            if (leg) CHECK(std::abs(at.y() - truth.at(joint).y()) / height < 0.03);
            // Centred front to back, as the artists' hip joints are (the first pass had
            // RiggedFigure's 0.025 of its height forward).
            if (leg) {
                INFO("front-back offset " << (at.z() - truth.at(joint).z()) / height);
                CHECK(std::abs(at.z() - truth.at(joint).z()) / height < 0.02);
            }
            // Out from the body's middle towards its own side.
            const double mid_x = first(sk.find(leg ? "hips" : "chest"), 0);
            CHECK((joint[0] == 'l' ? lr.position.x() - mid_x : mid_x - lr.position.x()) > 0.02);
        }
        for (const char* limb : {"UpperArm", "UpperLeg"}) {
            INFO(limb);
            REQUIRE(found.count(std::string("left") + limb) == 1);
            REQUIRE(found.count(std::string("right") + limb) == 1);
            const Vec3 l = found[std::string("left") + limb], r = found[std::string("right") + limb];
            const double cx = 0.5 * (l.x() + r.x());
            CHECK((l - Vec3(2 * cx - r.x(), r.y(), r.z())).norm() < 0.03);
        }
    }
}

TEST_CASE("wrists: where the hands widen, nearer the artist's wrists than the first pass's hands") {
    if (!autorig::test::require_shared("characters")) return;
    const Skeleton sk = template_skeleton("human");
    // The characters whose map names the artist's hands (BrainStem's does not).
    double sum_found = 0.0, sum_before = 0.0;
    for (const char* name : {"cesiumman", "riggedfigure"}) {
        INFO(name);
        const FirstPass fp = first_pass(name, sk);
        const Prepared& p = *fp.p;
        const double height = fp.height;
        const Points& first = fp.joints;
        const std::vector<ShapeJoint> wrists = find_wrists(p.U, p.mesh.F, sk, first, fp.roots);
        REQUIRE(wrists.size() == 2);
        const auto truth = ground_truth(name);
        for (const ShapeJoint& w : wrists) {
            const std::string& joint = sk.joints[static_cast<std::size_t>(w.joint)].name;
            INFO(joint);
            REQUIRE(joint.find("Hand") != std::string::npos);
            const double found = (p.frame.to_input(w.position) - truth.at(joint)).norm() / height;
            const double before = (p.frame.to_input(first.row(w.joint).transpose()) - truth.at(joint)).norm() / height;
            INFO("found " << found << ", first pass " << before);
            CHECK(found < 0.02);
            CHECK(found < before + 0.002); // none notably worse (CesiumMan's were good already)
            sum_found += found;
            sum_before += before;
        }
    }
    CHECK(sum_found < 0.6 * sum_before); // and the four together nearer
}

TEST_CASE("wrists: a box hand on a tapering forearm, the wrist at the step") {
    // One arm along +X: a forearm tapering from half-size 0.05 to 0.04 over x in [0, 0.3],
    // a hand box of half-size 0.04 by 0.08 over [0.3, 0.45]. A chain shoulder -> elbow ->
    // wrist -> tip with the wrist put (as a first pass might) at x = 0.38, on the hand.
    BoxMesh arm, stump;
    box(arm, -0.2, 0.3, 0.05, 0.04, 0.05, 0.04);
    box(arm, 0.3, 0.45, 0.04, 0.04, 0.08, 0.08);
    box(stump, -0.2, 0.45, 0.05, 0.04, 0.05, 0.04);
    std::vector<JointSpec> specs(5);
    const char* names[] = {"root", "upper", "elbow", "hand", "tip"};
    const double xs[] = {-0.3, -0.15, 0.0, 0.3, 0.45};
    for (int j = 0; j < 5; ++j) {
        specs[j].name = names[j];
        specs[j].parent = j > 0 ? names[j - 1] : "";
        specs[j].position = Vec3(xs[j], 0.5, 0.0);
        specs[j].tip = j == 4 ? 1 : 0;
    }
    const Skeleton sk = build_skeleton("arm", specs, SkeletonSpace::Template, "test arm");
    Points joints(5, 3);
    for (int j = 0; j < 5; ++j) joints.row(j) << xs[j], 0.5, 0.0;
    joints(3, 0) = 0.38; // the first pass's wrist, out on the hand
    joints(4, 0) = 0.42; // a tip short of the hand's end
    const LimbRoot root{1, Vec3(-0.15, 0.5, 0.0), false};
    const std::vector<ShapeJoint> w = find_wrists(arm.V, arm.F, sk, joints, {root});
    REQUIRE(w.size() == 1);
    CHECK(w[0].joint == 3);
    INFO("wrist at " << w[0].position.transpose());
    CHECK(std::abs(w[0].position.x() - 0.3) <= 0.005);
    CHECK(std::abs(w[0].position.y() - 0.5) < 1e-9);
    CHECK(std::abs(w[0].position.z()) < 1e-9);
    // A hand no wider than the forearm (a stump): no wrist.
    CHECK(find_wrists(stump.V, stump.F, sk, joints, {root}).empty());
    // Legs are not arms.
    CHECK(find_wrists(arm.V, arm.F, sk, joints, {LimbRoot{1, root.position, true}}).empty());
}

TEST_CASE("heads: where the neck has widened into the head, nearer the artist's head joint than the first pass") {
    if (!autorig::test::require_shared("characters")) return;
    const Skeleton sk = template_skeleton("human");
    const int head = sk.find("head");
    double sum_found = 0.0, sum_before = 0.0;
    for (const char* name : {"cesiumman", "brainstem", "riggedfigure"}) {
        INFO(name);
        const FirstPass fp = first_pass(name, sk);
        const std::vector<ShapeJoint> heads = find_heads(fp.p->U, fp.p->mesh.F, sk, fp.joints);
        REQUIRE(heads.size() == 1);
        CHECK(heads[0].joint == head);
        // Height only: side to side the pipeline takes the middle of the shoulders.
        const double artist = ground_truth(name).at("head").y();
        const double found = std::abs(fp.p->frame.to_input(heads[0].position).y() - artist) / fp.height;
        const double before = std::abs(fp.p->frame.to_input(fp.joints.row(head).transpose()).y() - artist) / fp.height;
        INFO("found " << found << ", first pass " << before);
        CHECK(found < 0.02); // BrainStem's first pass was nearer in height (0.007 against 0.016)
        sum_found += found;
        sum_before += before;
    }
    CHECK(sum_found < 0.7 * sum_before);
}

TEST_CASE("heads: a box head on a neck, the head joint at the step, no widening no head") {
    // Built along +X by box() and turned upright (x -> y): a torso over y in [0, 0.5], a
    // neck of half-size 0.04 over [0.5, 0.62], a head box of half-size 0.07 over [0.62, 0.9].
    auto upright = [](BoxMesh m) {
        m.V.col(0).swap(m.V.col(1));
        return m;
    };
    BoxMesh figure, column;
    box(figure, 0.0, 0.5, 0.15, 0.15, 0.1, 0.1);
    box(figure, 0.5, 0.62, 0.04, 0.04, 0.04, 0.04);
    box(figure, 0.62, 0.9, 0.07, 0.07, 0.07, 0.07);
    box(column, 0.0, 0.9, 0.04, 0.04, 0.04, 0.04);
    // The same figure in a hat with a wide brim over the head (above the head-top joint).
    BoxMesh hatted = figure;
    box(hatted, 0.9, 0.93, 0.35, 0.35, 0.35, 0.35);
    figure = upright(figure);
    column = upright(column);
    hatted = upright(hatted);
    // chest -> head -> headTop, and a horizontal branch (not a head: it does not go up).
    std::vector<JointSpec> specs(5);
    const char* names[] = {"chest", "head", "top", "snout", "snoutTip"};
    const char* parents[] = {"", "chest", "head", "chest", "snout"};
    const Vec3 at[] = {{0.5, 0.45, 0}, {0.5, 0.58, 0}, {0.5, 0.8, 0}, {0.6, 0.45, 0}, {0.8, 0.45, 0}};
    Points joints(5, 3);
    for (int j = 0; j < 5; ++j) {
        specs[j].name = names[j];
        specs[j].parent = parents[j];
        specs[j].position = at[j];
        specs[j].tip = j == 2 || j == 4 ? 1 : 0;
        joints.row(j) = at[j].transpose();
    }
    const Skeleton sk = build_skeleton("neck", specs, SkeletonSpace::Template, "test neck");
    const std::vector<ShapeJoint> h = find_heads(figure.V, figure.F, sk, joints);
    REQUIRE(h.size() == 1);
    CHECK(h[0].joint == 1);
    INFO("head at " << h[0].position.transpose());
    CHECK(std::abs(h[0].position.y() - 0.62) <= 0.005); // the first pass had it at 0.58, in the neck
    CHECK(std::abs(h[0].position.x() - 0.5) < 1e-9);
    // The brim is not the head's widest: the head joint stays at the step.
    const std::vector<ShapeJoint> hat = find_heads(hatted.V, hatted.F, sk, joints);
    REQUIRE(hat.size() == 1);
    CHECK(std::abs(hat[0].position.y() - 0.62) <= 0.005);
    // A neck that never widens (a column): no head.
    CHECK(find_heads(column.V, column.F, sk, joints).empty());
}

TEST_CASE("knees: at the corner of a bent leg, nearer the artist's knees than the first pass") {
    if (!autorig::test::require_shared("characters")) return;
    const Skeleton sk = template_skeleton("human");
    // BrainStem's armoured legs show no clean corner (its knees are left to the template).
    for (const char* name : {"cesiumman", "riggedfigure"}) {
        INFO(name);
        const FirstPass fp = first_pass(name, sk);
        const std::vector<ShapeJoint> knees = find_knees(fp.p->U, fp.p->mesh.F, sk, fp.joints, fp.roots);
        REQUIRE(knees.size() == 2);
        check_nearer(fp, name, sk, knees, "LowerLeg", 0.012, 0.6);
    }
}

TEST_CASE("knees: a square leg bent at y = 0.35 gives its knee there, a straight one none") {
    // Horizontal square rings of half-size 0.045 through hip -> knee -> ankle.
    const auto leg = [](const std::vector<Vec3>& centre) { return tube(centre, Vec3::UnitX(), Vec3::UnitZ(), 0.045); };
    const BoxMesh bent = leg({{0, 0.62, 0}, {0, 0.35, 0.06}, {0, 0.05, 0}});
    const BoxMesh straight = leg({{0, 0.62, 0}, {0, 0.35, 0.0}, {0, 0.05, 0}});
    std::vector<JointSpec> specs(5);
    const char* names[] = {"hips", "upper", "knee", "ankle", "tip"};
    const Vec3 at[] = {{0, 0.7, 0}, {0, 0.6, 0}, {0, 0.4, 0.04}, {0, 0.1, 0}, {0, 0.0, 0.1}};
    Points joints(5, 3);
    for (int j = 0; j < 5; ++j) {
        specs[j].name = names[j];
        specs[j].parent = j > 0 ? names[j - 1] : "";
        specs[j].position = at[j];
        specs[j].tip = j == 4 ? 1 : 0;
        joints.row(j) = at[j].transpose(); // the first pass: its knee 0.05 too high
    }
    const Skeleton sk = build_skeleton("leg", specs, SkeletonSpace::Template, "test leg");
    const LimbRoot root{1, at[1], true};
    const std::vector<ShapeJoint> k = find_knees(bent.V, bent.F, sk, joints, {root});
    REQUIRE(k.size() == 1);
    CHECK(k[0].joint == 2);
    INFO("knee at " << k[0].position.transpose());
    CHECK((k[0].position - Vec3(0, 0.35, 0.06)).norm() < 0.006);
    CHECK(find_knees(straight.V, straight.F, sk, joints, {root}).empty());
    // Straight, its one loop between hip and ankle is the knee (find_limb_loops); both
    // legs side by side, each finds its own, not the pair's middle.
    const std::vector<ShapeJoint> loop = find_limb_loops(straight.V, straight.F, sk, joints, {root}, {});
    REQUIRE(loop.size() == 1);
    CHECK(loop[0].joint == 2);
    CHECK((loop[0].position - Vec3(0, 0.35, 0)).norm() < 1e-9);
    BoxMesh pair = straight;
    const Eigen::Index nv = pair.V.rows(), nf = pair.F.rows();
    pair.V.conservativeResize(2 * nv, 3);
    pair.V.bottomRows(nv) = straight.V;
    pair.V.bottomRows(nv).col(0).array() -= 0.14; // the right leg, 0.05 of a gap between
    pair.F.conservativeResize(2 * nf, 3);
    pair.F.bottomRows(nf) = straight.F.array() + static_cast<int>(nv);
    const std::vector<ShapeJoint> left = find_limb_loops(pair.V, pair.F, sk, joints, {root}, {});
    REQUIRE(left.size() == 1);
    CHECK((left[0].position - Vec3(0, 0.35, 0)).norm() < 1e-9);
    // Arms are not legs.
    CHECK(find_knees(bent.V, bent.F, sk, joints, {LimbRoot{1, at[1], false}}).empty());
}

TEST_CASE("limb loops: a low-poly arm's one vertex loop gives the elbow, a dense arm none") {
    // An arm along +X, square rings of half-size 0.04 at the shoulder (x = 0), at the
    // elbow (x = 0.3, its middle 0.01 behind the axis) and at the wrist (x = 0.55); the
    // chain shoulder -> elbow -> wrist -> tip, with the first pass's elbow at x = 0.26.
    const Vec3 elbow(0.3, 0.5, -0.01);
    const BoxMesh low = tube({{0, 0.5, 0}, elbow, {0.55, 0.5, 0}}, Vec3::UnitY(), Vec3::UnitZ(), 0.04);
    std::vector<Vec3> many;
    for (int i = 0; i <= 11; ++i) many.emplace_back(0.05 * i, 0.5, 0.0);
    const BoxMesh dense = tube(many, Vec3::UnitY(), Vec3::UnitZ(), 0.04);
    // The loop tilted by 25 degrees about the forward axis (a bent elbow's tilts by half
    // the bend), and one flattened onto a side (a fin, not around the axis).
    BoxMesh tilted = low, flat = low;
    for (int c = 4; c < 8; ++c) {
        const double dy = tilted.V(c, 1) - 0.5;
        tilted.V(c, 0) += dy * std::tan(25.0 * M_PI / 180.0);
        flat.V(c, 2) = 0.03 + 0.001 * c;
    }
    std::vector<JointSpec> specs(5);
    const char* names[] = {"root", "upper", "elbow", "hand", "tip"};
    const double xs[] = {-0.1, 0.0, 0.26, 0.55, 0.65};
    Points joints(5, 3);
    for (int j = 0; j < 5; ++j) {
        specs[j].name = names[j];
        specs[j].parent = j > 0 ? names[j - 1] : "";
        specs[j].position = Vec3(xs[j], 0.5, 0.0);
        specs[j].tip = j == 4 ? 1 : 0;
        joints.row(j) << xs[j], 0.5, 0.0;
    }
    const Skeleton sk = build_skeleton("arm", specs, SkeletonSpace::Template, "test arm");
    const LimbRoot root{1, Vec3(0, 0.5, 0), false};
    const std::vector<ShapeJoint> e = find_limb_loops(low.V, low.F, sk, joints, {root}, {});
    REQUIRE(e.size() == 1);
    CHECK(e[0].joint == 2);
    INFO("elbow at " << e[0].position.transpose());
    CHECK((e[0].position - elbow).norm() < 1e-9);
    // The axis ends at a found wrist when there is one: with the wrist 0.1 higher the
    // loop is off the axis and askew to it, and its middle is still the elbow.
    const std::vector<ShapeJoint> w =
        find_limb_loops(low.V, low.F, sk, joints, {root}, {ShapeJoint{3, Vec3(0.55, 0.6, 0)}});
    REQUIRE(w.size() == 1);
    CHECK((w[0].position - elbow).norm() < 0.01);
    const std::vector<ShapeJoint> t = find_limb_loops(tilted.V, tilted.F, sk, joints, {root}, {});
    REQUIRE(t.size() == 1);
    CHECK(std::abs(t[0].position.x() - 0.3) < 1e-9);
    CHECK(find_limb_loops(dense.V, dense.F, sk, joints, {root}, {}).empty());
    // A hand bent back near the elbow shortens the axis: its window then holds one of the
    // dense arm's rings (x = 0.05) alone, with others 0.05 away on either side.
    CHECK(find_limb_loops(dense.V, dense.F, sk, joints, {root}, {ShapeJoint{3, Vec3(0.1, 0.5, 0)}}).empty());
    CHECK(find_limb_loops(flat.V, flat.F, sk, joints, {root}, {}).empty());
    // A torso beside the arm with a loop of its own at the elbow's distance along it: the
    // two loops together would pass every other test, their middle in the air between
    // them; the torso's is hidden from the first pass's elbow, and the arm's own remains.
    BoxMesh beside = low;
    const BoxMesh torso =
        tube({{-0.5, 0.5, 0.15}, {0.3, 0.5, 0.15}, {1.0, 0.5, 0.15}}, Vec3::UnitY(), Vec3::UnitZ(), 0.04);
    const Eigen::Index nv = beside.V.rows(), nf = beside.F.rows();
    beside.V.conservativeResize(nv + torso.V.rows(), 3);
    beside.V.bottomRows(torso.V.rows()) = torso.V;
    beside.F.conservativeResize(nf + torso.F.rows(), 3);
    beside.F.bottomRows(torso.F.rows()) = torso.F.array() + static_cast<int>(nv);
    const std::vector<ShapeJoint> b = find_limb_loops(beside.V, beside.F, sk, joints, {root}, {});
    REQUIRE(b.size() == 1);
    CHECK((b[0].position - elbow).norm() < 1e-9);
    // A loop near the shoulder (0.27 of the way, a biceps loop) is not the elbow.
    const BoxMesh biceps = tube({{0, 0.5, 0}, {0.15, 0.5, 0}, {0.55, 0.5, 0}}, Vec3::UnitY(), Vec3::UnitZ(), 0.04);
    CHECK(find_limb_loops(biceps.V, biceps.F, sk, joints, {root}, {}).empty());
}

TEST_CASE(
    "limb loops: RiggedFigure's elbow and knee loops give its artist's joints, the dense characters' limbs none") {
    if (!autorig::test::require_shared("characters")) return;
    const Skeleton sk = template_skeleton("human");
    for (const char* name : {"cesiumman", "brainstem", "riggedfigure"}) {
        INFO(name);
        const FirstPass fp = first_pass(name, sk);
        const std::vector<ShapeJoint> wrists = find_wrists(fp.p->U, fp.p->mesh.F, sk, fp.joints, fp.roots);
        const std::vector<ShapeJoint> loops = find_limb_loops(fp.p->U, fp.p->mesh.F, sk, fp.joints, fp.roots, wrists);
        if (std::string(name) != "riggedfigure") {
            CHECK(loops.empty());
            continue;
        }
        REQUIRE(loops.size() == 4);
        std::vector<ShapeJoint> elbows, knees;
        for (const ShapeJoint& l : loops)
            (sk.joints[static_cast<std::size_t>(l.joint)].name.find("Arm") != std::string::npos ? elbows : knees)
                .push_back(l);
        REQUIRE(elbows.size() == 2);
        check_nearer(fp, name, sk, elbows, "LowerArm", 0.006, 0.5);
        // The knee loop's middle is within 0.002 of the artist's knee (the pipeline keeps
        // the corner fit's knee for these bent legs, as near).
        check_nearer(fp, name, sk, knees, "LowerLeg", 0.003, 0.1);
    }
}

TEST_CASE("quadruped template on the fox") {
    if (!autorig::test::require_shared("characters")) return;
    const Skeleton sk = template_skeleton("quadruped");
    const Prepared& p = prepare(character("fox.obj"));
    const double height = p.mesh.V.col(1).maxCoeff() - p.mesh.V.col(1).minCoeff();
    Result r = run(p, sk);
    std::printf("embed fox: %.3f s (penalty %.3f)\n", r.seconds, r.embedding.penalty);
    double sum = 0, worst = 0;
    int count = 0;
    for (const auto& [joint, gt] : ground_truth("fox")) {
        int j = sk.find(joint);
        REQUIRE(j >= 0);
        double err = (r.input.row(j).transpose() - gt).norm() / height;
        INFO(joint << " error " << err << " of the height");
        CHECK(err < 0.10);
        sum += err;
        worst = std::max(worst, err);
        ++count;
    }
    std::printf("fox joint error / height: mean %.3f, worst %.3f\n", sum / count, worst);
    check_inside(p, r, sk);
    check_sides(r, sk, 0.05);
    // Head forward, tail behind, feet on the ground.
    CHECK(r.unit(sk.find("head"), 2) > r.unit(sk.find("hips"), 2));
    CHECK(r.unit(sk.find("tail"), 2) < r.unit(sk.find("hips"), 2));
}

TEST_CASE("a pinned joint stays where pinned and the rest still embeds") {
    if (!autorig::test::require_shared("characters")) return;
    const Skeleton sk = template_skeleton("human");
    const Prepared& p = prepare(character("cesiumman.obj"));
    Result free = run(p, sk);
    const int elbow = sk.find("leftLowerArm");
    // Pin the left elbow a little off its free position, still inside the arm.
    Vec3 target = free.unit.row(elbow).transpose() + Vec3(0.0, 0.01, 0.0);
    REQUIRE(p.disc.field.distance(target) < 0);
    EmbeddingOptions eo;
    eo.pins.push_back({"leftLowerArm", target});
    Result pinned = run(p, sk, eo);
    CHECK((pinned.unit.row(elbow).transpose() - target).norm() < 1e-12);
    CHECK(pinned.embedding.pinned[elbow]);
    check_inside(p, pinned, sk);
    // The hand stays further out along the arm than the pinned elbow.
    CHECK(pinned.unit(sk.find("leftHand"), 0) > target.x());
    EmbeddingOptions bad;
    bad.pins.push_back({"tentacle", target});
    CHECK_THROWS_AS(embed_skeleton(p.disc, sk, p.bounds, bad), InputError);
}

TEST_CASE("a custom skeleton from a file embeds") {
    if (!autorig::test::require_shared("characters")) return;
    // A simpler biped: no toes, no spine joint, written in Pinocchio's original format.
    const std::string path = std::string(AUTORIG_TEST_OUT) + "/custom_biped.txt";
    {
        std::ofstream f(path);
        f << "hips 0 0.47 0 -1\n"
             "chest 0 0.72 0 hips\n"
             "head 0 0.82 0 chest\n"
             "crown 0 1.0 0 head\n"
             "lthigh 0.06 0.43 0 hips\n"
             "lknee 0.065 0.25 0.015 lthigh\n"
             "lfoot 0.065 0.0 0.06 lknee\n"
             "rthigh -0.06 0.43 0 hips\n"
             "rknee -0.065 0.25 0.015 rthigh\n"
             "rfoot -0.065 0.0 0.06 rknee\n"
             "larm 0.1 0.72 0 chest\n"
             "lhand 0.4 0.55 0 larm\n"
             "rarm -0.1 0.72 0 chest\n"
             "rhand -0.4 0.55 0 rarm\n";
    }
    Skeleton sk = load_skeleton(path);
    REQUIRE(sk.joints[sk.find("lfoot")].foot);
    const Prepared& p = prepare(character("riggedfigure.obj"));
    Result r = run(p, sk);
    check_inside(p, r, sk);
    const double height = p.bounds.sizes().y();
    // Feet at the bottom, the crown at the top, hands on their sides.
    CHECK(r.unit(sk.find("lfoot"), 1) < p.bounds.min().y() + 0.15 * height);
    CHECK(r.unit(sk.find("crown"), 1) > p.bounds.min().y() + 0.8 * height);
    CHECK(r.unit(sk.find("lhand"), 0) > r.unit(0, 0) + 0.15);
    CHECK(r.unit(sk.find("rhand"), 0) < r.unit(0, 0) - 0.15);
}

TEST_CASE("Z-up input embeds the same character") {
    if (!autorig::test::require_shared("characters")) return;
    // cesiumman rotated so that its up is +Z and it faces -Y.
    const Prepared& y = prepare(character("cesiumman.obj"));
    Mesh m = load_mesh(character("cesiumman.obj"));
    for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
        Vec3 v = m.V.row(i).transpose();
        m.V.row(i) = Vec3(v.x(), -v.z(), v.y()).transpose(); // (x, y, z) -> (x, -z, y): Y-up becomes Z-up
    }
    const std::string path = std::string(AUTORIG_TEST_OUT) + "/cesiumman_zup.obj";
    {
        std::ofstream f(path);
        for (Eigen::Index i = 0; i < m.V.rows(); ++i)
            f << "v " << m.V(i, 0) << " " << m.V(i, 1) << " " << m.V(i, 2) << "\n";
        for (Eigen::Index i = 0; i < m.F.rows(); ++i)
            f << "f " << m.F(i, 0) + 1 << " " << m.F(i, 1) + 1 << " " << m.F(i, 2) + 1 << "\n";
    }
    const Prepared& z = prepare(path, Axis::PosZ, Axis::NegY);
    const Skeleton sk = template_skeleton("human");
    Result ry = run(y, sk), rz = run(z, sk);
    const double height = y.mesh.V.col(1).maxCoeff() - y.mesh.V.col(1).minCoeff();
    for (std::size_t j = 0; j < sk.joints.size(); ++j) {
        Vec3 a = ry.input.row(static_cast<Eigen::Index>(j)).transpose();
        Vec3 b = rz.input.row(static_cast<Eigen::Index>(j)).transpose();
        Vec3 b_as_y(b.x(), b.z(), -b.y()); // back to the Y-up frame
        INFO(sk.joints[j].name);
        CHECK((a - b_as_y).norm() < 0.05 * height);
    }
    // In the Z-up file, the head is above the feet along +Z.
    CHECK(rz.input(sk.find("head"), 2) > rz.input(sk.find("leftFoot"), 2));
}

TEST_CASE("Pinocchio demo meshes: joints inside, feet at the bottom") {
    if (!autorig::test::require_shared("pinocchio")) return;
    const Skeleton sk = template_skeleton("human");
    for (const char* name : {"test.obj", "human_male.obj", "human_female.obj", "anime_male.obj", "anime_female.obj"}) {
        INFO(name);
        const Prepared& p = prepare(autorig::test::shared_data(std::string("pinocchio/meshes/") + name));
        Result r = run(p, sk);
        check_inside(p, r, sk);
        const double height = p.bounds.sizes().y();
        for (const char* foot : {"leftToesTip", "rightToesTip"})
            CHECK(r.unit(sk.find(foot), 1) < p.bounds.min().y() + 0.10 * height);
        for (const char* ankle : {"leftFoot", "rightFoot"})
            CHECK(r.unit(sk.find(ankle), 1) < p.bounds.min().y() + 0.20 * height);
        CHECK(r.unit(sk.find("headTop"), 1) > p.bounds.min().y() + 0.8 * height);
    }
}

TEST_CASE("penalty_vector is the search's own measure and is deterministic") {
    if (!autorig::test::require_shared("characters")) return;
    const Skeleton sk = template_skeleton("human");
    const Prepared& p = prepare(character("riggedfigure.obj"));
    EmbeddingProblem problem(p.disc.graph, sk, p.bounds);
    std::vector<int> best = problem.search();
    PenaltyVector pv = problem.penalty_vector(best);
    for (double t : pv) CHECK(t >= 0.0);
    // Swapping the hands gives a worse embedding by the penalty.
    std::vector<int> swapped = best;
    const ReducedSkeleton& red = problem.reduced();
    int lh = red.reduced_of[sk.find("leftHandTip")], rh = red.reduced_of[sk.find("rightHandTip")];
    std::swap(swapped[lh], swapped[rh]);
    CHECK(problem.weighted(problem.penalty_vector(swapped)) > problem.weighted(pv));
    // Same input, same result, whatever the thread count.
    EmbeddingOptions one;
    one.threads = 1;
    Embedding a = embed_skeleton(p.disc, sk, p.bounds, one);
    EmbeddingOptions two;
    two.threads = 2;
    Embedding b = embed_skeleton(p.disc, sk, p.bounds, two);
    CHECK(a.spheres == b.spheres);
    CHECK((a.joints - b.joints).norm() == 0.0);
}

TEST_CASE("a search that runs out of budget: weighted searches within their bound and then greedy") {
    if (!autorig::test::require_shared("characters")) return;
    const Skeleton sk = template_skeleton("human");
    int weighted = 0;
    for (const char* name : {"cesiumman.obj", "brainstem.obj"}) {
        const Prepared& p = prepare(character(name));
        const Embedding opt = embed_skeleton(p.disc, sk, p.bounds);
        REQUIRE(opt.optimal());
        REQUIRE(opt.bound_weight == 1.0);
        REQUIRE(opt.expansions > 8);
        // Budgets below what the optimal search needs: each result is a full embedding, a
        // weighted one within its bound of the optimum (BrainStem's weighted searches need
        // about as many expansions as its optimal one: it ends greedily).
        for (std::size_t budget = opt.expansions - 1; budget >= 1; budget /= 2) {
            EmbeddingOptions eo;
            eo.max_expansions = budget;
            std::vector<std::string> warnings;
            Progress progress;
            progress.on_log = [&](LogLevel level, const std::string& m) {
                if (level == LogLevel::Warning) warnings.push_back(m);
            };
            const Embedding e = embed_skeleton(p.disc, sk, p.bounds, eo, &progress);
            INFO(name << " budget " << budget << " weight " << e.bound_weight << " penalty " << e.penalty << " optimal "
                      << opt.penalty);
            CHECK_FALSE(e.optimal());
            CHECK(e.penalty >= opt.penalty - 1e-12);
            REQUIRE(e.spheres.size() == opt.spheres.size());
            for (int s : e.spheres) CHECK(s >= 0);
            REQUIRE(warnings.size() == 1);
            CHECK(warnings[0].find("stopped after " + std::to_string(budget) + " expansions") != std::string::npos);
            // What to do comes first, in the user's words; the search's own terms last.
            CHECK(warnings[0].find("--pin") < warnings[0].find("expansions"));
            if (e.bound_weight > 1.0) {
                ++weighted;
                CHECK(e.penalty <= e.bound_weight * opt.penalty + 1e-12);
                CHECK(warnings[0].find("within") != std::string::npos);
            } else {
                CHECK(e.bound_weight == 0.0);
                CHECK(warnings[0].find("greedily") != std::string::npos);
            }
        }
    }
    CHECK(weighted > 0);
}

TEST_CASE("BrainStem rescaled: the second search holds the shape's pins") {
    if (!autorig::test::require_shared("characters")) return;
    // Float rounding of the rescaled file moves BrainStem's sphere graph slightly. At
    // 0.01x the optimum took 21,712 expansions (the budget is 20,000): the weighted search
    // reaches it. At 10x the limb roots read off a poorer first pass leave the second
    // search nothing it reaches in three budgets with one sphere per pin; with 8 spheres
    // per pin its greedy completion is feasible, and it is kept over that first pass
    // (0.0450 of the height against 0.0700, measured 2026-12-14).
    const Skeleton sk = template_skeleton("human");
    const Mesh original = load_mesh(character("brainstem.obj"));
    const auto gt = ground_truth("brainstem");
    for (const double scale : {0.01, 10.0}) {
        // As a file rescaled by a script and read back: 7 significant digits, then float.
        Mesh m = original;
        char text[32];
        for (Eigen::Index i = 0; i < m.V.rows(); ++i)
            for (int c = 0; c < 3; ++c) {
                std::snprintf(text, sizeof text, "%.7g", m.V(i, c) * scale);
                m.V(i, c) = static_cast<double>(std::strtof(text, nullptr));
            }
        const double height = m.V.col(1).maxCoeff() - m.V.col(1).minCoeff();
        const Prepared p = prepare_mesh(m);
        const Result r = run(p, sk);
        double sum = 0;
        for (const auto& [joint, at] : gt)
            sum += (r.input.row(sk.find(joint)).transpose() - scale * at).norm() / height;
        const auto held = std::count(r.embedding.pinned.begin(), r.embedding.pinned.end(), true);
        INFO("scale " << scale << ": weight " << r.embedding.bound_weight << ", " << r.embedding.expansions
                      << " expansions, " << held << " joints pinned, mean joint error " << sum / gt.size());
        if (scale < 1.0) CHECK(r.embedding.bound_weight > 0.0);
        CHECK(held >= 2);
        CHECK(sum / gt.size() < 0.05);
        for (Eigen::Index j = 0; j < r.unit.rows(); ++j)
            if (!sk.joints[static_cast<std::size_t>(j)].tip)
                CHECK(p.disc.field.distance(r.unit.row(j).transpose()) < 0.0);
    }
}

TEST_CASE("BrainStem jittered by 1e-7 of its box: every jitter rigs and the pinned second search holds") {
    if (!autorig::test::require_shared("characters")) return;
    // A jitter far below any file's precision moves a few of BrainStem's medial samples
    // (728-742 spheres) and with them the sphere a pin picks. Seeds 14 and 29 left every
    // pinned embedding pruned (the hips' or a leg root's nearest sphere reached the rest
    // only through a thin sphere the spine's path takes), and the rig failed: "every
    // embedding was pruned". Now 14 holds its pins with the 8 spheres nearest each; 29's
    // searches with every pin and every root all fail, and it kept its first pass (0.068)
    // until one limb group's pins were tried alone (its arm roots: 0.039).
    const Skeleton sk = template_skeleton("human");
    const Mesh original = load_mesh(character("brainstem.obj"));
    const auto gt = ground_truth("brainstem");
    const double height = original.V.col(1).maxCoeff() - original.V.col(1).minCoeff();
    const double box = (original.V.colwise().maxCoeff() - original.V.colwise().minCoeff()).maxCoeff();
    for (const unsigned seed : {14u, 29u}) {
        Mesh m = original;
        std::mt19937 gen(seed);
        for (Eigen::Index i = 0; i < m.V.rows(); ++i)
            for (int c = 0; c < 3; ++c) m.V(i, c) += (double(gen()) / 4294967296.0 * 2.0 - 1.0) * 1e-7 * box;
        const Prepared p = prepare_mesh(m);
        Result r;
        REQUIRE_NOTHROW(r = run(p, sk));
        double sum = 0, worst = 0;
        for (const auto& [joint, at] : gt) {
            const double e = (r.input.row(sk.find(joint)).transpose() - at).norm() / height;
            sum += e;
            worst = std::max(worst, e);
        }
        const auto held = std::count(r.embedding.pinned.begin(), r.embedding.pinned.end(), true);
        INFO("seed " << seed << ": mean joint error " << sum / gt.size() << ", worst " << worst << ", " << held
                     << " joints pinned");
        CHECK(worst < 0.2);
        for (Eigen::Index j = 0; j < r.unit.rows(); ++j)
            if (!sk.joints[static_cast<std::size_t>(j)].tip)
                CHECK(p.disc.field.distance(r.unit.row(j).transpose()) < 0.0);
        if (seed == 14) {
            CHECK(held >= 4); // both leg roots and the hips, at least
            CHECK(sum / gt.size() < 0.055);
        } else {
            CHECK(held >= 2);
            CHECK(sum / gt.size() < 0.05);
        }
    }
}

TEST_CASE("autorig embed writes a mesh-space skeleton, bad skeletons exit 2") {
    if (!autorig::test::require_shared("characters")) return;
    const std::string out = std::string(AUTORIG_TEST_OUT) + "/embed_cli.json";
    std::remove(out.c_str());
    const std::string cli = AUTORIG_CLI;
    std::string cmd = cli + " embed " + character("riggedfigure.obj") + " --skeleton human -o " + out + " -q";
    REQUIRE(std::system(cmd.c_str()) == 0);
    Skeleton sk = load_skeleton(out);
    CHECK(sk.space == SkeletonSpace::Mesh);
    CHECK(sk.joints.size() == template_skeleton("human").joints.size());
    // In the OBJ's units: the head is above the hips by a good part of 1.45 m.
    CHECK(sk.joints[sk.find("head")].position.y() - sk.joints[sk.find("hips")].position.y() > 0.3);

    // --json names the joints the limb-root pass fixed (and the wrists, and RiggedFigure's
    // elbow loops); a user's pin of one arm keeps that pair out of it, wrists and elbows
    // too (and stays where pinned).
    const std::string report = std::string(AUTORIG_TEST_OUT) + "/embed_cli_report.json";
    std::string cj =
        cli + " embed " + character("riggedfigure.obj") + " --skeleton human -o " + out + " --json > " + report;
    REQUIRE(std::system(cj.c_str()) == 0);
    {
        std::ifstream in(report);
        const nlohmann::json j = nlohmann::json::parse(in);
        std::vector<std::string> shape = j["placed_from_shape"].get<std::vector<std::string>>();
        std::sort(shape.begin(), shape.end());
        CHECK(shape == std::vector<std::string>{"head", "hips", "leftHand", "leftLowerArm", "leftLowerLeg",
                                                "leftUpperArm", "leftUpperLeg", "rightHand", "rightLowerArm",
                                                "rightLowerLeg", "rightUpperArm", "rightUpperLeg"});
    }
    cj = cli + " embed " + character("riggedfigure.obj") + " --skeleton human --pin leftUpperArm=0.15,1.07,0 -o " +
         out + " --json > " + report;
    REQUIRE(std::system(cj.c_str()) == 0);
    {
        std::ifstream in(report);
        const nlohmann::json j = nlohmann::json::parse(in);
        std::vector<std::string> shape = j["placed_from_shape"].get<std::vector<std::string>>();
        std::sort(shape.begin(), shape.end());
        CHECK(shape == std::vector<std::string>{"head", "hips", "leftLowerLeg", "leftUpperLeg", "rightLowerLeg",
                                                "rightUpperLeg"});
        const auto& p = j["positions"]["leftUpperArm"];
        CHECK(std::abs(p[0].get<double>() - 0.15) < 1e-9);
        CHECK(std::abs(p[1].get<double>() - 1.07) < 1e-9);
    }

    const std::string bad = std::string(AUTORIG_TEST_OUT) + "/cycle.json";
    {
        std::ofstream f(bad);
        f << R"({"joints": [{"name": "r", "parent": null, "position": [0,0,0]},
                 {"name": "a", "parent": "b", "position": [0,1,0]},
                 {"name": "b", "parent": "a", "position": [0,2,0]}]})";
    }
    std::string c2 =
        cli + " embed " + character("riggedfigure.obj") + " --skeleton " + bad + " -o " + out + "2 -q 2>/dev/null";
    int rc = std::system(c2.c_str());
    CHECK(WEXITSTATUS(rc) == 2);
}
