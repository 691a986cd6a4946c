// Evaluation against an artist's rig (autorig eval): joint errors, part agreement,
// RigNet's chamfer metrics, vertex matching, and the CLI on a real rig.
#include <catch2/catch.hpp>

#include "autorig/core/errors.h"
#include "autorig/io/gltf_export.h"
#include "autorig/tools/eval.h"

#include "character_rig.h"
#include "test_util.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

using namespace autorig;
using autorig::test::out;
using autorig::test::quote;
using autorig::test::require_shared;
using autorig::test::run_cli;
using autorig::test::shared_data;

namespace {

Skeleton chain(const std::vector<Vec3>& points) {
    Skeleton s;
    s.space = SkeletonSpace::Mesh;
    for (std::size_t i = 0; i < points.size(); ++i) {
        Joint j;
        j.name = "j" + std::to_string(i);
        j.parent = static_cast<int>(i) - 1;
        j.position = points[i];
        s.joints.push_back(j);
    }
    return s;
}

Points points_of(const Skeleton& s) {
    Points P(static_cast<Eigen::Index>(s.joints.size()), 3);
    for (std::size_t i = 0; i < s.joints.size(); ++i)
        P.row(static_cast<Eigen::Index>(i)) = s.joints[i].position.transpose();
    return P;
}

// The artist's own rig with its mapped joints renamed to their template roles.
Rig artist_rig(const std::string& name) {
    return autorig_test::character_rig(autorig::test::shared_data_dir(), name, true);
}

std::string reference(const std::string& name) { return shared_data("characters/" + name); }

} // namespace

TEST_CASE("chamfer metrics on hand-made joint sets") {
    // A: (0,0,0)-(1,0,0); B: (0,0,0)-(1,1,0).
    const Skeleton a = chain({{0, 0, 0}, {1, 0, 0}});
    const Skeleton b = chain({{0, 0, 0}, {1, 1, 0}});
    // J2J: A->B: (0 + 1)/2, B->A: (0 + 1)/2.
    CHECK(chamfer_joint_to_joint(points_of(a), points_of(b)) == Approx(0.5).epsilon(1e-12));
    // J2B: A's joints to B's bone: 0 and 1/sqrt(2); B's joints to A's bone: 0 and 1.
    CHECK(chamfer_joint_to_bone(a, b) == Approx(0.5 * (0.5 / std::sqrt(2.0) + 0.5)).epsilon(1e-12));
    CHECK(chamfer_joint_to_bone(b, a) == Approx(chamfer_joint_to_bone(a, b)).epsilon(1e-12));

    // Parallel bones 0.3 apart: every joint and every bone sample is 0.3 from the other.
    const Skeleton c = chain({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}});
    const Skeleton d = chain({{0, 0.3, 0}, {1, 0.3, 0}, {2, 0.3, 0}});
    CHECK(chamfer_joint_to_joint(points_of(c), points_of(d)) == Approx(0.3).epsilon(1e-12));
    CHECK(chamfer_joint_to_bone(c, d) == Approx(0.3).epsilon(1e-12));
    CHECK(chamfer_bone_to_bone(c, d, 0.01) == Approx(0.3).epsilon(1e-12));
    // Identical skeletons: all zero.
    CHECK(chamfer_joint_to_joint(points_of(c), points_of(c)) == 0.0);
    CHECK(chamfer_joint_to_bone(c, c) == 0.0);
    CHECK(chamfer_bone_to_bone(c, c, 0.01) == 0.0);

    // A joint in the middle of the other's bone: J2B 0 for it, J2J not.
    const Skeleton e = chain({{0, 0, 0}, {2, 0, 0}});
    const Skeleton f = chain({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}});
    CHECK(chamfer_joint_to_bone(e, f) == 0.0);
    // f -> e: 0, 1, 0 (mean 1/3); e -> f: 0, 0.
    CHECK(chamfer_joint_to_joint(points_of(e), points_of(f)) == Approx(0.5 * (1.0 / 3.0)).epsilon(1e-12));

    CHECK_THROWS_AS(chamfer_bone_to_bone(c, d, 0.0), InputError);
    CHECK_THROWS_AS(chamfer_joint_to_joint(Points(0, 3), points_of(c)), InputError);
}

TEST_CASE("the artist's own joints and weights score perfectly, a moved joint shows its distance") {
    if (!require_shared("characters")) return;
    for (const std::string name : {"cesiumman", "fox"}) {
        INFO(name);
        const Reference ref = load_reference(reference(name));
        const Rig rig = artist_rig(name);
        const EvalReport r = evaluate_rig(rig.skeleton, rig.weights, ref);
        CHECK(r.missing.empty());
        CHECK(r.joints.size() == reference_parts(ref).size());
        CHECK(r.mean_error == 0.0);
        CHECK(r.max_error == 0.0);
        CHECK(r.embedded_ok);
        CHECK(r.parts.agreement == Approx(1.0).epsilon(1e-12));
        CHECK(r.parts.l1 == Approx(0.0).margin(1e-12));
        CHECK(r.cd_j2j == 0.0);
        CHECK(r.cd_j2b == Approx(0.0).margin(1e-12));
        CHECK(r.cd_b2b == Approx(0.0).margin(1e-12));
        CHECK(r.zero_weight_vertices == 0);
        CHECK(r.max_influences == 4); // the artists' files use 4 influences
        CHECK(r.height == Approx(ref.mesh.V.col(1).maxCoeff() - ref.mesh.V.col(1).minCoeff()));

        // Move one joint by 5% of the height: exactly that error, for that joint only.
        Skeleton moved = rig.skeleton;
        const std::string joint = name == "fox" ? "leftFrontFoot" : "leftHand";
        moved.joints[static_cast<std::size_t>(moved.find(joint))].position += Vec3(0.0, 0.0, 0.05 * r.height);
        const EvalReport m = evaluate_rig(moved, rig.weights, ref);
        CHECK(m.max_error == Approx(0.05).epsilon(1e-9));
        CHECK(m.max_joint == joint);
        CHECK(m.mean_error == Approx(0.05 / static_cast<double>(m.joints.size())).epsilon(1e-9));
        CHECK(m.median_error == 0.0);
        CHECK(m.embedded_ok);
        CHECK(m.cd_j2j > 0.0);
        // Beyond the tolerance: not embedded.
        moved.joints[static_cast<std::size_t>(moved.find(joint))].position += Vec3(0.0, 0.0, 0.06 * r.height);
        const EvalReport far = evaluate_rig(moved, rig.weights, ref);
        CHECK(far.max_error == Approx(0.11).epsilon(1e-9));
        CHECK_FALSE(far.embedded_ok);
        EvalOptions loose;
        loose.embedded_tolerance = 0.2;
        CHECK(evaluate_rig(moved, rig.weights, ref, loose).embedded_ok);

        // A mapped joint the rig does not have: reported missing, not embedded.
        Skeleton renamed = rig.skeleton;
        renamed.joints[static_cast<std::size_t>(renamed.find("head"))].name = "something else";
        const EvalReport miss = evaluate_rig(renamed, rig.weights, ref);
        REQUIRE(miss.missing.size() == 1);
        CHECK(miss.missing[0] == "head");
        CHECK_FALSE(miss.embedded_ok);
    }
}

TEST_CASE("one weightless vertex and swapped sides are counted") {
    if (!require_shared("characters")) return;
    const Reference ref = load_reference(reference("cesiumman"));
    Rig rig = artist_rig("cesiumman");
    Weights W = rig.weights;
    for (Weights::InnerIterator it(W, 7); it; ++it) it.valueRef() = 0.0;
    const EvalReport r = evaluate_rig(rig.skeleton, W, ref);
    CHECK(r.zero_weight_vertices == 1);
    CHECK(r.parts.agreement < 1.0);
    // Left and right legs swapped by name: the legs' parts disagree everywhere.
    Skeleton swapped = rig.skeleton;
    for (const char* suffix : {"UpperLeg", "LowerLeg", "Foot", "Toes"})
        std::swap(swapped.joints[static_cast<std::size_t>(swapped.find(std::string("left") + suffix))].name,
                  swapped.joints[static_cast<std::size_t>(swapped.find(std::string("right") + suffix))].name);
    const EvalReport s = evaluate_rig(swapped, rig.weights, ref);
    const std::vector<std::string> parts = reference_parts(ref);
    for (std::size_t p = 0; p < parts.size(); ++p) {
        INFO(parts[p]);
        const bool leg = parts[p].find("Leg") != std::string::npos || parts[p].find("Foot") != std::string::npos ||
                         parts[p].find("Toes") != std::string::npos;
        if (leg)
            CHECK(s.parts.part_agreement[p] == 0.0);
        else if (s.parts.part_area[p] > 0.0)
            CHECK(s.parts.part_agreement[p] == Approx(1.0));
    }
    CHECK(s.parts.l1 > 0.2);
    CHECK(s.max_error > 0.05); // mirrored legs: each joint sits on the other side
}

TEST_CASE("rig vertices match the reference's by position, in any order") {
    if (!require_shared("characters")) return;
    const Reference ref = load_reference(reference("cesiumman"));
    const Eigen::Index n = ref.mesh.V.rows();
    // Same order: the identity.
    const std::vector<int> id = match_rig_vertices(ref.mesh.V, ref, "same.glb");
    for (Eigen::Index i = 0; i < n; ++i) REQUIRE(id[static_cast<std::size_t>(i)] == i);
    // Reversed order plus an extra vertex: each reference vertex finds its own position.
    Points R(n + 1, 3);
    for (Eigen::Index i = 0; i < n; ++i) R.row(n - 1 - i) = ref.mesh.V.row(i);
    R.row(n) = Eigen::RowVector3d(10, 10, 10);
    const std::vector<int> rev = match_rig_vertices(R, ref, "reversed.glb");
    for (Eigen::Index i = 0; i < n; ++i) {
        const int g = rev[static_cast<std::size_t>(i)];
        REQUIRE(g >= 0);
        REQUIRE((R.row(g) - ref.mesh.V.row(i)).norm() == 0.0);
    }
    // The weights follow the match.
    Weights W(n + 1, 2);
    W.insert(n - 1, 1) = 1.0; // rig vertex n-1 = reference vertex 0
    const Weights Wr = weights_for_reference(W, rev);
    CHECK(Wr.rows() == n);
    CHECK(Wr.coeff(0, 1) == 1.0);
    CHECK(Wr.coeff(1, 1) == 0.0);
    // Another mesh (moved by 1% of the height): no match, an error naming the file.
    Points moved = ref.mesh.V;
    moved.col(0).array() += 0.01 * reference_height(ref);
    try {
        (void)match_rig_vertices(moved, ref, "other.glb");
        FAIL("no error for another mesh");
    } catch (const InputError& e) {
        CHECK(std::string(e.what()).find("other.glb") != std::string::npos);
    }
}

TEST_CASE("artist weights through a saved glb: same scores within float precision") {
    if (!require_shared("characters")) return;
    const Reference ref = load_reference(reference("cesiumman"));
    const std::string glb = out("eval_artist_cesiumman.glb");
    save_gltf(glb, artist_rig("cesiumman"));
    const Rig back = load_rigged_gltf(glb);
    const EvalReport r = evaluate_rig(
        back.skeleton, weights_for_reference(back.weights, match_rig_vertices(back.mesh.V, ref, glb)), ref);
    CHECK(r.max_error < 1e-6);
    CHECK(r.parts.agreement == Approx(1.0).epsilon(1e-6));
    CHECK(r.parts.l1 < 1e-5);
    CHECK(r.cd_j2b < 1e-6);

    const auto res = run_cli("eval " + quote(glb) + " --reference " + quote(reference("cesiumman")) + " --json");
    INFO(res.err);
    REQUIRE(res.exit_code == 0);
    const auto j = nlohmann::json::parse(res.out);
    CHECK(j["embedded_ok"].get<bool>());
    CHECK(j["joint_error"]["max"].get<double>() < 1e-6);
    CHECK(j["part_agreement"].get<double>() == Approx(1.0).epsilon(1e-6));
}

TEST_CASE("autorig eval on an autorig rig of CesiumMan: embedded, sensible numbers") {
    if (!require_shared("characters")) return;
    const std::string glb = out("eval_cesiumman.glb");
    {
        const auto rig =
            run_cli("rig " + quote(shared_data("characters/cesiumman.obj")) + " -o " + quote(glb) + " --quiet");
        INFO(rig.err);
        REQUIRE(rig.exit_code == 0);
    }
    const auto res = run_cli("eval " + quote(glb) + " --reference " + quote(reference("cesiumman")) + " --json");
    INFO(res.err);
    REQUIRE(res.exit_code == 0);
    const auto j = nlohmann::json::parse(res.out);
    INFO(j.dump(1));
    CHECK(j["embedded_ok"].get<bool>());
    CHECK(j["missing_joints"].empty());
    CHECK(j["joints"].size() == 18);
    const double mean = j["joint_error"]["mean"].get<double>(), median = j["joint_error"]["median"].get<double>(),
                 max = j["joint_error"]["max"].get<double>();
    CHECK(mean > 0.0);
    CHECK(mean <= max);
    CHECK(median <= max);
    CHECK(max <= 0.10);
    CHECK(j["part_agreement"].get<double>() > 0.8);
    CHECK(j["part_agreement"].get<double>() <= 1.0);
    CHECK(j["part_l1"].get<double>() > 0.0);
    CHECK(j["part_l1"].get<double>() < 0.6);
    for (const char* k : {"cd_j2j", "cd_j2b", "cd_b2b"}) {
        INFO(k);
        CHECK(j[k].get<double>() > 0.0);
        CHECK(j[k].get<double>() < 0.1);
    }
    CHECK(j["cd_j2b"].get<double>() <= j["cd_j2j"].get<double>()); // a bone passes through every joint
    CHECK(j["zero_weight_vertices"].get<long long>() == 0);
    CHECK(j["max_influences"].get<int>() >= 2);
    CHECK(j["max_influences"].get<int>() <= 4);
    CHECK(j["height"].get<double>() == Approx(1.50655).epsilon(1e-3));

    // The text table says the same.
    const auto text = run_cli("eval " + quote(glb) + " --reference " + quote(shared_data("characters/cesiumman.obj")));
    REQUIRE(text.exit_code == 0);
    CHECK(text.out.find("embedded ok      yes") != std::string::npos);
    CHECK(text.out.find("leftUpperArm") != std::string::npos);

    SECTION("bad inputs exit 2 and name the file") {
        const auto missing =
            run_cli("eval " + quote(out("no_such_rig.glb")) + " --reference " + quote(reference("cesiumman")));
        CHECK(missing.exit_code == 2);
        CHECK(missing.err.find("no_such_rig.glb") != std::string::npos);
        const auto no_ref = run_cli("eval " + quote(glb) + " --reference " + quote(shared_data("characters/nobody")));
        CHECK(no_ref.exit_code == 2);
        CHECK(no_ref.err.find("nobody") != std::string::npos);
        const auto other = run_cli("eval " + quote(glb) + " --reference " + quote(reference("brainstem")));
        CHECK(other.exit_code == 2);
        CHECK(other.err.find("eval_cesiumman.glb") != std::string::npos);
        const auto not_gltf = run_cli("eval " + quote(shared_data("characters/cesiumman.obj")) + " --reference " +
                                      quote(reference("cesiumman")));
        CHECK(not_gltf.exit_code == 2);
        CHECK(not_gltf.err.find("cesiumman.obj") != std::string::npos);
        const auto tol =
            run_cli("eval " + quote(glb) + " --reference " + quote(reference("cesiumman")) + " --tolerance 0");
        CHECK(tol.exit_code == 2);
        const auto usage = run_cli("eval " + quote(glb));
        CHECK(usage.exit_code == 1); // --reference is required: a usage error
    }
}

TEST_CASE("RiggedFigure from its raw OBJ and from its original glb: the issue's 65 percent part agreement") {
    if (!require_shared("characters")) return;
    // Issue 8's target for RiggedFigure's own embedding, over its two files. Its limbs are
    // low-poly boxes whose only vertices between shoulder and wrist are the elbow loops
    // (limb_roots.h find_limb_loops). A box part's agreement is all or nothing: a lower leg
    // flips whole for a joint shift of a thousandth of the height, so one file may fall a
    // little short while the joints stay where the artist's are.
    double sum = 0.0;
    for (const char* input : {"riggedfigure.obj", "riggedfigure.orig.glb"}) {
        INFO(input);
        const std::string glb = out(std::string("eval_target_") + input + ".glb");
        const auto rig = run_cli("rig " + quote(shared_data(std::string("characters/") + input)) +
                                 " --skeleton human -o " + quote(glb) + " --quiet");
        INFO(rig.err);
        REQUIRE(rig.exit_code == 0);
        const auto res = run_cli("eval " + quote(glb) + " --reference " + quote(reference("riggedfigure")) + " --json");
        INFO(res.err);
        REQUIRE(res.exit_code == 0);
        const auto j = nlohmann::json::parse(res.out);
        CHECK(j["embedded_ok"].get<bool>());
        CHECK(j["joint_error"]["mean"].get<double>() <= 0.02);
        CHECK(j["part_agreement"].get<double>() >= 0.6);
        sum += j["part_agreement"].get<double>();
    }
    CHECK(sum / 2 >= 0.65);
}

TEST_CASE("the height is the reference's extent along the manifest's up axis") {
    // A box 0.4 wide (X), 0.3 deep (Y) and 2 tall along Z: a Z-up character.
    namespace fs = std::filesystem;
    const std::string dir = out("eval_up_axis");
    fs::remove_all(dir);
    fs::create_directories(dir);
    auto write = [&](const std::string& name, const std::string& text) { std::ofstream(dir + "/" + name) << text; };
    std::string obj;
    for (int i = 0; i < 8; ++i)
        obj += "v " + std::to_string(i & 1 ? 0.4 : 0.0) + " " + std::to_string(i & 2 ? 0.3 : 0.0) + " " +
               std::to_string(i & 4 ? 2.0 : 0.0) + "\n";
    obj +=
        "f 1 3 2\nf 2 3 4\nf 5 6 7\nf 6 8 7\nf 1 2 5\nf 2 6 5\nf 3 7 4\nf 4 7 8\nf 1 5 3\nf 3 5 7\nf 2 4 6\nf 4 8 6\n";
    write("box.obj", obj);
    write("box.joints.json", R"({"joints": [{"name": "root", "parent": -1, "position": [0.2, 0.15, 0.5]},
                                           {"name": "top", "parent": 0, "position": [0.2, 0.15, 1.5]}]})");
    std::string rows;
    for (int i = 0; i < 8; ++i) rows += std::string(i ? "," : "") + (i & 4 ? "[[1, 1.0]]" : "[[0, 1.0]]");
    write("box.weights.json", R"({"joint_names": ["root", "top"], "vertices": [)" + rows + "]}");
    write("box.map.json", R"({"template": "human", "joints": {"hips": "root", "head": "top"}})");

    // No manifest: +Y, the depth.
    const Reference flat = load_reference(dir + "/box");
    CHECK(flat.up == Axis::PosY);
    CHECK(reference_height(flat) == Approx(0.3));

    write("manifest.json", R"({"items": {"box": {"up": "Z"}, "other": {"up": "X"}}})");
    const Reference tall = load_reference(dir + "/box");
    CHECK(tall.up == Axis::PosZ);
    CHECK(reference_height(tall) == Approx(2.0));
    // A joint moved by 0.1 along X is 5 % of this height (it would read 33 % against the depth).
    Skeleton rig = tall.skeleton;
    rig.joints[0].name = "hips";
    rig.joints[1].name = "head";
    rig.joints[1].position.x() += 0.1;
    const EvalReport r = evaluate_rig(rig, tall.weights, tall);
    CHECK(r.height == Approx(2.0));
    CHECK(r.max_error == Approx(0.05));

    write("manifest.json", R"({"items": {"box": {"up": "sideways"}}})");
    CHECK_THROWS_WITH(load_reference(dir + "/box"), Catch::Contains("manifest.json") && Catch::Contains("box"));
}
