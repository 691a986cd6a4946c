// A ground plane modelled with the character (ground.h): set aside from orientation,
// embedding and skinning when the character stands on it, and only then.
#include "test_util.h"

#include "autorig/io/gltf_export.h"
#include "autorig/io/mesh_io.h"
#include "autorig/pipeline/pipeline.h"
#include "autorig/prep/ground.h"
#include "autorig/prep/normalize.h"
#include "autorig/prep/repair.h"
#include "autorig/tools/eval.h"
#include "autorig/tools/preview.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <cstring>
#include <fstream>
#include <iterator>

using namespace autorig;
using autorig::test::out;
using autorig::test::require_shared;
using autorig::test::shared_data;

namespace {

// `m` with a quad (two triangles) centre ± a ± b appended.
Mesh with_quad(const Mesh& m, const Vec3& centre, const Vec3& a, const Vec3& b) {
    Mesh out = m;
    const Eigen::Index n = m.V.rows(), nf = m.F.rows();
    out.V.conservativeResize(n + 4, 3);
    out.V.row(n + 0) = (centre - a - b).transpose();
    out.V.row(n + 1) = (centre + a - b).transpose();
    out.V.row(n + 2) = (centre + a + b).transpose();
    out.V.row(n + 3) = (centre - a + b).transpose();
    out.F.conservativeResize(nf + 2, 3);
    out.F.row(nf + 0) << int(n), int(n + 2), int(n + 1);
    out.F.row(nf + 1) << int(n), int(n + 3), int(n + 2);
    return out;
}

// `m` with a closed box lo..hi appended (12 triangles, outward).
Mesh with_box(const Mesh& m, const Vec3& lo, const Vec3& hi) {
    Mesh out = m;
    const Eigen::Index n = m.V.rows(), nf = m.F.rows();
    out.V.conservativeResize(n + 8, 3);
    for (int i = 0; i < 8; ++i) out.V.row(n + i) << (i & 1 ? hi : lo).x(), (i & 2 ? hi : lo).y(), (i & 4 ? hi : lo).z();
    const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    out.F.conservativeResize(nf + 12, 3);
    for (int k = 0; k < 6; ++k) {
        const int a = int(n) + q[k][0], b = int(n) + q[k][1], c = int(n) + q[k][2], d = int(n) + q[k][3];
        out.F.row(nf + 2 * k) << a, b, c;
        out.F.row(nf + 2 * k + 1) << a, c, d;
    }
    return out;
}

// CesiumMan (+Y up, facing +Z, feet at y = 0, 1.5 tall) on a 1.5 x 1.5 floor just under
// its soles.
Mesh on_floor(const Mesh& m) {
    const double floor = m.V.col(1).minCoeff() - 0.002;
    return with_quad(m, Vec3(0, floor, 0), Vec3(0.75, 0, 0), Vec3(0, 0, 0.75));
}

double mean_joint_error(const Reference& ref, const Skeleton& rig, const Eigen::Matrix3d& to_reference) {
    double sum = 0;
    int count = 0;
    for (const auto& [tj, aj] : ref.joint_map) {
        if (aj.empty()) continue;
        const int r = rig.find(tj), a = ref.artist_joint(tj);
        REQUIRE(r >= 0);
        sum += (to_reference * rig.joints[r].position - ref.skeleton.joints[a].position).norm();
        ++count;
    }
    return sum / count / reference_height(ref);
}

} // namespace

TEST_CASE("a floor under the character is found and set aside in any axis convention") {
    if (!require_shared("characters")) return;
    const Reference ref = load_reference(shared_data("characters/cesiumman"));
    const Mesh floored = on_floor(ref.mesh);
    const Eigen::Index body_vertices = ref.mesh.V.rows();

    const RepairedMesh rm = repair(floored);
    const std::vector<GroundPiece> g = find_ground(rm);
    REQUIRE(g.size() == 1);
    CHECK(g[0].faces == 2);
    CHECK(g[0].normal.dot(Vec3(0, 1, 0)) > 0.999);
    CHECK(find_ground(repair(ref.mesh)).empty());
    // A slab-like pedestal is a base too; a crate under the feet is not flat enough to say.
    const double soles = ref.mesh.V.col(1).minCoeff() - 0.002;
    const std::vector<GroundPiece> pedestal =
        find_ground(repair(with_box(ref.mesh, Vec3(-0.5, soles - 0.08, -0.5), Vec3(0.5, soles, 0.5))));
    REQUIRE(pedestal.size() == 1);
    CHECK(pedestal[0].faces == 12);
    CHECK(pedestal[0].normal.dot(Vec3(0, 1, 0)) > 0.999);
    CHECK(find_ground(repair(with_box(ref.mesh, Vec3(-0.3, soles - 0.6, -0.3), Vec3(0.3, soles, 0.3)))).empty());

    // The maps of the mesh without it: every body vertex where it was, the floor's four grounded.
    const RepairedMesh body = without_pieces(rm, {g[0].component});
    REQUIRE(body.grounded.size() == std::size_t(floored.V.rows()));
    CHECK(body.F.rows() == rm.F.rows() - 2);
    for (Eigen::Index i = 0; i < floored.V.rows(); ++i) {
        INFO("input vertex " << i);
        CHECK(bool(body.grounded[std::size_t(i)]) == (i >= body_vertices));
        if (i < body_vertices) {
            const int r = body.from_input[std::size_t(i)];
            REQUIRE(r >= 0);
            CHECK((body.V.row(r) - floored.V.row(i)).norm() < 1e-5);
        } else {
            CHECK(body.from_input[std::size_t(i)] == -1);
        }
    }

    // The whole rig, authored upright and Z-up (which rigged not at all with the floor in).
    const double upright = [&] {
        RigOptions o;
        o.prepare.up = Axis::PosY;
        o.prepare.forward = Axis::PosZ;
        return mean_joint_error(ref, rig_mesh(ref.mesh, o).skeleton, Eigen::Matrix3d::Identity());
    }();
    for (const auto& [up, forward] : {std::pair{Axis::PosY, Axis::PosZ}, std::pair{Axis::PosZ, Axis::NegY}}) {
        const Eigen::Matrix3d R = orientation_rotation(up, forward); // authored -> reference
        Mesh authored = floored;
        authored.V = floored.V * R;
        RigStats st;
        const Rig rig = rig_mesh(authored, RigOptions{}, nullptr, &st);
        const double err = mean_joint_error(ref, rig.skeleton, R);
        INFO("authored with up " << to_string(up) << ": found " << to_string(st.orientation.up) << ", mean joint error "
                                 << err << " (upright without the floor " << upright << ")");
        CHECK(st.orientation.up == up);
        CHECK(st.orientation.forward == forward);
        CHECK(st.orientation.ground_pieces == 1);
        CHECK(std::abs(err - upright) <= 0.005);
        // The floor is rigid with the root; no body vertex is bound to it.
        REQUIRE(rig.weights.rows() == floored.V.rows());
        for (Eigen::Index i = body_vertices; i < floored.V.rows(); ++i) {
            CHECK(rig.weights.coeff(i, 0) == 1.0);
            CHECK(rig.weights.row(i).sum() == Approx(1.0));
        }
    }
}

TEST_CASE("flat pieces the character does not stand on stay with it") {
    if (!require_shared("characters")) return;
    const Mesh m = load_reference(shared_data("characters/cesiumman")).mesh;
    const double lowest = m.V.col(1).minCoeff(), top = m.V.col(1).maxCoeff();
    // A sole under the left foot only: the right foot comes as low and is not over it.
    Vec3 lo(1e9, 1e9, 1e9), hi(-1e9, -1e9, -1e9);
    for (Eigen::Index i = 0; i < m.V.rows(); ++i)
        if (m.V(i, 0) > 0 && m.V(i, 1) < lowest + 0.02) {
            lo = lo.cwiseMin(m.V.row(i).transpose());
            hi = hi.cwiseMax(m.V.row(i).transpose());
        }
    const Vec3 sole_centre(0.5 * (lo.x() + hi.x()), lowest - 0.002, 0.5 * (lo.z() + hi.z()));
    const Mesh sole =
        with_quad(m, sole_centre, Vec3(0.6 * (hi.x() - lo.x()), 0, 0), Vec3(0, 0, 0.6 * (hi.z() - lo.z())));
    CHECK(find_ground(repair(sole)).empty());
    // A ceiling well above the head.
    CHECK(find_ground(repair(with_quad(m, Vec3(0, top + 0.3, 0), Vec3(0.75, 0, 0), Vec3(0, 0, 0.75)))).empty());
    // A flat cape touching the back: everything is on one side of it and touches it, so it
    // is a candidate; the character does not stand on it, and it stays.
    const Mesh caped =
        with_quad(m, Vec3(0, 0.5 * (lowest + top), m.V.col(2).minCoeff() - 0.002), Vec3(0.8, 0, 0), Vec3(0, 0.8, 0));
    RepairedMesh rm = repair(caped);
    CHECK(find_ground(rm).size() == 1);
    const Eigen::Index faces = rm.F.rows();
    const OrientationReport o = orient_mesh(rm);
    CHECK(o.ground_pieces == 0);
    CHECK(o.up == Axis::PosY);
    CHECK(rm.F.rows() == faces);
    CHECK(rm.grounded.empty());
}

TEST_CASE("a floor decides up when the character alone leaves it unsure") {
    if (!require_shared("pinocchio")) return;
    // cheb's feet stand close together: alone, its orientation is unsure (docs/orientation.md).
    const Mesh m = load_mesh(shared_data("pinocchio/meshes/cheb.obj"));
    RepairedMesh alone = repair(m);
    REQUIRE(orient_mesh(alone).fell_back);
    const Vec3 lo = m.V.colwise().minCoeff().transpose(), hi = m.V.colwise().maxCoeff().transpose();
    Mesh floored =
        with_quad(m, Vec3(0.5 * (lo.x() + hi.x()), lo.y() - 1e-3 * (hi.y() - lo.y()), 0.5 * (lo.z() + hi.z())),
                  Vec3(hi.x() - lo.x(), 0, 0), Vec3(0, 0, hi.z() - lo.z()));
    const Eigen::Matrix3d R = orientation_rotation(Axis::PosZ, Axis::NegY); // Z-up, facing -Y
    floored.V = floored.V * R;
    RepairedMesh rm = repair(floored);
    const OrientationReport o = orient_mesh(rm);
    CHECK(o.ground_pieces == 1);
    CHECK_FALSE(o.fell_back);
    CHECK(o.up == Axis::PosZ);
    CHECK(o.forward == Axis::NegY);
}

TEST_CASE("the ground is written to its own unskinned node and holds still when the skeleton moves") {
    if (!require_shared("characters") || !require_shared("pinocchio")) return;
    const Reference ref = load_reference(shared_data("characters/cesiumman"));
    const Mesh floored = on_floor(ref.mesh);
    const Eigen::Index body_vertices = ref.mesh.V.rows(), body_faces = ref.mesh.F.rows();
    Mesh authored = floored; // Z-up, so the file's frame rotation applies to both nodes
    authored.V = floored.V * orientation_rotation(Axis::PosZ, Axis::NegY);
    RigOptions o;
    o.motion = shared_data("pinocchio/motions/walk.txt");
    const Rig rig = rig_mesh(authored, o);
    REQUIRE(rig.ground.size() == std::size_t(floored.V.rows()));
    for (Eigen::Index i = 0; i < floored.V.rows(); ++i)
        CHECK(int(rig.ground[std::size_t(i)]) == int(i >= body_vertices));
    // The walk moves the root: a floor skinned to it would travel with the hips.
    REQUIRE(rig.clips.size() == 1);
    const AnimationClip& walk = rig.clips[0];
    double root_travel = 0;
    for (const auto& t : walk.translations)
        root_travel = std::max(root_travel, (t[0] - walk.translations[0][0]).norm());
    CHECK(root_travel > 0.1);

    const std::string path = out("ground_node.glb");
    save_gltf(path, rig);
    // The file: the body's faces in the skinned mesh, the floor's two in an unskinned
    // scene-root node "ground" without transform, both reading one POSITION accessor.
    std::ifstream in(path, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    REQUIRE(bytes.size() > 20);
    std::uint32_t json_len = 0;
    std::memcpy(&json_len, bytes.data() + 12, 4);
    const nlohmann::json j = nlohmann::json::parse(bytes.substr(20, json_len));
    REQUIRE(j["meshes"].size() == 2);
    auto index_count = [&](const nlohmann::json& mesh) {
        std::size_t n = 0;
        for (const auto& prim : mesh["primitives"])
            n += j["accessors"][prim["indices"].get<int>()]["count"].get<std::size_t>();
        return n;
    };
    CHECK(index_count(j["meshes"][0]) == std::size_t(3 * body_faces));
    CHECK(index_count(j["meshes"][1]) == 6);
    const int position = j["meshes"][0]["primitives"][0]["attributes"]["POSITION"];
    for (const auto& prim : j["meshes"][1]["primitives"]) {
        CHECK(prim["attributes"]["POSITION"] == position);
        CHECK_FALSE(prim["attributes"].contains("JOINTS_0"));
    }
    int ground_node = -1;
    for (std::size_t n = 0; n < j["nodes"].size(); ++n)
        if (j["nodes"][n].value("mesh", -1) == 1) ground_node = int(n);
    REQUIRE(ground_node >= 0);
    const auto& gn = j["nodes"][ground_node];
    CHECK(gn["name"] == "ground");
    CHECK_FALSE(gn.contains("skin"));
    CHECK_FALSE(gn.contains("translation"));
    CHECK_FALSE(gn.contains("rotation"));
    CHECK_FALSE(gn.contains("matrix"));
    const auto& roots = j["scenes"][0]["nodes"];
    CHECK(std::find(roots.begin(), roots.end(), ground_node) != roots.end());
    for (const auto& n : j["nodes"])
        if (n.contains("children"))
            for (const auto& c : n["children"]) CHECK(c != ground_node);

    // Read back: the whole mesh in the input's vertex order, the floor flagged again,
    // and in the test pose the floor is where it was while the body moves.
    const Rig back = load_rigged_gltf(path);
    REQUIRE(back.mesh.V.rows() == floored.V.rows());
    CHECK(back.mesh.F.rows() == floored.F.rows());
    CHECK(back.ground == rig.ground);
    const Points rest = preview_positions(back, PreviewPose::Rest), posed = preview_positions(back, PreviewPose::Test);
    double floor_moved = 0, body_moved = 0;
    for (Eigen::Index i = 0; i < rest.rows(); ++i) {
        const double d = (posed.row(i) - rest.row(i)).norm();
        (i >= body_vertices ? floor_moved : body_moved) = std::max(i >= body_vertices ? floor_moved : body_moved, d);
    }
    CHECK(floor_moved == 0.0);
    CHECK(body_moved > 0.05);
}
