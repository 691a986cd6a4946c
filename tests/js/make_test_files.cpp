// Writes the glTF files that the JavaScript checks (validate.mjs, skin_check.mjs)
// read: the artist-rigged characters through save_gltf, plus variants that exercise
// the frame rotation, more than four influences, materials and animation clips.
// Usage: make_test_files OUT_DIR
#include "autorig/core/errors.h"
#include "autorig/io/gltf_export.h"
#include "autorig/io/motion.h"
#include "autorig/skin/retarget.h"

#include "../character_rig.h"

#include <filesystem>
#include <iostream>

using namespace autorig;

namespace {

// A tiny valid PNG (2x2 RGBA), so a texture goes through the writer.
const unsigned char kPng[] = {
    0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44, 0x52, 0x00, 0x00, 0x00,
    0x02, 0x00, 0x00, 0x00, 0x02, 0x08, 0x06, 0x00, 0x00, 0x00, 0x72, 0xb6, 0x0d, 0x24, 0x00, 0x00, 0x00, 0x16, 0x49,
    0x44, 0x41, 0x54, 0x78, 0x9c, 0x63, 0xf8, 0xcf, 0xc0, 0xf0, 0x1f, 0x88, 0x19, 0xfe, 0x33, 0x30, 0x00, 0x00, 0x2b,
    0xf4, 0x05, 0xfb, 0xe1, 0x0c, 0x9c, 0x75, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};

// Spreads 10% of each vertex's weight over up to `extra` further joints (nearest
// first), so rows have more than four influences.
Weights widen(const Rig& rig, int extra) {
    std::vector<Eigen::Triplet<double>> t;
    const int nj = int(rig.skeleton.joints.size());
    for (Eigen::Index v = 0; v < rig.weights.rows(); ++v) {
        std::vector<char> used(static_cast<std::size_t>(nj), 0);
        for (Weights::InnerIterator it(rig.weights, v); it; ++it) {
            t.emplace_back(int(v), int(it.col()), 0.9 * it.value());
            used[std::size_t(it.col())] = 1;
        }
        std::vector<std::pair<double, int>> cand;
        for (int j = 0; j < nj; ++j)
            if (!used[std::size_t(j)])
                cand.push_back({(rig.skeleton.joints[std::size_t(j)].position - Vec3(rig.mesh.V.row(v))).norm(), j});
        std::sort(cand.begin(), cand.end());
        const int n = std::min<int>(extra, int(cand.size()));
        for (int i = 0; i < n; ++i) t.emplace_back(int(v), cand[std::size_t(i)].second, 0.1 / n);
    }
    Weights W(rig.weights.rows(), rig.weights.cols());
    W.setFromTriplets(t.begin(), t.end());
    return W;
}

} // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::cerr << "usage: make_test_files OUT_DIR\n";
        return 1;
    }
    const std::string out = argv[1];
    const std::string data = AUTORIG_SHARED_DATA_DIR;
    try {
        std::filesystem::create_directories(out);
        for (const auto& name : autorig_test::character_names())
            save_gltf(out + "/" + name + ".glb", autorig_test::character_rig(data, name));

        // JSON variant with an embedded data: URI buffer.
        save_gltf(out + "/riggedfigure.gltf", autorig_test::character_rig(data, "riggedfigure"));

        // A Z-up input (the same character, rotated): the file must come out Y-up.
        {
            Rig rig = autorig_test::character_rig(data, "cesiumman");
            const Eigen::Matrix3d R = orientation_rotation(Axis::PosZ, Axis::NegY); // input -> canonical
            rig.mesh.V = rig.mesh.V * R;                                            // rows: canonical -> input is R^T
            for (auto& j : rig.skeleton.joints) j.position = R.transpose() * j.position;
            rig.frame.rotation = R;
            rig.frame.up = Axis::PosZ;
            rig.frame.forward = Axis::NegY;
            save_gltf(out + "/cesiumman_zup.glb", rig);
        }

        // More than four influences: JOINTS_1 / WEIGHTS_1.
        {
            Rig rig = autorig_test::character_rig(data, "cesiumman");
            rig.weights = widen(rig, 3);
            GltfExportOptions o;
            o.max_influences = 7;
            save_gltf(out + "/cesiumman_7influences.glb", rig, o);
        }

        // More than 256 joints: UNSIGNED_SHORT joint indices. 300 extra joints hang
        // under the root; every vertex gives 20% of its weight to one of them.
        {
            Rig rig = autorig_test::character_rig(data, "riggedfigure");
            const int base = int(rig.skeleton.joints.size());
            for (int k = 0; k < 300; ++k) {
                Joint j;
                j.name = "extra" + std::to_string(k);
                j.parent = 0;
                j.position = rig.skeleton.joints[0].position + Vec3(0.001 * (k % 10), 0.001 * (k / 10), 0.0);
                rig.skeleton.joints.push_back(j);
            }
            std::vector<Eigen::Triplet<double>> t;
            for (Eigen::Index v = 0; v < rig.weights.rows(); ++v) {
                for (Weights::InnerIterator it(rig.weights, v); it; ++it)
                    t.emplace_back(int(v), int(it.col()), 0.8 * it.value());
                t.emplace_back(int(v), base + int(v % 300), 0.2);
            }
            rig.weights.resize(rig.weights.rows(), Eigen::Index(rig.skeleton.joints.size()));
            rig.weights.setFromTriplets(t.begin(), t.end());
            GltfExportOptions o;
            o.max_influences = 5;
            save_gltf(out + "/riggedfigure_319joints.glb", rig, o);
        }

        // Materials, UVs and a texture: two primitives sharing one vertex buffer.
        {
            Rig rig = autorig_test::character_rig(data, "riggedfigure");
            const auto& V = rig.mesh.V;
            const Vec3 lo = V.colwise().minCoeff(), hi = V.colwise().maxCoeff();
            rig.mesh.UV.resize(V.rows(), 2);
            for (Eigen::Index i = 0; i < V.rows(); ++i)
                rig.mesh.UV.row(i) << (V(i, 0) - lo.x()) / (hi.x() - lo.x()), (V(i, 1) - lo.y()) / (hi.y() - lo.y());
            Material skin, cloth;
            skin.name = "skin";
            skin.base_color = Eigen::Vector4d(0.8, 0.6, 0.5, 1.0);
            skin.base_color_image.assign(kPng, kPng + sizeof(kPng));
            skin.base_color_mime = "image/png";
            cloth.name = "cloth";
            cloth.base_color = Eigen::Vector4d(0.2, 0.3, 0.7, 1.0);
            cloth.roughness = 0.6;
            rig.mesh.materials = {skin, cloth};
            rig.mesh.face_material.resize(rig.mesh.F.rows());
            for (Eigen::Index f = 0; f < rig.mesh.F.rows(); ++f)
                rig.mesh.face_material[f] = V(rig.mesh.F(f, 0), 1) > (lo.y() + hi.y()) / 2 ? 0 : 1;
            save_gltf(out + "/riggedfigure_materials.glb", rig);
        }

        // Animation: motions retargeted onto the artist skeleton renamed to template roles.
        {
            Rig rig = autorig_test::character_rig(data, "cesiumman", true);
            Skeleton canon = rig.skeleton;
            for (auto& j : canon.joints) j.position = rig.frame.rotation * j.position;
            for (const char* m :
                 {"pinocchio/motions/walk.txt", "motion/fair1_jumping.bvh", "motion/cmu1_jumping_jacks.bvh",
                  "motion/rokoko_jesse_dance.bvh", "motion/cmu_02_03_run_dazfriendly.bvh"}) {
                AnimationClip clip = retarget(load_motion(data + "/" + m), canon);
                rig.clips.push_back(std::move(clip));
            }
            save_gltf(out + "/cesiumman_animated.glb", rig);

            // A floor under the feet set aside as the ground (Rig::ground): its own
            // unskinned node, which must stay put while the walk plays.
            autorig_test::add_ground_quad(rig, 0.75);
            rig.clips.resize(1);
            save_gltf(out + "/cesiumman_ground.glb", rig);
        }
    } catch (const Error& e) {
        std::cerr << e.what() << "\n";
        return e.exit_code();
    }
    return 0;
}
