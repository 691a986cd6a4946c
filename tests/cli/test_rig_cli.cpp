// autorig rig end to end on every shared character and every Pinocchio demo mesh:
// the file loads back as a rig with the template's joints, normalized weights on every
// vertex, joints inside the mesh and feet at the bottom.
#include "test_util.h"

#include "autorig/field/discretize.h"
#include "autorig/io/gltf_export.h"
#include "autorig/io/mesh_io.h"
#include "autorig/prep/normalize.h"
#include "autorig/prep/repair.h"

#include <catch2/catch.hpp>

#include <filesystem>

using namespace autorig;
using namespace autorig::test;

namespace {

void check_rig(const std::string& mesh_path, const std::string& skeleton, std::size_t expected_joints) {
    const std::string out_path = out(std::filesystem::path(mesh_path).stem().string() + "." + skeleton + ".glb");
    const auto r =
        run_cli("rig " + quote(mesh_path) + " --skeleton " + skeleton + " -o " + quote(out_path) + " -q", 300);
    REQUIRE(r.exit_code == 0);
    const Rig rig = load_rigged_gltf(out_path);
    const Mesh input = load_mesh(mesh_path);
    REQUIRE(rig.mesh.V.rows() == input.V.rows());
    REQUIRE(rig.skeleton.joints.size() == expected_joints);
    REQUIRE(rig.skeleton.joints[0].name == "hips");
    // Every vertex carries weights summing to one (float storage in the file).
    for (Eigen::Index v = 0; v < rig.weights.rows(); ++v) REQUIRE(rig.weights.row(v).sum() == Approx(1.0).margin(1e-5));
    // Joints lie inside the mesh (distance field of the repaired mesh in the unit box).
    const RepairedMesh rm = repair(input);
    NormalizeOptions no;
    no.up = rig.frame.up;
    no.forward = rig.frame.forward;
    const Frame frame = normalize(rm.V, no);
    const Discretization d = discretize(frame.to_unit(rm.V), rm.F);
    std::size_t inside = 0;
    double lowest_joint = 1e9, highest_foot = -1e9;
    for (const auto& j : rig.skeleton.joints) {
        const Vec3 u = frame.to_unit(j.position);
        if (d.field.distance(u) < 0.01) ++inside; // on or inside the surface, within 1% of the box
        lowest_joint = std::min(lowest_joint, u.y());
        if (j.foot) highest_foot = std::max(highest_foot, u.y());
    }
    CHECK(inside == rig.skeleton.joints.size());
    // Feet are at the bottom: no foot joint above 15% of the box over the lowest joint.
    CHECK(highest_foot - lowest_joint < 0.15);
}

} // namespace

TEST_CASE("rig the shared characters") {
    if (!require_shared("characters")) return;
    check_rig(shared_data("characters/cesiumman.obj"), "human", 23);
    check_rig(shared_data("characters/riggedfigure.obj"), "human", 23);
    check_rig(shared_data("characters/fox.obj"), "quadruped", 24);
}

TEST_CASE("rig BrainStem (391 open pieces)") {
    if (!require_shared("characters")) return;
    check_rig(shared_data("characters/brainstem.obj"), "human", 23);
}

TEST_CASE("rig the Pinocchio demo meshes") {
    if (!require_shared("pinocchio")) return;
    for (const char* m : {"test", "cheb", "human_male", "human_female", "anime_male", "anime_female"})
        check_rig(shared_data(std::string("pinocchio/meshes/") + m + ".obj"), "human", 23);
}

TEST_CASE("rig and batch take -s for the template as embed does") {
    if (!require_shared("pinocchio")) return;
    for (const char* sub : {"rig", "batch", "embed"}) {
        INFO(sub);
        const auto r = run_cli(
            std::string(sub) + " " + quote(shared_data("pinocchio/meshes/test.obj")) + " -s no_such_template -o " +
            quote(out(std::string("short_flag_") + sub + (std::string(sub) == "rig" ? ".glb" : ""))));
        // Read as the template (exit 2 naming it), not refused as an unknown option (exit 1).
        CHECK(r.exit_code != 1);
        CHECK(r.err.find("no_such_template") != std::string::npos);
    }
}
