// Rigged glTF output: round trips, the glTF output rules of docs/gltf.md, errors.
// (The Khronos validator and three.js checks of the same files are in tests/js/.)
#include "autorig/core/errors.h"
#include "autorig/io/gltf_export.h"
#include "autorig/io/mesh_io.h"
#include "autorig/io/motion.h"
#include "autorig/io/pinocchio_export.h"
#include "autorig/skin/retarget.h"

#include "character_rig.h"
#include "test_util.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

using namespace autorig;
namespace fs = std::filesystem;

namespace {

const std::string kData = autorig::test::shared_data_dir();
const std::string kOut = std::string(AUTORIG_TEST_OUT) + "/gltf_export";

std::string out_path(const std::string& name) {
    fs::create_directories(kOut);
    return kOut + "/" + name;
}

std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

struct Glb {
    nlohmann::json json;
    std::string bin;
};

// Splits a GLB into its JSON and BIN chunks (checking the container layout).
Glb parse_glb(const std::string& bytes) {
    auto u32 = [&](std::size_t at) {
        std::uint32_t v;
        std::memcpy(&v, bytes.data() + at, 4);
        return v;
    };
    REQUIRE(bytes.size() >= 20);
    REQUIRE(bytes.compare(0, 4, "glTF") == 0);
    REQUIRE(u32(4) == 2);
    REQUIRE(u32(8) == bytes.size());
    const std::uint32_t jlen = u32(12);
    REQUIRE(u32(16) == 0x4E4F534A);
    REQUIRE(jlen % 4 == 0);
    Glb g;
    g.json = nlohmann::json::parse(bytes.substr(20, jlen));
    const std::size_t at = 20 + jlen;
    if (at < bytes.size()) {
        REQUIRE(u32(at + 4) == 0x004E4942);
        g.bin = bytes.substr(at + 8, u32(at));
        REQUIRE(g.bin.size() % 4 == 0);
    }
    return g;
}

template <class T>
std::vector<T> accessor_values(const Glb& g, int index) {
    const auto& a = g.json["accessors"][index];
    const auto& v = g.json["bufferViews"][a["bufferView"].get<int>()];
    static const std::map<std::string, int> sizes{{"SCALAR", 1}, {"VEC2", 2}, {"VEC3", 3}, {"VEC4", 4}, {"MAT4", 16}};
    const std::size_t n = a["count"].get<std::size_t>() * std::size_t(sizes.at(a["type"].get<std::string>()));
    REQUIRE(!v.contains("byteStride"));
    const std::size_t off = v.value("byteOffset", 0) + a.value("byteOffset", 0);
    REQUIRE(off % sizeof(T) == 0);
    REQUIRE(off + n * sizeof(T) <= g.bin.size());
    std::vector<T> out(n);
    std::memcpy(out.data(), g.bin.data() + off, n * sizeof(T));
    return out;
}

double weight(const Weights& W, int v, int j) { return W.coeff(v, j); }

} // namespace

TEST_CASE("Rigged characters round-trip through .glb and .gltf", "[gltf]") {
    if (!autorig::test::require_shared("characters")) return;
    for (const auto& name : autorig_test::character_names()) {
        INFO(name);
        const Rig rig = autorig_test::character_rig(kData, name);
        for (const char* ext : {".glb", ".gltf"}) {
            const std::string path = out_path(name + ext);
            save_gltf(path, rig);
            const Rig back = load_rigged_gltf(path);
            REQUIRE(back.mesh.V.rows() == rig.mesh.V.rows());
            const double size = (rig.mesh.V.colwise().maxCoeff() - rig.mesh.V.colwise().minCoeff()).norm();
            CHECK((back.mesh.V - rig.mesh.V).cwiseAbs().maxCoeff() < 1e-6 * size); // float precision, same order
            REQUIRE(back.mesh.F.rows() == rig.mesh.F.rows());
            CHECK(back.mesh.F == rig.mesh.F); // one primitive: faces keep their order
            REQUIRE(back.skeleton.joints.size() == rig.skeleton.joints.size());
            for (std::size_t j = 0; j < rig.skeleton.joints.size(); ++j) {
                CHECK(back.skeleton.joints[j].name == rig.skeleton.joints[j].name);
                CHECK(back.skeleton.joints[j].parent == rig.skeleton.joints[j].parent);
                CHECK((back.skeleton.joints[j].position - rig.skeleton.joints[j].position).norm() < 1e-6 * size);
            }
            // Artist weights have at most 4 influences: they come back unchanged.
            REQUIRE(back.weights.rows() == rig.weights.rows());
            REQUIRE(back.weights.cols() == rig.weights.cols());
            const Weights diff = back.weights - rig.weights;
            double worst = 0;
            for (int k = 0; k < diff.outerSize(); ++k)
                for (Weights::InnerIterator it(diff, k); it; ++it) worst = std::max(worst, std::abs(it.value()));
            CHECK(worst < 1e-6);
            CHECK(back.mesh.N.rows() == rig.mesh.V.rows()); // normals are always written
        }
    }
}

TEST_CASE("glTF output follows the rules of docs/gltf.md", "[gltf]") {
    if (!autorig::test::require_shared("characters")) return;
    const Rig rig = autorig_test::character_rig(kData, "cesiumman");
    const std::string path = out_path("rules.glb");
    save_gltf(path, rig);
    const Glb g = parse_glb(slurp(path));
    const auto& j = g.json;
    CHECK(j["asset"]["version"] == "2.0");
    // The skinned mesh node is a scene root without any transform.
    const auto& scene = j["scenes"][j["scene"].get<int>()];
    int mesh_node = -1;
    for (std::size_t n = 0; n < j["nodes"].size(); ++n)
        if (j["nodes"][n].contains("skin")) mesh_node = int(n);
    REQUIRE(mesh_node >= 0);
    CHECK(std::find(scene["nodes"].begin(), scene["nodes"].end(), mesh_node) != scene["nodes"].end());
    for (const char* t : {"matrix", "translation", "rotation", "scale"}) CHECK(!j["nodes"][mesh_node].contains(t));
    // Joint nodes: named as the skeleton, hips-rooted hierarchy, TRS only.
    const auto& skin = j["skins"][0];
    REQUIRE(skin["joints"].size() == rig.skeleton.joints.size());
    for (std::size_t k = 0; k < rig.skeleton.joints.size(); ++k) {
        const auto& node = j["nodes"][skin["joints"][k].get<int>()];
        CHECK(node["name"] == rig.skeleton.joints[k].name);
        CHECK(!node.contains("matrix"));
        const int parent = rig.skeleton.joints[k].parent;
        if (parent >= 0) {
            const auto& pn = j["nodes"][skin["joints"][std::size_t(parent)].get<int>()];
            const auto& ch = pn["children"];
            CHECK(std::find(ch.begin(), ch.end(), skin["joints"][k]) != ch.end());
        }
    }
    CHECK(skin["skeleton"] == skin["joints"][0]);
    // Inverse bind matrices: MAT4 float; IBM_j * bind position of j = origin.
    const auto& ibm_acc = j["accessors"][skin["inverseBindMatrices"].get<int>()];
    CHECK(ibm_acc["type"] == "MAT4");
    CHECK(ibm_acc["componentType"] == 5126);
    const auto ibm = accessor_values<float>(g, skin["inverseBindMatrices"].get<int>());
    for (std::size_t k = 0; k < rig.skeleton.joints.size(); ++k) {
        Eigen::Matrix4d M;
        for (int c = 0; c < 4; ++c)
            for (int r = 0; r < 4; ++r) M(r, c) = ibm[k * 16 + std::size_t(c * 4 + r)];
        const Eigen::Vector4d p = M * rig.skeleton.joints[k].position.homogeneous();
        CHECK(p.head<3>().norm() < 1e-5);
        CHECK(M.row(3) == Eigen::RowVector4d(0, 0, 0, 1));
    }
    // Attributes.
    REQUIRE(j["meshes"][0]["primitives"].size() == 1);
    const auto& attrs = j["meshes"][0]["primitives"][0]["attributes"];
    const auto& pos = j["accessors"][attrs["POSITION"].get<int>()];
    REQUIRE(pos.contains("min"));
    REQUIRE(pos.contains("max"));
    for (int c = 0; c < 3; ++c) {
        CHECK(pos["min"][c].get<double>() == Approx(rig.mesh.V.col(c).minCoeff()).margin(1e-6));
        CHECK(pos["max"][c].get<double>() == Approx(rig.mesh.V.col(c).maxCoeff()).margin(1e-6));
    }
    CHECK(j["accessors"][attrs["JOINTS_0"].get<int>()]["componentType"] == 5121); // UNSIGNED_BYTE: 19 joints
    CHECK(j["accessors"][attrs["WEIGHTS_0"].get<int>()]["componentType"] == 5126);
    CHECK(!attrs.contains("JOINTS_1"));
    const auto js = accessor_values<std::uint8_t>(g, attrs["JOINTS_0"].get<int>());
    const auto ws = accessor_values<float>(g, attrs["WEIGHTS_0"].get<int>());
    for (Eigen::Index v = 0; v < rig.mesh.V.rows(); ++v) {
        float sum = 0;
        std::set<int> seen;
        for (int s = 0; s < 4; ++s) {
            const float w = ws[std::size_t(v) * 4 + std::size_t(s)];
            const int jt = js[std::size_t(v) * 4 + std::size_t(s)];
            sum += w;
            if (w == 0) {
                CHECK(jt == 0); // unused slot: joint 0 weight 0
            } else {
                CHECK(seen.insert(jt).second); // no joint twice in a vertex
                CHECK(w == Approx(weight(rig.weights, int(v), jt)).margin(1e-6));
            }
        }
        CHECK(std::abs(sum - 1.0f) <= 2e-7f);
    }
}

TEST_CASE("Output is deterministic", "[gltf]") {
    if (!autorig::test::require_shared("characters") || !autorig::test::require_shared("motion")) return;
    Rig rig = autorig_test::character_rig(kData, "riggedfigure", true);
    rig.clips.push_back(retarget(load_motion(kData + "/motion/fair1_jumping.bvh"), rig.skeleton));
    for (const char* ext : {".glb", ".gltf"}) {
        save_gltf(out_path(std::string("det1") + ext), rig);
        save_gltf(out_path(std::string("det2") + ext), rig);
        CHECK(slurp(out_path(std::string("det1") + ext)) == slurp(out_path(std::string("det2") + ext)));
    }
}

TEST_CASE("A Z-up input is written Y-up without a node transform", "[gltf]") {
    if (!autorig::test::require_shared("characters")) return;
    const Rig yup = autorig_test::character_rig(kData, "cesiumman");
    Rig zup = yup;
    const Eigen::Matrix3d R = orientation_rotation(Axis::PosZ, Axis::NegY);
    zup.mesh.V = yup.mesh.V * R; // input = R^T canonical
    for (auto& jt : zup.skeleton.joints) jt.position = R.transpose() * jt.position;
    zup.frame.rotation = R;
    zup.frame.up = Axis::PosZ;
    zup.frame.forward = Axis::NegY;
    // The input really is Z-up: its height is along z.
    const Vec3 ext = zup.mesh.V.colwise().maxCoeff() - zup.mesh.V.colwise().minCoeff();
    REQUIRE(ext.z() > ext.x());
    REQUIRE(ext.z() > ext.y());
    save_gltf(out_path("zup.glb"), zup);
    save_gltf(out_path("yup.glb"), yup);
    const Glb gz = parse_glb(slurp(out_path("zup.glb"))), gy = parse_glb(slurp(out_path("yup.glb")));
    // The same canonical data (within float rounding of the rotation), no transform.
    const auto pz =
        accessor_values<float>(gz, gz.json["meshes"][0]["primitives"][0]["attributes"]["POSITION"].get<int>());
    const auto py =
        accessor_values<float>(gy, gy.json["meshes"][0]["primitives"][0]["attributes"]["POSITION"].get<int>());
    REQUIRE(pz.size() == py.size());
    double worst = 0;
    for (std::size_t i = 0; i < pz.size(); ++i) worst = std::max(worst, double(std::abs(pz[i] - py[i])));
    CHECK(worst < 1e-5);
    for (const auto& node : gz.json["nodes"])
        if (node.contains("mesh"))
            for (const char* t : {"matrix", "translation", "rotation", "scale"}) CHECK(!node.contains(t));
    // Reading back restores the input frame.
    const Rig back = load_rigged_gltf(out_path("zup.glb"));
    CHECK((back.frame.rotation - R).cwiseAbs().maxCoeff() < 1e-12);
    CHECK(back.frame.up == Axis::PosZ);
    CHECK(back.frame.forward == Axis::NegY);
    CHECK((back.mesh.V - zup.mesh.V).cwiseAbs().maxCoeff() < 1e-5);
    CHECK((back.skeleton.joints[5].position - zup.skeleton.joints[5].position).norm() < 1e-5);
}

TEST_CASE("More than four influences go to JOINTS_1/WEIGHTS_1", "[gltf]") {
    if (!autorig::test::require_shared("characters")) return;
    Rig rig = autorig_test::character_rig(kData, "riggedfigure");
    // Six influences per vertex: the joints nearest to it, weights 6..1.
    const int nj = int(rig.skeleton.joints.size());
    std::vector<Eigen::Triplet<double>> t;
    for (Eigen::Index v = 0; v < rig.mesh.V.rows(); ++v) {
        std::vector<std::pair<double, int>> d;
        for (int j = 0; j < nj; ++j)
            d.push_back({(rig.skeleton.joints[std::size_t(j)].position - Vec3(rig.mesh.V.row(v))).norm(), j});
        std::sort(d.begin(), d.end());
        for (int k = 0; k < 6; ++k) t.emplace_back(int(v), d[std::size_t(k)].second, (6.0 - k) / 21.0);
    }
    rig.weights.setZero();
    rig.weights.setFromTriplets(t.begin(), t.end());
    SECTION("kept with max_influences 6") {
        GltfExportOptions o;
        o.max_influences = 6;
        save_gltf(out_path("six.glb"), rig, o);
        const Glb g = parse_glb(slurp(out_path("six.glb")));
        const auto& attrs = g.json["meshes"][0]["primitives"][0]["attributes"];
        REQUIRE(attrs.contains("JOINTS_1"));
        REQUIRE(attrs.contains("WEIGHTS_1"));
        const Rig back = load_rigged_gltf(out_path("six.glb"));
        for (Eigen::Index v = 0; v < rig.mesh.V.rows(); ++v) {
            REQUIRE(back.weights.row(v).nonZeros() == 6);
            for (Weights::InnerIterator it(rig.weights, v); it; ++it)
                CHECK(back.weights.coeff(v, it.col()) == Approx(it.value()).margin(1e-6));
        }
    }
    SECTION("cut to the 4 largest, renormalized, by default") {
        save_gltf(out_path("six_as_four.glb"), rig);
        const Glb g = parse_glb(slurp(out_path("six_as_four.glb")));
        CHECK(!g.json["meshes"][0]["primitives"][0]["attributes"].contains("JOINTS_1"));
        const Rig back = load_rigged_gltf(out_path("six_as_four.glb"));
        for (Eigen::Index v = 0; v < rig.mesh.V.rows(); ++v) {
            REQUIRE(back.weights.row(v).nonZeros() == 4);
            double top4 = 0;
            for (Weights::InnerIterator it(rig.weights, v); it; ++it)
                if (it.value() > 2.5 / 21.0) top4 += it.value();
            for (Weights::InnerIterator it(rig.weights, v); it; ++it)
                if (it.value() > 2.5 / 21.0)
                    CHECK(back.weights.coeff(v, it.col()) == Approx(it.value() / top4).margin(1e-6));
        }
    }
}

TEST_CASE("Materials and UVs: one primitive per material over one vertex buffer", "[gltf]") {
    if (!autorig::test::require_shared("characters")) return;
    Rig rig = autorig_test::character_rig(kData, "riggedfigure");
    const Eigen::Index nv = rig.mesh.V.rows();
    rig.mesh.UV.resize(nv, 2);
    for (Eigen::Index i = 0; i < nv; ++i) rig.mesh.UV.row(i) << double(i) / double(nv), 0.25;
    Material a, b;
    a.name = "a";
    a.base_color = Eigen::Vector4d(1, 0, 0, 1);
    b.name = "b";
    b.base_color = Eigen::Vector4d(0, 0, 1, 1);
    b.double_sided = true;
    rig.mesh.materials = {a, b};
    rig.mesh.face_material.resize(rig.mesh.F.rows());
    for (Eigen::Index f = 0; f < rig.mesh.F.rows(); ++f) rig.mesh.face_material[f] = int(f % 3 == 0);
    save_gltf(out_path("materials.glb"), rig);
    const Glb g = parse_glb(slurp(out_path("materials.glb")));
    const auto& prims = g.json["meshes"][0]["primitives"];
    REQUIRE(prims.size() == 2);
    CHECK(prims[0]["attributes"] == prims[1]["attributes"]); // shared vertex accessors
    CHECK(g.json["materials"].size() == 2);
    const Rig back = load_rigged_gltf(out_path("materials.glb"));
    REQUIRE(back.mesh.UV.rows() == nv);
    CHECK((back.mesh.UV - rig.mesh.UV).cwiseAbs().maxCoeff() < 1e-6);
    REQUIRE(back.mesh.materials.size() == 2);
    CHECK(back.mesh.materials[1].double_sided);
    // The same faces with the same materials (grouped by material, so reordered).
    std::multiset<std::array<int, 4>> before, after;
    for (Eigen::Index f = 0; f < rig.mesh.F.rows(); ++f)
        before.insert({rig.mesh.F(f, 0), rig.mesh.F(f, 1), rig.mesh.F(f, 2),
                       rig.mesh.materials[std::size_t(rig.mesh.face_material[f])].name == "b"});
    for (Eigen::Index f = 0; f < back.mesh.F.rows(); ++f)
        after.insert({back.mesh.F(f, 0), back.mesh.F(f, 1), back.mesh.F(f, 2),
                      back.mesh.materials[std::size_t(back.mesh.face_material[f])].name == "b"});
    CHECK(before == after);
    // Read as a plain mesh (re-rigging a rigged file): the shared buffer comes back once,
    // in its order, not once per primitive.
    const Mesh plain = load_mesh(out_path("materials.glb"));
    REQUIRE(plain.V.rows() == nv);
    CHECK((plain.V - rig.mesh.V).cwiseAbs().maxCoeff() < 1e-6);
    CHECK(plain.F.rows() == rig.mesh.F.rows());
    REQUIRE(plain.UV.rows() == nv);
    CHECK((plain.UV - rig.mesh.UV).cwiseAbs().maxCoeff() < 1e-6);
}

TEST_CASE("A ground piece is an unskinned node over the same vertex buffer, read back as the ground", "[gltf]") {
    if (!autorig::test::require_shared("characters")) return;
    Rig rig = autorig_test::character_rig(kData, "riggedfigure");
    const Eigen::Index nv = rig.mesh.V.rows(), nf = rig.mesh.F.rows();
    autorig_test::add_ground_quad(rig, 1.0);
    save_gltf(out_path("ground.glb"), rig);
    const Glb g = parse_glb(slurp(out_path("ground.glb")));
    REQUIRE(g.json["meshes"].size() == 2);
    CHECK(g.json["meshes"][1]["name"] == "ground");
    const auto& body = g.json["meshes"][0]["primitives"][0]["attributes"];
    const auto& floor = g.json["meshes"][1]["primitives"][0]["attributes"];
    CHECK(floor["POSITION"] == body["POSITION"]);
    CHECK(floor["NORMAL"] == body["NORMAL"]);
    CHECK_FALSE(floor.contains("JOINTS_0"));
    CHECK_FALSE(floor.contains("WEIGHTS_0"));
    const auto& node = g.json["nodes"].back();
    CHECK(node["name"] == "ground");
    CHECK(node["mesh"] == 1);
    CHECK_FALSE(node.contains("skin"));
    // Joint j stays node j + 1.
    for (std::size_t j = 0; j < rig.skeleton.joints.size(); ++j)
        CHECK(g.json["nodes"][j + 1]["name"] == rig.skeleton.joints[j].name);
    const Rig back = load_rigged_gltf(out_path("ground.glb"));
    CHECK(back.mesh.V.rows() == nv + 4);
    CHECK(back.mesh.F.rows() == nf + 2);
    CHECK(back.ground == rig.ground);
    const Mesh plain = load_mesh(out_path("ground.glb"));
    CHECK(plain.V.rows() == nv + 4);
    CHECK(plain.F.rows() == nf + 2);
    // Without ground flags the file is as before: one mesh, one mesh node.
    rig.ground.clear();
    save_gltf(out_path("no_ground.glb"), rig);
    const Glb h = parse_glb(slurp(out_path("no_ground.glb")));
    CHECK(h.json["meshes"].size() == 1);
    CHECK(load_rigged_gltf(out_path("no_ground.glb")).ground.empty());
}

TEST_CASE("Animation clips: strictly increasing times, unit quaternions, round trip", "[gltf]") {
    if (!autorig::test::require_shared("characters") || !autorig::test::require_shared("pinocchio")) return;
    Rig rig = autorig_test::character_rig(kData, "cesiumman", true);
    rig.clips.push_back(retarget(load_motion(kData + "/pinocchio/motions/walk.txt"), rig.skeleton));
    const AnimationClip& clip = rig.clips[0];
    save_gltf(out_path("walk.glb"), rig);
    const Glb g = parse_glb(slurp(out_path("walk.glb")));
    REQUIRE(g.json["animations"].size() == 1);
    const auto& anim = g.json["animations"][0];
    bool root_translation = false;
    for (const auto& ch : anim["channels"]) {
        const auto& smp = anim["samplers"][ch["sampler"].get<int>()];
        const auto times = accessor_values<float>(g, smp["input"].get<int>());
        for (std::size_t i = 1; i < times.size(); ++i) REQUIRE(times[i] > times[i - 1]);
        if (ch["target"]["path"] == "rotation") {
            const auto q = accessor_values<float>(g, smp["output"].get<int>());
            for (std::size_t i = 0; i < q.size(); i += 4)
                REQUIRE(
                    std::abs(std::sqrt(q[i] * q[i] + q[i + 1] * q[i + 1] + q[i + 2] * q[i + 2] + q[i + 3] * q[i + 3]) -
                             1) < 1e-6);
        } else if (ch["target"]["path"] == "translation") {
            // Only the root moves; other joints keep their rest offsets (no channel).
            CHECK(ch["target"]["node"] == g.json["skins"][0]["joints"][0]);
            root_translation = true;
        }
    }
    CHECK(root_translation);
    const Rig back = load_rigged_gltf(out_path("walk.glb"));
    REQUIRE(back.clips.size() == 1);
    REQUIRE(back.clips[0].times.size() == clip.times.size());
    double worst = 0;
    for (std::size_t f = 0; f < clip.times.size(); f += 11)
        for (std::size_t j = 0; j < rig.skeleton.joints.size(); ++j)
            worst = std::max(worst, back.clips[0].rotations[f][j].angularDistance(clip.rotations[f][j]));
    CHECK(worst < 1e-5);
}

TEST_CASE("Write errors leave no file behind", "[gltf]") {
    if (!autorig::test::require_shared("characters")) return;
    const Rig rig = autorig_test::character_rig(kData, "riggedfigure");
    SECTION("unknown extension") {
        const std::string p = out_path("bad.fbx");
        fs::remove(p);
        CHECK_THROWS_AS(save_gltf(p, rig), OutputError);
        CHECK(!fs::exists(p));
    }
    SECTION("weights of the wrong shape") {
        Rig bad = rig;
        bad.weights.resize(3, 2);
        const std::string p = out_path("bad_weights.glb");
        fs::remove(p);
        CHECK_THROWS_AS(save_gltf(p, bad), RigError);
        CHECK(!fs::exists(p));
    }
    SECTION("missing folder") { CHECK_THROWS_AS(save_gltf(kOut + "/no/such/dir/x.glb", rig), OutputError); }
    SECTION("an existing file is kept when writing fails") {
        const std::string p = out_path("kept.glb");
        save_gltf(p, rig);
        const std::string before = slurp(p);
        Rig bad = rig;
        bad.clips.push_back(AnimationClip{"broken", {0.0, 0.0}, {}, {}});
        CHECK_THROWS_AS(save_gltf(p, bad), RigError);
        CHECK(slurp(p) == before);
    }
    SECTION("reading something that is not a rigged glTF") {
        CHECK_THROWS_AS(load_rigged_gltf(kData + "/characters/cesiumman.obj"), InputError);
    }
}

TEST_CASE("Unweighted vertices are bound to the root", "[gltf]") {
    if (!autorig::test::require_shared("characters")) return;
    Rig rig = autorig_test::character_rig(kData, "riggedfigure");
    Weights W = rig.weights;
    W.prune([](const Weights::Index& row, const Weights::Index&, const double&) { return row != 0; });
    rig.weights = W;
    save_gltf(out_path("unweighted.glb"), rig);
    const Rig back = load_rigged_gltf(out_path("unweighted.glb"));
    CHECK(back.weights.coeff(0, 0) == 1.0);
    CHECK(back.weights.row(0).nonZeros() == 1);
}

TEST_CASE("Pinocchio skeleton.out and attachment.out", "[pinocchio]") {
    if (!autorig::test::require_shared("characters")) return;
    const Rig rig = autorig_test::character_rig(kData, "cesiumman");
    const std::string dir = out_path("pinocchio");
    save_pinocchio(dir, rig);
    const int nj = int(rig.skeleton.joints.size());
    std::istringstream sk(slurp(dir + "/skeleton.out"));
    int lines = 0;
    for (std::string line; std::getline(sk, line); ++lines) {
        std::istringstream ls(line);
        int idx, parent;
        Vec3 p;
        REQUIRE(ls >> idx >> p.x() >> p.y() >> p.z() >> parent);
        CHECK(idx == lines);
        CHECK(parent == rig.skeleton.joints[std::size_t(lines)].parent);
        CHECK((p - rig.skeleton.joints[std::size_t(lines)].position).norm() < 1e-6);
    }
    CHECK(lines == nj);
    std::istringstream at(slurp(dir + "/attachment.out"));
    Eigen::Index v = 0;
    for (std::string line; std::getline(at, line); ++v) {
        std::istringstream ls(line);
        std::vector<double> w;
        for (double x; ls >> x;) w.push_back(x);
        REQUIRE(w.size() == std::size_t(nj - 1)); // one per bone
        double sum = 0;
        for (double x : w) sum += x;
        CHECK(sum == Approx(1.0).margin(5e-4 * nj)); // 4-decimal rounding
    }
    CHECK(v == rig.mesh.V.rows());
}
