#include "autorig/core/errors.h"
#include "autorig/io/animation_io.h"
#include "autorig/io/gltf_export.h"
#include "autorig/skin/skinning_decomposition.h"
#include "synthetic_rig.h"
#include "test_util.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include <fstream>
#include <limits>

using namespace autorig;
using autorig::test::out;
using autorig::test::require_shared;
using autorig::test::run_cli;
using autorig::test::shared_data;

namespace {

// Rows of W sum to one, are non-negative and have at most K entries.
void check_weights(const Weights& W, int K) {
    for (int i = 0; i < W.outerSize(); ++i) {
        double s = 0;
        int n = 0;
        for (Weights::InnerIterator it(W, i); it; ++it) {
            REQUIRE(it.value() >= 0.0);
            s += it.value();
            ++n;
        }
        REQUIRE(n <= K);
        REQUIRE(s == Approx(1.0).margin(1e-9));
    }
}

std::string quote(const std::string& s) { return "'" + s + "'"; }

void write_obj(const std::string& path, const Points& V, const Triangles& F) {
    std::ofstream o(path);
    o.precision(17);
    for (int i = 0; i < V.rows(); ++i) o << "v " << V(i, 0) << " " << V(i, 1) << " " << V(i, 2) << "\n";
    for (int f = 0; f < F.rows(); ++f) o << "f " << F(f, 0) + 1 << " " << F(f, 1) + 1 << " " << F(f, 2) + 1 << "\n";
}

/// Frames played back from a rig's first clip: forward kinematics of the local TRS, then
/// skinning with the bind pose of joint positions with identity rotation.
std::vector<Points> play_clip(const Rig& rig) {
    const auto& clip = rig.clips.at(0);
    const auto& J = rig.skeleton.joints;
    std::vector<Points> frames;
    for (std::size_t t = 0; t < clip.times.size(); ++t) {
        std::vector<Eigen::Matrix3d> R(J.size());
        std::vector<Vec3> T(J.size());
        for (std::size_t b = 0; b < J.size(); ++b) {
            const Eigen::Matrix3d Rl = clip.rotations[t][b].normalized().toRotationMatrix();
            const Vec3 Tl = clip.translations[t][b];
            if (J[b].parent < 0) {
                R[b] = Rl;
                T[b] = Tl;
            } else {
                R[b] = R[J[b].parent] * Rl;
                T[b] = R[J[b].parent] * Tl + T[J[b].parent];
            }
        }
        // Skinning matrix = world * bind^-1, bind = translate(joint position).
        std::vector<Eigen::Matrix3d> SR(J.size());
        std::vector<Vec3> ST(J.size());
        for (std::size_t b = 0; b < J.size(); ++b) {
            SR[b] = R[b];
            ST[b] = T[b] - R[b] * J[b].position;
        }
        frames.push_back(skin_frames(rig.mesh.V, rig.weights, {SR}, {ST}, 1)[0]);
    }
    return frames;
}

} // namespace

TEST_CASE("synthetic linear blend skinning rig is recovered", "[from_animation]") {
    const auto a = synthetic::tube(40, 30, 6, 40);
    SkinningDecompositionOptions o;
    o.bones = 6;
    const SkinningDecomposition d = decompose_animation(a.rest, a.F, a.frames, o);
    INFO("E_RMS " << d.metrics.e_rms << " iterations " << d.metrics.iterations);
    CHECK(d.metrics.bones == 6);
    CHECK(d.metrics.e_rms < 0.05);
    CHECK(d.metrics.distortion_percent < 0.05);
    check_weights(d.weights, o.max_influences);
    // The bones form one chain-like tree, parents first.
    int roots = 0;
    for (std::size_t b = 0; b < d.parents.size(); ++b) {
        CHECK(d.parents[b] < static_cast<int>(b));
        roots += d.parents[b] < 0;
    }
    CHECK(roots == 1);
    // Every recovered motion is rigid.
    for (const auto& frame : d.rotations)
        for (const auto& R : frame) {
            CHECK((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-9);
            CHECK(R.determinant() == Approx(1.0).margin(1e-9));
        }
}

TEST_CASE("automatic bone count finds the generating rig", "[from_animation]") {
    const auto a = synthetic::tube(40, 30, 5, 40, 3);
    SkinningDecompositionOptions o; // bones = 0: automatic
    o.target_erms = 0.1;
    const SkinningDecomposition d = decompose_animation(a.rest, a.F, a.frames, o);
    INFO("E_RMS " << d.metrics.e_rms << " bones " << d.metrics.bones);
    CHECK(d.metrics.bones == 5);
    CHECK(d.metrics.e_rms < 0.1);
}

TEST_CASE("decomposition does not depend on the thread count", "[from_animation]") {
    const auto a = synthetic::tube(20, 16, 4, 12);
    SkinningDecompositionOptions o;
    o.bones = 4;
    o.threads = 1;
    const auto d1 = decompose_animation(a.rest, a.F, a.frames, o);
    o.threads = 2;
    const auto d2 = decompose_animation(a.rest, a.F, a.frames, o);
    REQUIRE(d1.weights.nonZeros() == d2.weights.nonZeros());
    CHECK(Eigen::MatrixXd(d1.weights) == Eigen::MatrixXd(d2.weights));
    for (std::size_t t = 0; t < d1.rotations.size(); ++t)
        for (std::size_t b = 0; b < d1.rotations[t].size(); ++b) {
            CHECK(d1.rotations[t][b] == d2.rotations[t][b]);
            CHECK(d1.translations[t][b] == d2.translations[t][b]);
        }
}

TEST_CASE("UV-seam copies are welded and keep the input vertex order", "[from_animation]") {
    auto a = synthetic::tube(20, 16, 3, 10);
    // Duplicate the seam column (s = 0) as separate vertices, as a UV seam would.
    const int rings = 20, segs = 16, n = int(a.rest.rows());
    Points rest(n + rings, 3);
    rest.topRows(n) = a.rest;
    for (int r = 0; r < rings; ++r) rest.row(n + r) = a.rest.row(r * segs);
    std::vector<Points> frames;
    for (const auto& f : a.frames) {
        Points P(n + rings, 3);
        P.topRows(n) = f;
        for (int r = 0; r < rings; ++r) P.row(n + r) = f.row(r * segs);
        frames.push_back(P);
    }
    Triangles F = a.F;
    for (int f = 0; f < F.rows(); ++f)
        for (int k = 0; k < 3; ++k)
            if (F(f, k) % segs == 0 && f % 2 == 0) F(f, k) = n + F(f, k) / segs; // half the faces use the copy
    SkinningDecompositionOptions o;
    o.bones = 3;
    const auto d = decompose_animation(rest, F, frames, o);
    CHECK(d.metrics.welded_vertices == rings);
    REQUIRE(d.weights.rows() == n + rings);
    for (int r = 0; r < rings; ++r)
        CHECK(Eigen::RowVectorXd(d.weights.row(n + r)) == Eigen::RowVectorXd(d.weights.row(r * segs)));
    CHECK(d.metrics.e_rms < 0.05);
}

TEST_CASE("CraGL cylinder and cube are reconstructed with distortion under 1%", "[from_animation]") {
    if (!require_shared("anim")) return;
    for (const std::string name : {"cylinder", "cube"}) {
        const std::string dir = shared_data("anim/cragl-" + name + "/");
        const AnimatedMesh anim = load_frame_sequence(glob_files(dir + name + "-*.obj"), dir + name + ".obj");
        REQUIRE(anim.frames.size() == 4);
        SkinningDecompositionOptions o;
        o.bones = 4; // the ground-truth rigs have 4 bones
        const auto d = decompose_animation(anim.rest.V, anim.rest.F, anim.frames, o);
        INFO(name << ": distortion " << d.metrics.distortion_percent << "%, E_RMS " << d.metrics.e_rms);
        CHECK(d.metrics.distortion_percent < 1.0);
        check_weights(d.weights, 4);
        // Reconstruction from the returned parts agrees with the reported metrics.
        const auto recon = skin_frames(d.rest, d.weights, d.rotations, d.translations);
        CHECK(animation_error(d.rest, anim.frames, recon).distortion_percent ==
              Approx(d.metrics.distortion_percent).epsilon(1e-9));
    }
}

TEST_CASE("from-animation CLI writes a glTF whose clip replays the frames", "[from_animation][cli]") {
    if (!require_shared("anim")) return;
    const std::string dir = shared_data("anim/cragl-cylinder/");
    const std::string glb = out("from_animation_cylinder.glb"), report = out("from_animation_cylinder.json");
    const auto r = run_cli("from-animation -q --frames " + quote(dir + "cylinder-*.obj") + " --rest " +
                           quote(dir + "cylinder.obj") + " --bones 4 -o " + quote(glb) + " --report " + quote(report));
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    std::ifstream in(report);
    const auto j = nlohmann::json::parse(in);
    CHECK(j["bones"] == 4);
    CHECK(j["frames"] == 4);
    CHECK(j["distortion_percent"].get<double>() < 1.0);
    for (const char* key : {"rmse", "e_rms", "compression_ratio", "seconds", "max_influences"}) CHECK(j.contains(key));

    const Rig rig = load_rigged_gltf(glb);
    REQUIRE(rig.clips.size() == 1);
    REQUIRE(rig.clips[0].times.size() == 4);
    const AnimatedMesh anim = load_frame_sequence(glob_files(dir + "cylinder-*.obj"), dir + "cylinder.obj");
    const auto played = play_clip(rig);
    const auto m = animation_error(anim.rest.V, anim.frames, played);
    INFO("replayed distortion " << m.distortion_percent);
    CHECK(m.distortion_percent < 1.0);
}

TEST_CASE("bad frames are input errors (exit 2)", "[from_animation][cli]") {
    const auto a = synthetic::tube(10, 8, 2, 3);
    const std::string dir = out("from_animation_bad/");
    std::filesystem::create_directories(dir);
    write_obj(dir + "rest.obj", a.rest, a.F);
    write_obj(dir + "f1.obj", a.frames[0], a.F);
    // Fewer vertices.
    const Points fewer = a.frames[1].topRows(a.rest.rows() - 8);
    Triangles Ff(0, 3);
    std::vector<Eigen::RowVector3i> keep;
    for (int f = 0; f < a.F.rows(); ++f)
        if (a.F.row(f).maxCoeff() < fewer.rows()) keep.push_back(a.F.row(f));
    Ff.resize(int(keep.size()), 3);
    for (int f = 0; f < Ff.rows(); ++f) Ff.row(f) = keep[f];
    write_obj(dir + "f2.obj", fewer, Ff);
    auto r = run_cli("from-animation -q --frames " + quote(dir + "f*.obj") + " --rest " + quote(dir + "rest.obj") +
                     " -o " + quote(dir + "out.glb"));
    CHECK(r.exit_code == 2);
    CHECK(r.err.find("f2.obj") != std::string::npos);
    // A NaN coordinate.
    std::filesystem::remove(dir + "f2.obj");
    {
        std::ofstream o(dir + "f3.obj");
        o << "v nan 0 0\n";
        for (int i = 1; i < a.rest.rows(); ++i)
            o << "v " << a.rest(i, 0) << " " << a.rest(i, 1) << " " << a.rest(i, 2) << "\n";
        for (int f = 0; f < a.F.rows(); ++f)
            o << "f " << a.F(f, 0) + 1 << " " << a.F(f, 1) + 1 << " " << a.F(f, 2) + 1 << "\n";
    }
    r = run_cli("from-animation -q --frames " + quote(dir + "f*.obj") + " --rest " + quote(dir + "rest.obj") + " -o " +
                quote(dir + "out.glb"));
    CHECK(r.exit_code == 2);
    CHECK(!std::filesystem::exists(dir + "out.glb"));
    // Nothing matches the pattern.
    CHECK(
        run_cli("from-animation -q --frames " + quote(dir + "none*.obj") + " -o " + quote(dir + "out.glb")).exit_code ==
        2);

    // The library rejects the same problems directly.
    std::vector<Points> frames{a.frames[0], a.frames[1].topRows(5)};
    CHECK_THROWS_AS(decompose_animation(a.rest, a.F, frames), InputError);
    frames = {a.frames[0]};
    frames[0](3, 1) = std::numeric_limits<double>::quiet_NaN();
    CHECK_THROWS_AS(decompose_animation(a.rest, a.F, frames), InputError);
    CHECK_THROWS_AS(decompose_animation(a.rest, a.F, {}), InputError);
}

TEST_CASE("morph-target glTF input is decomposed", "[from_animation][cli]") {
    const auto a = synthetic::tube(16, 12, 3, 6);
    const int n = int(a.rest.rows()), nt = int(a.frames.size());
    // One buffer: indices, base positions, one displacement per frame, key times, weights.
    tinygltf::Model m;
    tinygltf::Buffer buf;
    auto append = [&](const void* p, std::size_t bytes) {
        const std::size_t off = buf.data.size();
        const auto* c = static_cast<const unsigned char*>(p);
        buf.data.insert(buf.data.end(), c, c + bytes);
        while (buf.data.size() % 4) buf.data.push_back(0);
        return off;
    };
    auto add_accessor = [&](std::size_t off, std::size_t bytes, int comp, int type, std::size_t count, int target,
                            std::vector<double> mn = {}, std::vector<double> mx = {}) {
        tinygltf::BufferView bv;
        bv.buffer = 0;
        bv.byteOffset = off;
        bv.byteLength = bytes;
        if (target) bv.target = target;
        m.bufferViews.push_back(bv);
        tinygltf::Accessor acc;
        acc.bufferView = int(m.bufferViews.size()) - 1;
        acc.componentType = comp;
        acc.type = type;
        acc.count = count;
        acc.minValues = mn;
        acc.maxValues = mx;
        m.accessors.push_back(acc);
        return int(m.accessors.size()) - 1;
    };
    auto vec3 = [&](const Points& P) {
        std::vector<float> f;
        for (int i = 0; i < P.rows(); ++i)
            for (int k = 0; k < 3; ++k) f.push_back(float(P(i, k)));
        std::vector<double> mn(3, 1e30), mx(3, -1e30);
        for (std::size_t i = 0; i < f.size(); ++i) {
            mn[i % 3] = std::min(mn[i % 3], double(f[i]));
            mx[i % 3] = std::max(mx[i % 3], double(f[i]));
        }
        const std::size_t off = append(f.data(), f.size() * 4);
        return add_accessor(off, f.size() * 4, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, P.rows(),
                            TINYGLTF_TARGET_ARRAY_BUFFER, mn, mx);
    };
    std::vector<std::uint32_t> idx;
    for (int f = 0; f < a.F.rows(); ++f)
        for (int k = 0; k < 3; ++k) idx.push_back(std::uint32_t(a.F(f, k)));
    const std::size_t ioff = append(idx.data(), idx.size() * 4);
    const int iacc = add_accessor(ioff, idx.size() * 4, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR,
                                  idx.size(), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    tinygltf::Primitive prim;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    prim.indices = iacc;
    prim.attributes["POSITION"] = vec3(a.rest);
    for (int t = 0; t < nt; ++t) prim.targets.push_back({{"POSITION", vec3(a.frames[t] - a.rest)}});
    std::vector<float> times, weights;
    for (int t = 0; t < nt; ++t) {
        times.push_back(0.5f * float(t));
        for (int j = 0; j < nt; ++j) weights.push_back(j == t ? 1.f : 0.f);
    }
    const std::size_t toff = append(times.data(), times.size() * 4);
    const int tacc = add_accessor(toff, times.size() * 4, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_SCALAR, nt, 0,
                                  {0.0}, {0.5 * (nt - 1)});
    const std::size_t woff = append(weights.data(), weights.size() * 4);
    const int wacc =
        add_accessor(woff, weights.size() * 4, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_SCALAR, weights.size(), 0);
    m.buffers.push_back(buf);
    tinygltf::Mesh mesh;
    mesh.primitives.push_back(prim);
    mesh.weights.assign(nt, 0.0);
    m.meshes.push_back(mesh);
    tinygltf::Node node;
    node.mesh = 0;
    m.nodes.push_back(node);
    tinygltf::Scene scene;
    scene.nodes.push_back(0);
    m.scenes.push_back(scene);
    m.defaultScene = 0;
    tinygltf::Animation anim;
    tinygltf::AnimationSampler smp;
    smp.input = tacc;
    smp.output = wacc;
    smp.interpolation = "STEP";
    anim.samplers.push_back(smp);
    tinygltf::AnimationChannel ch;
    ch.sampler = 0;
    ch.target_node = 0;
    ch.target_path = "weights";
    anim.channels.push_back(ch);
    m.animations.push_back(anim);
    m.asset.version = "2.0";
    const std::string in = out("from_animation_morph.glb"), res = out("from_animation_morph_out.glb");
    tinygltf::TinyGLTF writer;
    REQUIRE(writer.WriteGltfSceneToFile(&m, in, true, true, false, true));

    const AnimatedMesh am = load_animated_gltf(in);
    REQUIRE(am.frames.size() == std::size_t(nt));
    REQUIRE(am.rest.V.rows() == n);
    CHECK((am.frames[2] - a.frames[2]).cwiseAbs().maxCoeff() < 1e-5);
    CHECK(am.times.size() == std::size_t(nt));

    const auto r = run_cli("from-animation --json --gltf " + quote(in) + " --bones 3 -o " + quote(res));
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    const auto j = nlohmann::json::parse(r.out);
    CHECK(j["frames"] == nt);
    CHECK(j["distortion_percent"].get<double>() < 1.0);
    const Rig rig = load_rigged_gltf(res);
    REQUIRE(rig.clips.size() == 1);
    CHECK(rig.clips[0].times.back() == Approx(0.5 * (nt - 1)));
}
