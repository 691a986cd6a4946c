// A new user's silent wrong results and names (issue 31): motions whose joint names say
// nothing, --joint-map, pins far off the mesh, and --names for engines that match by name.
#include "test_util.h"

#include "autorig/io/gltf_export.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

namespace fs = std::filesystem;
using namespace autorig::test;

namespace {

std::string fresh_dir(const std::string& name) { return fresh_out_dir("rough_edges/" + name); }

// A real capture with every joint renamed J0, J1, ...
std::string renamed_bvh(const std::string& src, const std::string& dst) {
    std::istringstream in(read_text(src));
    std::ostringstream o;
    std::string line;
    int k = 0;
    const std::regex joint(R"(^(\s*)(ROOT|JOINT)\s+.*?(\r?)$)");
    while (std::getline(in, line)) {
        std::smatch m;
        if (std::regex_match(line, m, joint))
            o << m[1] << m[2] << " J" << k++ << m[3] << "\n";
        else
            o << line << "\n";
    }
    return write_text(dst, o.str());
}

// The project's own humanoid and the joints it was built around (human template names), so
// that `rig --joints` gets to the motion and the names without an embedding.
struct Humanoid {
    std::string mesh, joints;
};
Humanoid humanoid(const std::string& dir) {
    Humanoid h{dir + "/humanoid.obj", dir + "/humanoid.joints.json"};
    const auto r = run_cli("example -q -o " + quote(h.mesh) + " --joints-out " + quote(h.joints));
    REQUIRE(r.exit_code == 0);
    return h;
}

std::vector<std::string> joint_names(const std::string& glb) {
    std::vector<std::string> names;
    for (const auto& j : autorig::load_rigged_gltf(glb).skeleton.joints) names.push_back(j.name);
    return names;
}

bool has(const std::vector<std::string>& v, const std::string& s) {
    return std::find(v.begin(), v.end(), s) != v.end();
}

} // namespace

TEST_CASE("rough edges: a motion whose joint names say nothing is mapped by structure") {
    if (!require_shared("motion")) return;
    const std::string d = fresh_dir("structure");
    const Humanoid h = humanoid(d);
    const std::string bvh = renamed_bvh(shared_data("motion/rokoko_jesse_dance.bvh"), d + "/nameless.bvh");
    const auto r = run_cli("rig " + quote(h.mesh) + " --joints " + quote(h.joints) + " --motion " + quote(bvh) +
                           " --json -o " + quote(d + "/out.glb"));
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    const auto j = nlohmann::json::parse(r.out);
    // Every bone of the rig is driven: no warning about undriven joints.
    for (const auto& w : j["warnings"]) CHECK(w.get<std::string>().find("no motion joint drives") == std::string::npos);

    SECTION("joints left without a motion joint are named in a warning") {
        const std::string chain =
            write_text(d + "/chain.bvh", "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation "
                                         "Xrotation Yrotation\n JOINT B\n {\n  OFFSET 0 1 0\n  "
                                         "CHANNELS 3 Zrotation Xrotation Yrotation\n  End Site\n  {\n "
                                         "  OFFSET 0 1 0\n  }\n }\n}\nMOTION\nFrames: 2\nFrame Time: "
                                         "0.033333\n0 0 0 0 0 0\n10 0 0 0 0 0\n");
        const auto c = run_cli("rig " + quote(h.mesh) + " --joints " + quote(h.joints) + " --motion " + quote(chain) +
                               " -o " + quote(d + "/chain.glb"));
        INFO(c.err);
        CHECK(c.exit_code == 0);
        CHECK(c.err.find("no motion joint drives") != std::string::npos);
        CHECK(c.err.find("leftUpperArm") != std::string::npos);
    }
    SECTION("--joint-map names them; a bad map is exit 2 naming the file") {
        const std::string map = write_text(d + "/map.json", R"({"J1": "spine", "J0": "hips"})");
        const auto ok = run_cli("rig " + quote(h.mesh) + " --joints " + quote(h.joints) + " --motion " + quote(bvh) +
                                " --joint-map " + quote(map) + " -q -o " + quote(d + "/mapped.glb"));
        INFO(ok.err);
        CHECK(ok.exit_code == 0);
        for (const std::string& bad : {std::string(R"({"J0": "hips",})"), std::string(R"(["hips"])"),
                                       std::string(R"({"J0": "pelvis"})"), std::string(R"({"NoSuch": "hips"})")}) {
            const std::string f = write_text(d + "/bad_map.json", bad);
            const auto r2 = run_cli("rig " + quote(h.mesh) + " --joints " + quote(h.joints) + " --motion " +
                                    quote(bvh) + " --joint-map " + quote(f) + " -o " + quote(d + "/bad.glb"));
            INFO(bad << "\n" << r2.err);
            CHECK(r2.exit_code == 2);
            CHECK(r2.err.rfind("autorig: error: " + f + ": ", 0) == 0);
            CHECK_FALSE(fs::exists(d + "/bad.glb"));
        }
    }
}

TEST_CASE("rough edges: a pin far outside the mesh is refused, saying where the mesh is") {
    const std::string d = fresh_dir("pin");
    const auto r = run_cli("rig " + quote(data("formats/shape.obj")) +
                           " -s human --up y --forward z --pin leftHand=5,5,5 -o " + quote(d + "/out.glb"));
    INFO(r.err);
    CHECK(r.exit_code == 2);
    CHECK(r.err.find("pin leftHand=5,5,5 is outside the mesh (box x ") != std::string::npos);
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    CHECK(fs::is_empty(d));
}

TEST_CASE("rough edges: --names writes Mixamo, Unity or VRM joint names") {
    const std::string d = fresh_dir("names");
    const Humanoid h = humanoid(d);
    const auto m = run_cli("rig " + quote(h.mesh) + " --joints " + quote(h.joints) + " --names mixamo -q -o " +
                           quote(d + "/mixamo.glb"));
    INFO(m.err);
    REQUIRE(m.exit_code == 0);
    const auto mixamo = joint_names(d + "/mixamo.glb");
    CHECK(has(mixamo, "mixamorig:Hips"));
    CHECK(has(mixamo, "mixamorig:LeftForeArm"));
    CHECK(has(mixamo, "mixamorig:RightUpLeg"));
    CHECK_FALSE(has(mixamo, "hips"));

    const auto u = run_cli("rig " + quote(h.mesh) + " --joints " + quote(h.joints) + " --names unity -o " +
                           quote(d + "/unity.glb"));
    REQUIRE(u.exit_code == 0);
    const auto unity = joint_names(d + "/unity.glb");
    CHECK(has(unity, "LeftUpperArm"));
    CHECK(has(unity, "Chest"));
    CHECK(has(unity, "headTop")); // no Unity bone: kept, and said
    CHECK(u.err.find("headTop") != std::string::npos);

    CHECK(
        run_cli("rig " + quote(h.mesh) + " --joints " + quote(h.joints) + " --names blender -o " + quote(d + "/x.glb"))
            .exit_code == 2);
    const auto q = run_cli("rig " + quote(h.mesh) + " -s quadruped --names vrm -o " + quote(d + "/q.glb"));
    CHECK(q.exit_code == 2);
    CHECK(q.err.find("human") != std::string::npos);
}
