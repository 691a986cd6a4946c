// Skeleton templates, validation and skeleton files.
#include "autorig/core/errors.h"
#include "autorig/core/skeleton.h"
#include "autorig/embed/templates.h"
#include "autorig/io/skeleton_io.h"
#include "test_util.h"

#include <catch2/catch.hpp>

#include <cstdio>
#include <fstream>
#include <set>
#include <string>

using namespace autorig;

namespace {

std::string out_path(const std::string& name) { return std::string(AUTORIG_TEST_OUT) + "/" + name; }

void write_text(const std::string& path, const std::string& text) {
    std::ofstream f(path, std::ios::binary);
    f << text;
}

int count_non_tips(const Skeleton& sk) {
    int n = 0;
    for (const Joint& j : sk.joints) n += j.tip ? 0 : 1;
    return n;
}

std::string pinocchio_data(const std::string& file) {
    return autorig::test::shared_data("pinocchio/skeletons/" + file);
}

} // namespace

TEST_CASE("built-in templates are valid, hips-rooted and use the documented names") {
    for (const std::string& name : template_names()) {
        Skeleton sk = template_skeleton(name);
        INFO(name);
        REQUIRE_NOTHROW(validate_skeleton(sk, name));
        CHECK(sk.space == SkeletonSpace::Template);
        CHECK(sk.joints[0].name == "hips");
        CHECK(sk.joints[0].parent == -1);
        // Every chain ends in a weightless tip, and only chain ends are tips.
        std::vector<int> leaves = leaf_joints(sk);
        std::set<int> leaf_set(leaves.begin(), leaves.end());
        for (int i = 0; i < static_cast<int>(sk.joints.size()); ++i)
            CHECK(sk.joints[i].tip == (leaf_set.count(i) == 1));
        // Feet are the lowest joints.
        double lo = 1e9;
        for (const Joint& j : sk.joints) lo = std::min(lo, j.position.y());
        int feet = 0;
        for (const Joint& j : sk.joints)
            if (j.foot) {
                ++feet;
                CHECK(j.position.y() < lo + 0.02);
            }
        CHECK(feet >= 2);
        CHECK(sk.joints[0].fat);
    }
    Skeleton human = template_skeleton("human");
    CHECK(count_non_tips(human) == 18);
    for (const char* n :
         {"hips",         "spine",        "chest",         "head",          "leftUpperLeg",  "leftLowerLeg",
          "leftFoot",     "leftToes",     "rightUpperLeg", "rightLowerLeg", "rightFoot",     "rightToes",
          "leftUpperArm", "leftLowerArm", "leftHand",      "rightUpperArm", "rightLowerArm", "rightHand",
          "headTop",      "leftHandTip",  "rightHandTip",  "leftToesTip",   "rightToesTip"})
        CHECK(human.find(n) >= 0);
    Skeleton quad = template_skeleton("quadruped");
    CHECK(count_non_tips(quad) == 18);
    for (const char* n :
         {"hips", "spine", "chest", "neck", "head", "tail", "leftFrontUpperLeg", "leftFrontLowerLeg", "leftFrontFoot",
          "rightFrontUpperLeg", "rightFrontLowerLeg", "rightFrontFoot", "leftHindUpperLeg", "leftHindLowerLeg",
          "leftHindFoot", "rightHindUpperLeg", "rightHindLowerLeg", "rightHindFoot"})
        CHECK(quad.find(n) >= 0);
    CHECK_THROWS_AS(template_skeleton("octopus"), InputError);
}

TEST_CASE("templates: the head, hands and toes own their skin, left is +X, pairs mirror") {
    for (const std::string& name : template_names()) {
        Skeleton sk = template_skeleton(name);
        INFO(name);
        // The head has exactly one child, a tip: rotating it moves nothing else.
        int head = sk.find("head");
        REQUIRE(head >= 0);
        std::vector<int> kids = sk.children(head);
        REQUIRE(kids.size() == 1);
        CHECK(sk.joints[kids[0]].tip);
        CHECK(!sk.joints[head].tip);
        int pairs = 0;
        for (int i = 0; i < static_cast<int>(sk.joints.size()); ++i) {
            const Joint& j = sk.joints[i];
            if (j.name.rfind("left", 0) == 0) {
                CHECK(j.position.x() > 0);
                REQUIRE(j.symmetric >= 0);
                const Joint& r = sk.joints[j.symmetric];
                CHECK(r.name == "right" + j.name.substr(4));
                CHECK(r.position.x() == Approx(-j.position.x()));
                CHECK(r.position.y() == Approx(j.position.y()));
                CHECK(r.position.z() == Approx(j.position.z()));
                ++pairs;
            }
        }
        CHECK(pairs >= 8);
    }
    for (const char* hand : {"leftHand", "rightHand", "leftToes", "rightToes"}) {
        Skeleton sk = template_skeleton("human");
        std::vector<int> kids = sk.children(sk.find(hand));
        REQUIRE(kids.size() == 1);
        CHECK(sk.joints[kids[0]].tip);
    }
    // Facing +Z: toes ahead of the ankles, the quadruped's head ahead of its tail.
    Skeleton human = template_skeleton("human");
    CHECK(human.joints[human.find("leftToesTip")].position.z() > human.joints[human.find("leftFoot")].position.z());
    Skeleton quad = template_skeleton("quadruped");
    CHECK(quad.joints[quad.find("head")].position.z() > quad.joints[quad.find("tail")].position.z());
}

TEST_CASE("JSON skeleton files round-trip") {
    for (const std::string& name : template_names()) {
        Skeleton sk = template_skeleton(name);
        const std::string path = out_path("roundtrip_" + name + ".json");
        save_skeleton(path, sk);
        Skeleton back = load_skeleton(path);
        REQUIRE(back.joints.size() == sk.joints.size());
        CHECK(back.name == sk.name);
        CHECK(back.space == sk.space);
        for (std::size_t i = 0; i < sk.joints.size(); ++i) {
            const Joint& a = sk.joints[i];
            const Joint& b = back.joints[i];
            CHECK(a.name == b.name);
            CHECK(a.parent == b.parent);
            CHECK(a.symmetric == b.symmetric);
            CHECK(a.foot == b.foot);
            CHECK(a.fat == b.fat);
            CHECK(a.tip == b.tip);
            CHECK((a.position - b.position).norm() == 0.0);
        }
    }
    Skeleton mesh = template_skeleton("human");
    mesh.space = SkeletonSpace::Mesh;
    save_skeleton(out_path("mesh_space.json"), mesh);
    CHECK(load_skeleton(out_path("mesh_space.json")).space == SkeletonSpace::Mesh);
}

TEST_CASE("JSON skeletons are put parents first and validated") {
    // Children listed before their parents, symmetry named on one side only.
    const std::string ok = R"({"name": "arm", "joints": [
        {"name": "hand", "parent": "elbow", "position": [2, 0, 0]},
        {"name": "root", "parent": null, "position": [0, 0, 0], "fat": true},
        {"name": "elbow", "parent": "root", "position": [1, 0, 0], "symmetric": "relbow"},
        {"name": "relbow", "parent": "root", "position": [-1, 0, 0]}]})";
    Skeleton sk = parse_skeleton_json(ok, "ok.json");
    REQUIRE(sk.joints.size() == 4);
    CHECK(sk.joints[0].name == "root");
    for (std::size_t i = 1; i < sk.joints.size(); ++i) CHECK(sk.joints[i].parent < static_cast<int>(i));
    CHECK(sk.joints[sk.find("hand")].parent == sk.find("elbow"));
    CHECK(sk.joints[sk.find("relbow")].symmetric == sk.find("elbow"));
    CHECK(sk.joints[sk.find("hand")].tip); // no children, no "tip" given
    CHECK(!sk.joints[sk.find("elbow")].tip);
    CHECK(sk.joints[0].fat);

    auto fails = [](const std::string& text, const std::string& what) {
        try {
            parse_skeleton_json(text, "bad.json");
        } catch (const InputError& e) {
            std::string msg = e.what();
            INFO(msg);
            CHECK(msg.find("bad.json") == 0);
            CHECK(msg.find(what) != std::string::npos);
            CHECK(e.exit_code() == 2);
            return;
        }
        FAIL("no InputError for " << what);
    };
    fails(R"({"joints": [{"name": "a", "parent": "b", "position": [0,0,0]},
                         {"name": "b", "parent": "a", "position": [0,1,0]},
                         {"name": "r", "parent": null, "position": [0,0,0]}]})",
          "cycle");
    fails(R"({"joints": [{"name": "a", "parent": null, "position": [0,0,0]},
                         {"name": "b", "parent": "zz", "position": [0,1,0]}]})",
          "missing parent");
    fails(R"({"joints": [{"name": "a", "parent": null, "position": [0,0,0]},
                         {"name": "a", "parent": "a", "position": [0,1,0]}]})",
          "duplicate");
    fails(R"({"joints": [{"name": "a", "parent": null, "position": [0,0,0]}]})", "at least two joints");
    fails(R"({"joints": [{"name": "a", "parent": null, "position": [0,0,0]},
                         {"name": "b", "parent": null, "position": [0,1,0]}]})",
          "two roots");
    fails(R"({"joints": [{"name": "a", "parent": null, "position": [0,0]},
                         {"name": "b", "parent": "a", "position": [0,1,0]}]})",
          "position");
    fails(R"({"joints": [ )", "not valid JSON at line 1, column");
    // An index of 2^64 - 1 is out of range, not -1 (the root) after a wrap.
    fails(R"({"joints": [{"name": "a", "parent": null, "position": [0,0,0]},
                         {"name": "b", "parent": 18446744073709551615, "position": [0,1,0]}]})",
          "out of range");
    fails(R"({"joints": [{"name": "a", "parent": null, "position": [0,0,0]},
                         {"name": "b", "parent": 7, "position": [0,1,0]}]})",
          "out of range");
    CHECK_THROWS_AS(load_skeleton(out_path("does_not_exist.json")), InputError);
}

TEST_CASE("Pinocchio's original text format") {
    // Pinocchio's human proportions, listed in an order that is not parents first.
    const std::string text = "lknee -0.15 -0.35 0 lthigh\n"
                             "hips 0 0 0 -1\n"
                             "shoulders 0 0.5 0 hips\n"
                             "head 0 0.7 0 shoulders\n"
                             "lthigh -0.1 0 0 hips\n"
                             "rthigh 0.1 0 0 hips\n"
                             "rknee 0.15 -0.35 0 rthigh\n"
                             "lfoot -0.15 -0.8 0.1 lknee\n"
                             "rfoot 0.15 -0.8 0.1 rknee\n";
    const std::string path = out_path("pinocchio_plain.txt");
    write_text(path, text);
    Skeleton sk = load_skeleton(path);
    REQUIRE(sk.joints.size() == 9);
    CHECK(sk.joints[0].name == "hips");
    for (std::size_t i = 1; i < sk.joints.size(); ++i) CHECK(sk.joints[i].parent < static_cast<int>(i));
    CHECK(sk.joints[sk.find("lknee")].position.y() == Approx(-0.35));
    // Symmetry and feet are inferred.
    CHECK(sk.joints[sk.find("lthigh")].symmetric == sk.find("rthigh"));
    CHECK(sk.joints[sk.find("lknee")].symmetric == sk.find("rknee"));
    CHECK(sk.joints[sk.find("lfoot")].foot);
    CHECK(sk.joints[sk.find("rfoot")].foot);
    CHECK(!sk.joints[sk.find("head")].foot);
    CHECK(sk.joints[sk.find("head")].tip);

    write_text(out_path("pinocchio_cycle.txt"), "a 0 0 0 -1\nb 0 1 0 c\nc 0 2 0 b\n");
    CHECK_THROWS_AS(load_skeleton(out_path("pinocchio_cycle.txt")), InputError);
    write_text(out_path("pinocchio_badnum.txt"), "a 0 0 0 -1\nb 0 1x 0 a\n");
    CHECK_THROWS_AS(load_skeleton(out_path("pinocchio_badnum.txt")), InputError);
    write_text(out_path("pinocchio_one.txt"), "a 0 0 0 -1\n");
    CHECK_THROWS_AS(load_skeleton(out_path("pinocchio_one.txt")), InputError);
}

TEST_CASE("the extended text format of the Pinocchio skeleton files") {
    if (!autorig::test::require_shared("pinocchio")) return;
    Skeleton kinect = load_skeleton(pinocchio_data("Human-Kinect-1.txt"));
    REQUIRE(kinect.joints.size() == 20);
    CHECK(kinect.joints[0].name == "HipCenter");
    const auto& J = kinect.joints;
    auto P = [&](const char* n) { return J[kinect.find(n)].position; };
    // Offsets accumulate down the chains; axes become +Y up, +Z forward, left +X.
    CHECK(J[kinect.find("Head")].parent == kinect.find("ShoulderCenter"));
    CHECK(J[kinect.find("ElbowLeft")].parent == kinect.find("ShoulderLeft"));
    CHECK(P("Head").y() > P("ShoulderCenter").y());
    CHECK(P("ShoulderCenter").y() > P("HipCenter").y());
    CHECK(P("KneeLeft").y() < P("HipLeft").y());
    CHECK(P("AnkleLeft").y() < P("KneeLeft").y());
    CHECK(P("ShoulderLeft").x() > 0);
    CHECK(P("HandLeft").x() > P("ElbowLeft").x());
    CHECK(P("FootLeft").z() > P("AnkleLeft").z()); // toes forward
    CHECK(P("AnkleLeft").y() == Approx(16.0 - 1.1 - 6.8 - 6.8));
    CHECK(J[kinect.find("ShoulderLeft")].symmetric == kinect.find("ShoulderRight"));
    CHECK(J[kinect.find("HandLeft")].symmetric == kinect.find("HandRight"));
    CHECK(J[kinect.find("FootLeft")].foot);
    CHECK(J[kinect.find("FootRight")].foot);
    CHECK(!J[kinect.find("HandLeft")].foot);
    for (const char* f : {"Centaur-01.txt", "Egoboo-01.txt", "Quadruped-01.txt"}) {
        INFO(f);
        Skeleton sk = load_skeleton(pinocchio_data(f));
        CHECK_NOTHROW(validate_skeleton(sk));
        CHECK(sk.joints.size() >= 13);
    }
    CHECK(load_skeleton(pinocchio_data("Centaur-01.txt")).joints.size() == 27);
    CHECK(load_skeleton(pinocchio_data("Quadruped-01.txt")).joints.size() == 18);
}

TEST_CASE("skeleton_from_argument takes a template name or a path") {
    CHECK(skeleton_from_argument("horse").name == "horse");
    save_skeleton(out_path("arg.json"), template_skeleton("centaur"));
    CHECK(skeleton_from_argument(out_path("arg.json")).name == "centaur");
    CHECK_THROWS_AS(skeleton_from_argument(out_path("nope.json")), InputError);
}
