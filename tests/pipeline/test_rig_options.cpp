// The rig options' one table (rig_options.h): every option survives JSON and back, the
// values keep the spellings docs/batch.md gives them, and ranges are checked on the way in.
#include "autorig/core/errors.h"
#include "autorig/pipeline/rig_options.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <set>

using namespace autorig;
using nlohmann::json;

TEST_CASE("every rig option set away from its default survives JSON and back") {
    RigOptions o;
    o.skeleton = "quadruped";
    o.joints = "joints.json";
    o.reuse = "old.glb";
    o.pins = {{"head", Vec3(0.1, 1.7, -0.25)}, {"leftHand", Vec3(0.6, 1.0 / 3.0, 1e-9)}}; // JSON keeps them by name
    o.motion = "walk.bvh";
    o.joint_map = "map.json";
    o.names = "mixamo";
    o.prepare.up = Axis::NegZ;
    o.prepare.forward = Axis::PosX;
    o.prepare.allow_external_uris = true;
    o.max_influences = 7;
    o.format = OutputFormat::Pinocchio;
    o.penalty_weights = "penalty.json";

    // Each key of the table holds another value than the default's.
    const json defaults = json::parse(rig_options_to_json(RigOptions{}));
    const json set = json::parse(rig_options_to_json(o));
    std::set<std::string> keys;
    for_each_rig_option(o, [&](const RigOptionInfo& info, const auto&) { keys.insert(info.key); });
    for (const std::string& k : keys) {
        INFO(k);
        REQUIRE(set.contains(k));
        CHECK(set[k] != defaults.value(k, json()));
    }
    CHECK(set.size() == keys.size());

    const RigOptions back = rig_options_from_json(rig_options_to_json(o), RigOptions{}, "options.json");
    CHECK(back.skeleton == o.skeleton);
    CHECK(back.joints == o.joints);
    CHECK(back.reuse == o.reuse);
    REQUIRE(back.pins.size() == o.pins.size());
    for (std::size_t k = 0; k < o.pins.size(); ++k) {
        CHECK(back.pins[k].joint == o.pins[k].joint);
        CHECK(back.pins[k].position == o.pins[k].position);
    }
    CHECK(back.motion == o.motion);
    CHECK(back.joint_map == o.joint_map);
    CHECK(back.names == o.names);
    CHECK(back.prepare.up == o.prepare.up);
    CHECK(back.prepare.forward == o.prepare.forward);
    CHECK(back.prepare.allow_external_uris == o.prepare.allow_external_uris);
    CHECK(back.max_influences == o.max_influences);
    CHECK(back.format == o.format);
    CHECK(back.penalty_weights == o.penalty_weights);
    CHECK(rig_options_to_json(back) == rig_options_to_json(o));
}

TEST_CASE("rig option values keep the spellings of the sidecar format") {
    const json d = json::parse(rig_options_to_json(RigOptions{}));
    CHECK(d["up"] == "auto");
    CHECK(d["forward"] == "auto");
    CHECK(d["format"] == "gltf");
    CHECK_FALSE(d.contains("reuse")); // written only when set: older stamps lack it
    for (const char* a : {"x", "y", "z", "-x", "-y", "-z"}) {
        INFO(a);
        const RigOptions o = rig_options_from_json(std::string("{\"up\": \"") + a + "\"}", RigOptions{}, "s.rig.json");
        REQUIRE(o.prepare.up);
        CHECK(axis_vector(*o.prepare.up) == axis_vector(parse_axis(a)));
        CHECK(json::parse(rig_options_to_json(o))["up"] == a);
    }
    CHECK_FALSE(axis_from_text("auto"));
    CHECK_THROWS_AS(axis_from_text("sideways"), InputError);
}

TEST_CASE("rig option ranges are checked by one validation, from JSON and in code") {
    for (const char* bad :
         {R"({"max_influences": 0})", R"({"max_influences": 9})", R"({"max_influences": 2.5})", R"({"format": "fbx"})",
          R"({"up": 1})", R"({"pins": {"head": [1, 2]}})", R"({"skeletn": "human"})"}) {
        INFO(bad);
        try {
            (void)rig_options_from_json(bad, RigOptions{}, "cfg.json");
            FAIL("accepted");
        } catch (const InputError& e) {
            CHECK(std::string(e.what()).find("cfg.json") == 0);
        }
    }
    RigOptions o;
    for (int k = 1; k <= 8; ++k) {
        o.max_influences = k;
        CHECK_NOTHROW(validate_rig_options(o, "x"));
    }
    o.max_influences = 9;
    CHECK_THROWS_AS(validate_rig_options(o, "x"), InputError);
    o.max_influences = 0;
    CHECK_THROWS_AS(validate_rig_options(o, "x"), InputError);
}
