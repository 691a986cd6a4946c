// Rigged glTF writer and reader. The rules (docs/gltf.md) come from the glTF 2.0
// specification and from what the Khronos validator and three.js check.
#include "autorig/io/gltf_export.h"

#include "autorig/core/errors.h"
#include "autorig/core/file_util.h"
#include "autorig/io/gltf_document.h"

#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <sstream>

namespace autorig {

namespace {

std::string lower_extension(const std::string& path) {
    const auto slash = path.find_last_of("/\\");
    const auto dot = path.find_last_of('.');
    if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
    std::string ext = path.substr(dot + 1);
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    return ext;
}

// One growing binary buffer; every view starts 4-byte aligned (vertex attributes
// and float data must be aligned to their component size, and GLB chunks to 4).
class BufferBuilder {
public:
    explicit BufferBuilder(tinygltf::Model& model) : model_(model) {}

    int add_view(const void* bytes, std::size_t size, int target) {
        while (data_.size() % 4 != 0) data_.push_back(0);
        tinygltf::BufferView view;
        view.buffer = 0;
        view.byteOffset = data_.size();
        view.byteLength = size;
        view.target = target;
        const auto* p = static_cast<const unsigned char*>(bytes);
        data_.insert(data_.end(), p, p + size);
        model_.bufferViews.push_back(view);
        return int(model_.bufferViews.size()) - 1;
    }

    template <class T>
    int add_accessor(const std::vector<T>& values, int component_type, int type, std::size_t count, int target,
                     bool with_min_max = false, int components = 1) {
        tinygltf::Accessor acc;
        acc.bufferView = add_view(values.data(), values.size() * sizeof(T), target);
        acc.byteOffset = 0;
        acc.componentType = component_type;
        acc.type = type;
        acc.count = count;
        if (with_min_max && count > 0) {
            acc.minValues.assign(components, 0.0);
            acc.maxValues.assign(components, 0.0);
            for (int c = 0; c < components; ++c) {
                double lo = double(values[c]), hi = double(values[c]);
                for (std::size_t i = 1; i < count; ++i) {
                    const double v = double(values[i * components + c]);
                    lo = std::min(lo, v);
                    hi = std::max(hi, v);
                }
                acc.minValues[c] = lo;
                acc.maxValues[c] = hi;
            }
        }
        model_.accessors.push_back(acc);
        return int(model_.accessors.size()) - 1;
    }

    std::vector<unsigned char>& data() { return data_; }

private:
    tinygltf::Model& model_;
    std::vector<unsigned char> data_;
};

constexpr int kArrayBuffer = TINYGLTF_TARGET_ARRAY_BUFFER;
constexpr int kElementArrayBuffer = TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER;

Points area_weighted_normals(const Points& V, const Triangles& F) {
    Points N = Points::Zero(V.rows(), 3);
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
        const Vec3 a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
        const Vec3 n = (b - a).cross(c - a); // length = twice the area: area weighting
        for (int k = 0; k < 3; ++k) N.row(F(f, k)) += n.transpose();
    }
    return N;
}

// Unit float normals; a zero or non-finite normal falls back to the face-based one,
// then to +Y, because the validator rejects non-unit NORMAL values.
std::vector<float> unit_normals(const Points& N, const Points& fallback) {
    std::vector<float> out(std::size_t(N.rows()) * 3);
    for (Eigen::Index i = 0; i < N.rows(); ++i) {
        Vec3 n = N.row(i);
        if (!(n.allFinite() && n.norm() > 1e-20)) n = fallback.row(i);
        if (!(n.allFinite() && n.norm() > 1e-20)) n = Vec3(0, 1, 0);
        n.normalize();
        for (int c = 0; c < 3; ++c) out[std::size_t(i) * 3 + c] = float(n[c]);
    }
    return out;
}

struct Influence {
    int joint;
    double weight;
};

// The `k` largest positive weights of each row, as floats summing to 1.
// Ties keep the lower joint index first so the output is deterministic.
void vertex_influences(const Weights& W, int v, int k, std::vector<int>& joints, std::vector<float>& weights) {
    std::vector<Influence> inf;
    for (Weights::InnerIterator it(W, v); it; ++it)
        if (it.value() > 0 && std::isfinite(it.value())) inf.push_back({int(it.col()), it.value()});
    std::sort(inf.begin(), inf.end(), [](const Influence& a, const Influence& b) {
        return a.weight != b.weight ? a.weight > b.weight : a.joint < b.joint;
    });
    if (int(inf.size()) > k) inf.resize(std::size_t(k));
    if (inf.empty()) inf.push_back({0, 1.0}); // unweighted vertex: rigid with the root
    double sum = 0;
    for (const auto& i : inf) sum += i.weight;
    joints.assign(inf.size(), 0);
    weights.assign(inf.size(), 0.f);
    double fsum = 0;
    for (std::size_t s = 0; s < inf.size(); ++s) {
        joints[s] = inf[s].joint;
        weights[s] = float(inf[s].weight / sum);
        fsum += double(weights[s]);
    }
    // Put the float rounding residue on the largest weight so the sum is 1 in float.
    weights[0] = float(double(weights[0]) + (1.0 - fsum));
}

tinygltf::Value to_value(const std::vector<double>& v) {
    tinygltf::Value::Array a;
    for (double x : v) a.emplace_back(x);
    return tinygltf::Value(std::move(a));
}

} // namespace

void save_gltf(const std::string& path, const Rig& rig, const GltfExportOptions& options) {
    const std::string ext = lower_extension(path);
    if (ext != "glb" && ext != "gltf") throw OutputError(path + ": glTF output needs a .glb or .gltf extension");
    const bool binary = ext == "glb";

    const Mesh& mesh = rig.mesh;
    const Skeleton& skel = rig.skeleton;
    const Eigen::Index nv = mesh.V.rows();
    const int nj = int(skel.joints.size());
    if (nv == 0 || mesh.F.rows() == 0) throw RigError(path + ": cannot write an empty mesh");
    if (nj == 0) throw RigError(path + ": cannot write a rig without joints");
    if (rig.weights.rows() != nv || rig.weights.cols() != nj)
        throw RigError(path + ": weights are " + std::to_string(rig.weights.rows()) + " by " +
                       std::to_string(rig.weights.cols()) + ", expected " + std::to_string(nv) + " by " +
                       std::to_string(nj));
    for (int j = 0; j < nj; ++j) {
        const int p = skel.joints[std::size_t(j)].parent;
        if (p >= j || (j > 0 && p < 0))
            throw RigError(path + ": skeleton joints must be parents first with one root at index 0");
    }
    if (mesh.F.minCoeff() < 0 || mesh.F.maxCoeff() >= nv) throw RigError(path + ": face index out of range");
    const int k = std::clamp(options.max_influences, 1, 8);

    const Eigen::Matrix3d R = rig.frame.rotation;
    tinygltf::Model model;
    BufferBuilder buf(model);

    model.asset.version = "2.0";
    model.asset.generator = options.generator;
    {
        // Enough to restore the input frame and the joint flags on reading back.
        tinygltf::Value::Object frame;
        std::vector<double> rot;
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) rot.push_back(R(r, c));
        frame["rotation"] = to_value(rot);
        frame["up"] = tinygltf::Value(to_string(rig.frame.up));
        frame["forward"] = tinygltf::Value(to_string(rig.frame.forward));
        tinygltf::Value::Array joints;
        for (const Joint& j : skel.joints) {
            tinygltf::Value::Object o;
            o["name"] = tinygltf::Value(j.name);
            if (j.symmetric >= 0) o["symmetric"] = tinygltf::Value(j.symmetric);
            if (j.foot) o["foot"] = tinygltf::Value(true);
            if (j.fat) o["fat"] = tinygltf::Value(true);
            if (j.tip) o["tip"] = tinygltf::Value(true);
            joints.emplace_back(std::move(o));
        }
        tinygltf::Value::Object sk;
        sk["name"] = tinygltf::Value(skel.name);
        sk["joints"] = tinygltf::Value(std::move(joints));
        tinygltf::Value::Object autorig;
        autorig["frame"] = tinygltf::Value(std::move(frame));
        autorig["skeleton"] = tinygltf::Value(std::move(sk));
        tinygltf::Value::Object extras;
        extras["autorig"] = tinygltf::Value(std::move(autorig));
        model.asset.extras = tinygltf::Value(std::move(extras));
    }

    // --- vertex data, rotated into canonical space -------------------------------
    const Points P = mesh.V * R.transpose();
    std::vector<float> pos(std::size_t(nv) * 3);
    for (Eigen::Index i = 0; i < nv; ++i)
        for (int c = 0; c < 3; ++c) pos[std::size_t(i) * 3 + c] = float(P(i, c));
    if (!std::all_of(pos.begin(), pos.end(), [](float x) { return std::isfinite(x); }))
        throw RigError(path + ": non-finite vertex position");

    tinygltf::Primitive proto;
    proto.mode = TINYGLTF_MODE_TRIANGLES;
    proto.attributes["POSITION"] = buf.add_accessor(pos, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3,
                                                    std::size_t(nv), kArrayBuffer, true, 3);
    if (mesh.N.rows() == nv || options.write_normals) {
        const Points face_n = area_weighted_normals(P, mesh.F);
        const Points N = mesh.N.rows() == nv ? Points(mesh.N * R.transpose()) : face_n;
        proto.attributes["NORMAL"] = buf.add_accessor(unit_normals(N, face_n), TINYGLTF_COMPONENT_TYPE_FLOAT,
                                                      TINYGLTF_TYPE_VEC3, std::size_t(nv), kArrayBuffer);
    }
    if (mesh.UV.rows() == nv) {
        std::vector<float> uv(std::size_t(nv) * 2);
        for (Eigen::Index i = 0; i < nv; ++i)
            for (int c = 0; c < 2; ++c) uv[std::size_t(i) * 2 + c] = float(mesh.UV(i, c));
        proto.attributes["TEXCOORD_0"] =
            buf.add_accessor(uv, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC2, std::size_t(nv), kArrayBuffer);
    }

    // A ground piece's primitives read the same vertex buffer without the skin attributes.
    const tinygltf::Primitive ground_proto = proto;

    // Skin attributes: 4 slots per set, 1 or 2 sets.
    const int sets = k > 4 ? 2 : 1;
    const bool short_joints = nj > 256;
    std::vector<std::vector<std::uint8_t>> j8(static_cast<std::size_t>(sets));
    std::vector<std::vector<std::uint16_t>> j16(static_cast<std::size_t>(sets));
    std::vector<std::vector<float>> wf(static_cast<std::size_t>(sets));
    for (int s = 0; s < sets; ++s) {
        (short_joints ? j16[std::size_t(s)].assign(std::size_t(nv) * 4, 0)
                      : j8[std::size_t(s)].assign(std::size_t(nv) * 4, 0));
        wf[std::size_t(s)].assign(std::size_t(nv) * 4, 0.f);
    }
    {
        std::vector<int> js;
        std::vector<float> ws;
        for (Eigen::Index v = 0; v < nv; ++v) {
            vertex_influences(rig.weights, int(v), k, js, ws);
            for (std::size_t slot = 0; slot < js.size(); ++slot) {
                const std::size_t s = slot / 4, idx = std::size_t(v) * 4 + slot % 4;
                if (short_joints)
                    j16[s][idx] = std::uint16_t(js[slot]);
                else
                    j8[s][idx] = std::uint8_t(js[slot]);
                wf[s][idx] = ws[slot];
            }
        }
    }
    for (int s = 0; s < sets; ++s) {
        const std::string n = std::to_string(s);
        proto.attributes["JOINTS_" + n] =
            short_joints ? buf.add_accessor(j16[std::size_t(s)], TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT,
                                            TINYGLTF_TYPE_VEC4, std::size_t(nv), kArrayBuffer)
                         : buf.add_accessor(j8[std::size_t(s)], TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE,
                                            TINYGLTF_TYPE_VEC4, std::size_t(nv), kArrayBuffer);
        proto.attributes["WEIGHTS_" + n] = buf.add_accessor(wf[std::size_t(s)], TINYGLTF_COMPONENT_TYPE_FLOAT,
                                                            TINYGLTF_TYPE_VEC4, std::size_t(nv), kArrayBuffer);
    }

    // --- materials and one primitive per material ----------------------------------
    const bool has_materials = mesh.face_material.size() == mesh.F.rows() && !mesh.materials.empty();
    const int nmat = int(mesh.materials.size());
    // A face is the ground's when its three vertices are (ground pieces are separate).
    const bool any_ground = rig.ground.size() == std::size_t(nv) &&
                            std::find(rig.ground.begin(), rig.ground.end(), char(1)) != rig.ground.end();
    auto ground_face = [&](Eigen::Index f) {
        for (int c = 0; c < 3; ++c)
            if (!rig.ground[std::size_t(mesh.F(f, c))]) return false;
        return true;
    };
    // Group faces by material (in material order; faces keep their order inside a
    // group); out-of-range ids go to a last group without material. [0]: skinned, [1]: ground.
    std::map<int, std::vector<Eigen::Index>> groups[2];
    for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
        const int a = mesh.F(f, 0), b = mesh.F(f, 1), c = mesh.F(f, 2);
        if (a == b || b == c || a == c) continue; // index-degenerate: draws nothing
        int m = has_materials ? mesh.face_material[f] : -1;
        if (m < 0 || m >= nmat) m = nmat; // sorts last
        groups[any_ground && ground_face(f) ? 1 : 0][m].push_back(f);
    }
    if (groups[0].empty())
        throw RigError(path + (groups[1].empty() ? ": every face is degenerate" : ": every face is the ground's"));
    const bool short_index = nv <= 65535; // 65535 is the primitive-restart value
    std::map<int, int> gltf_material;     // Mesh material -> glTF material, shared by both meshes
    auto material_index = [&](int m) {
        if (const auto it = gltf_material.find(m); it != gltf_material.end()) return it->second;
        const Material& mat = mesh.materials[std::size_t(m)];
        tinygltf::Material gm;
        gm.name = mat.name;
        gm.pbrMetallicRoughness.baseColorFactor = {mat.base_color[0], mat.base_color[1], mat.base_color[2],
                                                   mat.base_color[3]};
        gm.pbrMetallicRoughness.metallicFactor = std::clamp(mat.metallic, 0.0, 1.0);
        gm.pbrMetallicRoughness.roughnessFactor = std::clamp(mat.roughness, 0.0, 1.0);
        gm.doubleSided = mat.double_sided;
        if (mat.base_color[3] < 1.0) gm.alphaMode = "BLEND";
        if (!mat.base_color_image.empty() && mesh.UV.rows() == nv) {
            tinygltf::Image img;
            img.name = mat.name;
            img.mimeType = mat.base_color_mime.empty() ? "image/png" : mat.base_color_mime;
            img.bufferView = buf.add_view(mat.base_color_image.data(), mat.base_color_image.size(), 0);
            model.bufferViews.back().target = 0;
            model.images.push_back(img);
            if (model.samplers.empty()) {
                tinygltf::Sampler smp;
                smp.magFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
                smp.minFilter = TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_LINEAR;
                model.samplers.push_back(smp);
            }
            tinygltf::Texture tex;
            tex.sampler = 0;
            tex.source = int(model.images.size()) - 1;
            model.textures.push_back(tex);
            gm.pbrMetallicRoughness.baseColorTexture.index = int(model.textures.size()) - 1;
        }
        model.materials.push_back(gm);
        return gltf_material[m] = int(model.materials.size()) - 1;
    };
    for (int g = 0; g < 2; ++g) {
        if (groups[g].empty()) continue;
        tinygltf::Mesh gmesh;
        gmesh.name = g == 0 ? "mesh" : "ground";
        for (const auto& group : groups[g]) {
            const int m = group.first;
            const auto& faces = group.second; // a named reference: lambdas may not capture bindings before C++20
            tinygltf::Primitive prim = g == 0 ? proto : ground_proto;
            auto add_indices = [&](auto zero, int component_type) {
                std::vector<decltype(zero)> idx;
                idx.reserve(faces.size() * 3);
                for (Eigen::Index f : faces)
                    for (int c = 0; c < 3; ++c) idx.push_back(decltype(zero)(mesh.F(f, c)));
                return buf.add_accessor(idx, component_type, TINYGLTF_TYPE_SCALAR, idx.size(), kElementArrayBuffer);
            };
            prim.indices = short_index ? add_indices(std::uint16_t(0), TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT)
                                       : add_indices(std::uint32_t(0), TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT);
            if (m < nmat) prim.material = material_index(m);
            gmesh.primitives.push_back(std::move(prim));
        }
        model.meshes.push_back(std::move(gmesh));
    }

    // --- nodes: 0 = skinned mesh (scene root, no transform), 1.. = joints, last = ground
    std::vector<Vec3> cj(static_cast<std::size_t>(nj));
    for (int j = 0; j < nj; ++j) {
        cj[std::size_t(j)] = R * skel.joints[std::size_t(j)].position;
        if (!cj[std::size_t(j)].allFinite()) throw RigError(path + ": non-finite joint position");
    }
    std::vector<Vec3> rest_offset(static_cast<std::size_t>(nj));
    {
        tinygltf::Node mesh_node;
        mesh_node.name = "mesh";
        mesh_node.mesh = 0;
        mesh_node.skin = 0;
        model.nodes.push_back(mesh_node);
    }
    for (int j = 0; j < nj; ++j) {
        const Joint& jt = skel.joints[std::size_t(j)];
        tinygltf::Node node;
        node.name = jt.name;
        const Vec3 t = jt.parent < 0 ? cj[std::size_t(j)] : Vec3(cj[std::size_t(j)] - cj[std::size_t(jt.parent)]);
        rest_offset[std::size_t(j)] = t;
        if (t != Vec3::Zero()) node.translation = {t.x(), t.y(), t.z()};
        for (int c : skel.children(j)) node.children.push_back(c + 1);
        model.nodes.push_back(node);
    }
    tinygltf::Scene scene;
    scene.name = "Scene";
    scene.nodes.push_back(0);
    for (int j = 0; j < nj; ++j)
        if (skel.joints[std::size_t(j)].parent < 0) scene.nodes.push_back(j + 1);
    if (model.meshes.size() == 2) {
        // Last, so that joint j stays node j + 1; at the root, outside the skeleton.
        tinygltf::Node ground_node;
        ground_node.name = "ground";
        ground_node.mesh = 1;
        model.nodes.push_back(ground_node);
        scene.nodes.push_back(int(model.nodes.size()) - 1);
    }
    model.scenes.push_back(scene);
    model.defaultScene = 0;

    // Skin: bind pose has identity joint rotations, so each IBM is a translation by
    // minus the joint's canonical position.
    {
        std::vector<float> ibm(std::size_t(nj) * 16, 0.f);
        for (int j = 0; j < nj; ++j) {
            float* m = &ibm[std::size_t(j) * 16];
            m[0] = m[5] = m[10] = m[15] = 1.f;
            for (int c = 0; c < 3; ++c) m[12 + c] = float(-cj[std::size_t(j)][c]);
        }
        tinygltf::Skin skin;
        skin.name = skel.name.empty() ? "skeleton" : skel.name;
        skin.inverseBindMatrices =
            buf.add_accessor(ibm, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_MAT4, std::size_t(nj), 0);
        model.bufferViews.back().target = 0;
        skin.skeleton = 1;
        for (int j = 0; j < nj; ++j) skin.joints.push_back(j + 1);
        model.skins.push_back(skin);
    }

    // --- animation clips ----------------------------------------------------------
    for (std::size_t ci = 0; ci < rig.clips.size(); ++ci) {
        const AnimationClip& clip = rig.clips[ci];
        const std::size_t nf = clip.times.size();
        if (nf == 0) continue;
        if (clip.rotations.size() != nf || clip.translations.size() != nf)
            throw RigError(path + ": animation clip '" + clip.name + "' has inconsistent frame counts");
        std::vector<float> times(nf);
        for (std::size_t f = 0; f < nf; ++f) {
            times[f] = float(clip.times[f]);
            if (!std::isfinite(times[f]) || (f > 0 && !(times[f] > times[f - 1])))
                throw RigError(path + ": animation clip '" + clip.name + "' times are not strictly increasing");
        }
        tinygltf::Animation anim;
        anim.name = clip.name.empty() ? "clip" + std::to_string(ci) : clip.name;
        const int input = buf.add_accessor(times, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_SCALAR, nf, 0, true, 1);
        model.bufferViews.back().target = 0;
        for (int j = 0; j < nj; ++j) {
            std::vector<float> q(nf * 4);
            Eigen::Quaterniond prev(1, 0, 0, 0);
            bool moves = false;
            std::vector<float> t(nf * 3);
            for (std::size_t f = 0; f < nf; ++f) {
                if (clip.rotations[f].size() != std::size_t(nj) || clip.translations[f].size() != std::size_t(nj))
                    throw RigError(path + ": animation clip '" + clip.name + "' does not have one transform per joint");
                Eigen::Quaterniond r = clip.rotations[f][std::size_t(j)];
                if (!r.coeffs().allFinite() || r.norm() < 1e-12)
                    throw RigError(path + ": animation clip '" + clip.name + "' has an invalid rotation");
                r.normalize();
                if (r.dot(prev) < 0) r.coeffs() = -r.coeffs(); // shortest-path interpolation
                prev = r;
                // Normalize in float so that the stored quaternion is unit to float precision.
                Eigen::Vector4f qf = r.coeffs().cast<float>(); // x y z w, as glTF wants
                qf /= qf.norm();
                for (int c = 0; c < 4; ++c) q[f * 4 + std::size_t(c)] = qf[c];
                const Vec3& tr = clip.translations[f][std::size_t(j)];
                if (!tr.allFinite())
                    throw RigError(path + ": animation clip '" + clip.name + "' has a non-finite translation");
                if ((tr - rest_offset[std::size_t(j)]).norm() > 1e-9 * (1.0 + rest_offset[std::size_t(j)].norm()))
                    moves = true;
                for (int c = 0; c < 3; ++c) t[f * 3 + std::size_t(c)] = float(tr[c]);
            }
            auto add_channel = [&](int output, const char* target_path) {
                model.bufferViews.back().target = 0;
                tinygltf::AnimationSampler smp;
                smp.input = input;
                smp.output = output;
                smp.interpolation = "LINEAR";
                anim.samplers.push_back(smp);
                tinygltf::AnimationChannel ch;
                ch.sampler = int(anim.samplers.size()) - 1;
                ch.target_node = j + 1;
                ch.target_path = target_path;
                anim.channels.push_back(ch);
            };
            add_channel(buf.add_accessor(q, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC4, nf, 0), "rotation");
            // Translations equal to the rest offset are left out: the node keeps its own.
            if (moves)
                add_channel(buf.add_accessor(t, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, nf, 0),
                            "translation");
        }
        model.animations.push_back(std::move(anim));
    }

    // --- buffer and file ------------------------------------------------------------
    while (buf.data().size() % 4 != 0) buf.data().push_back(0);
    tinygltf::Buffer buffer;
    buffer.data = std::move(buf.data());
    model.buffers.push_back(std::move(buffer));

    tinygltf::TinyGLTF writer;
    std::ostringstream out(std::ios::binary);
    if (!writer.WriteGltfSceneToStream(&model, out, /*prettyPrint=*/!binary, /*writeBinary=*/binary))
        throw OutputError(path + ": could not serialize glTF");
    write_file_atomically(path, out.str());
}

// ===================================================================================
// Reading back
// ===================================================================================
namespace {

const tinygltf::Value* member(const tinygltf::Value& v, const char* key) {
    if (!v.IsObject() || !v.Has(key)) return nullptr;
    return &v.Get(key);
}

} // namespace

Rig load_rigged_gltf(const std::string& path) {
    // Rigged files are self-contained: no external files (docs/security.md).
    const GltfDocument doc(path, GltfFileAccess::None);
    const tinygltf::Model& model = doc.model();

    // Parents of every node, and world matrices of all of them: a node that no walk from
    // the roots reaches lies on a cycle.
    const std::size_t nn = model.nodes.size();
    const std::vector<int> parent = doc.node_parents();
    std::vector<int> roots;
    for (std::size_t i = 0; i < nn; ++i)
        if (parent[i] < 0) roots.push_back(int(i));
    const GltfNodes nodes = doc.walk(roots);
    if (std::find(nodes.reached.begin(), nodes.reached.end(), char(0)) != nodes.reached.end())
        doc.fail("cycle in the node hierarchy");

    int mesh_node = -1;
    for (std::size_t i = 0; i < nn; ++i)
        if (model.nodes[i].mesh >= 0 && model.nodes[i].skin >= 0) {
            mesh_node = int(i);
            break;
        }
    if (mesh_node < 0) doc.fail("no skinned mesh");
    const auto& mnode = model.nodes[std::size_t(mesh_node)];
    if (std::size_t(mnode.mesh) >= model.meshes.size() || std::size_t(mnode.skin) >= model.skins.size())
        doc.fail("skinned mesh node refers to a missing mesh or skin");
    const tinygltf::Skin& skin = model.skins[std::size_t(mnode.skin)];
    const int nj = int(skin.joints.size());
    if (nj == 0) doc.fail("skin without joints");

    Rig rig;
    // --- skeleton: skin joints sorted parents first (by depth, then skin order) -------
    std::vector<int> skin_index_of(nn, -1);
    for (int j = 0; j < nj; ++j) {
        const int n = skin.joints[std::size_t(j)];
        if (n < 0 || std::size_t(n) >= nn) doc.fail("skin joint out of range");
        skin_index_of[std::size_t(n)] = j;
    }
    // The node hierarchy has no cycle (above), so neither has the joints' one.
    std::vector<int> jparent(static_cast<std::size_t>(nj), -1), depth(std::size_t(nj), 0);
    for (int j = 0; j < nj; ++j) {
        int p = parent[std::size_t(skin.joints[std::size_t(j)])];
        while (p >= 0 && skin_index_of[std::size_t(p)] < 0) p = parent[std::size_t(p)];
        jparent[std::size_t(j)] = p >= 0 ? skin_index_of[std::size_t(p)] : -1;
        for (int q = jparent[std::size_t(j)]; q >= 0; q = jparent[std::size_t(q)]) ++depth[std::size_t(j)];
    }
    // Keep the skin's order when it is already parents first (ours always is);
    // otherwise sort by depth, which is parents first too.
    std::vector<int> order(static_cast<std::size_t>(nj));
    for (int j = 0; j < nj; ++j) order[std::size_t(j)] = j;
    bool parents_first = true;
    for (int j = 0; j < nj; ++j) parents_first = parents_first && jparent[std::size_t(j)] < j;
    if (!parents_first)
        std::stable_sort(order.begin(), order.end(),
                         [&](int a, int b) { return depth[std::size_t(a)] < depth[std::size_t(b)]; });
    std::vector<int> new_index(static_cast<std::size_t>(nj));
    for (int i = 0; i < nj; ++i) new_index[std::size_t(order[std::size_t(i)])] = i;

    std::vector<Eigen::Matrix4d> bind(static_cast<std::size_t>(nj));
    std::vector<Eigen::Matrix4d> ibm;
    if (skin.inverseBindMatrices >= 0) {
        ibm = doc.read_matrices(skin.inverseBindMatrices);
        if (ibm.size() != std::size_t(nj)) doc.fail("inverseBindMatrices count differs from the joint count");
    }
    for (int j = 0; j < nj; ++j)
        bind[std::size_t(j)] = ibm.empty() ? nodes.world[std::size_t(skin.joints[std::size_t(j)])]
                                           : Eigen::Matrix4d(ibm[std::size_t(j)].inverse());

    // Frame and joint flags stored by save_gltf.
    const tinygltf::Value* ar = member(model.asset.extras, "autorig");
    Frame frame;
    if (const tinygltf::Value* fr = ar ? member(*ar, "frame") : nullptr) {
        const tinygltf::Value* rot = member(*fr, "rotation");
        if (rot && rot->IsArray() && rot->ArrayLen() == 9) {
            for (int r = 0; r < 3; ++r)
                for (int c = 0; c < 3; ++c) {
                    const auto& e = rot->Get(r * 3 + c);
                    frame.rotation(r, c) = e.IsNumber() ? e.GetNumberAsDouble() : (r == c ? 1.0 : 0.0);
                }
            // Re-orthonormalize against rounding in the text.
            Eigen::JacobiSVD<Eigen::Matrix3d> svd(frame.rotation, Eigen::ComputeFullU | Eigen::ComputeFullV);
            frame.rotation = svd.matrixU() * svd.matrixV().transpose();
            if (frame.rotation.determinant() < 0) frame.rotation = Eigen::Matrix3d::Identity();
        }
        try {
            if (const auto* u = member(*fr, "up"))
                if (u->IsString()) frame.up = parse_axis(u->Get<std::string>());
            if (const auto* f = member(*fr, "forward"))
                if (f->IsString()) frame.forward = parse_axis(f->Get<std::string>());
        } catch (const InputError&) {
            frame.up = Axis::PosY;
            frame.forward = Axis::PosZ;
        }
    }
    const Eigen::Matrix3d Rt = frame.rotation.transpose();
    const tinygltf::Value* sk = ar ? member(*ar, "skeleton") : nullptr;
    const tinygltf::Value* sk_joints = sk ? member(*sk, "joints") : nullptr;
    if (sk_joints && !(sk_joints->IsArray() && int(sk_joints->ArrayLen()) == nj)) sk_joints = nullptr;
    if (sk)
        if (const auto* n = member(*sk, "name"))
            if (n->IsString()) rig.skeleton.name = n->Get<std::string>();
    if (rig.skeleton.name.empty()) rig.skeleton.name = skin.name;

    rig.skeleton.space = SkeletonSpace::Mesh;
    rig.skeleton.joints.resize(std::size_t(nj));
    for (int j = 0; j < nj; ++j) {
        Joint& jt = rig.skeleton.joints[std::size_t(new_index[std::size_t(j)])];
        jt.name = model.nodes[std::size_t(skin.joints[std::size_t(j)])].name;
        jt.parent = jparent[std::size_t(j)] < 0 ? -1 : new_index[std::size_t(jparent[std::size_t(j)])];
        const Vec3 c = bind[std::size_t(j)].block<3, 1>(0, 3);
        if (!c.allFinite()) doc.fail("joint '" + jt.name + "' has a singular or non-finite bind matrix");
        jt.position = Rt * c;
        if (sk_joints) {
            const auto& o = sk_joints->Get(j);
            auto flag = [&](const char* key) {
                const auto* v = member(o, key);
                return v && v->IsBool() && v->Get<bool>();
            };
            jt.foot = flag("foot");
            jt.fat = flag("fat");
            jt.tip = flag("tip");
            if (const auto* s = member(o, "symmetric"))
                if (s->IsInt() && s->GetNumberAsInt() >= 0 && s->GetNumberAsInt() < nj)
                    jt.symmetric = new_index[std::size_t(s->GetNumberAsInt())];
        }
    }
    for (int j = 1; j < nj; ++j)
        if (rig.skeleton.joints[std::size_t(j)].parent < 0) doc.fail("skin joints have more than one root");

    // --- mesh: primitives sharing a POSITION accessor share vertices ---------------
    // Then the ground: unskinned mesh nodes whose primitives read the skinned mesh's
    // vertex buffer (save_gltf's "ground" node); other unskinned meshes are not the rig's.
    std::vector<std::pair<int, bool>> meshes{{mnode.mesh, false}};
    for (std::size_t i = 0; i < nn; ++i)
        if (model.nodes[i].skin < 0 && model.nodes[i].mesh >= 0 &&
            std::size_t(model.nodes[i].mesh) < model.meshes.size() && model.nodes[i].mesh != mnode.mesh)
            meshes.emplace_back(model.nodes[i].mesh, true);
    std::map<int, int> offset_of_position; // POSITION accessor -> first vertex
    std::vector<double> V, N, UV;
    std::vector<std::vector<std::pair<int, double>>> infl;
    std::vector<int> F, FM;
    std::vector<char> face_ground;
    std::map<int, int> material_of; // glTF material -> Mesh material
    bool any_normals = true, any_uv = true;
    for (const auto& [mesh_index, is_ground] : meshes)
        for (const auto& prim : model.meshes[std::size_t(mesh_index)].primitives) {
            if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != -1) continue;
            const auto pit = prim.attributes.find("POSITION");
            if (pit == prim.attributes.end()) {
                if (is_ground) continue;
                doc.fail("primitive without POSITION");
            }
            int base;
            const auto known = offset_of_position.find(pit->second);
            if (is_ground && known == offset_of_position.end()) continue;
            const std::size_t count = doc.count(pit->second);
            if (known != offset_of_position.end()) {
                base = known->second;
            } else {
                base = int(V.size() / 3);
                offset_of_position[pit->second] = base;
                const auto p = doc.read(pit->second, 3);
                V.insert(V.end(), p.begin(), p.end());
                auto attr = [&](const char* name, int nc, std::vector<double>& dst, bool& all) {
                    const auto it = prim.attributes.find(name);
                    if (it == prim.attributes.end()) {
                        all = false;
                        dst.resize(V.size() / 3 * std::size_t(nc), 0.0);
                        return;
                    }
                    const auto a = doc.read(it->second, nc);
                    if (a.size() != count * std::size_t(nc))
                        doc.fail(std::string(name) + " count differs from POSITION");
                    dst.insert(dst.end(), a.begin(), a.end());
                };
                attr("NORMAL", 3, N, any_normals);
                attr("TEXCOORD_0", 2, UV, any_uv);
                infl.resize(V.size() / 3);
                for (int s = 0; s < 2; ++s) {
                    const auto jt = prim.attributes.find("JOINTS_" + std::to_string(s));
                    const auto wt = prim.attributes.find("WEIGHTS_" + std::to_string(s));
                    if (jt == prim.attributes.end() || wt == prim.attributes.end()) continue;
                    const auto js = doc.read(jt->second, 4), ws = doc.read(wt->second, 4);
                    if (js.size() != count * 4 || ws.size() != count * 4)
                        doc.fail("JOINTS/WEIGHTS count differs from POSITION");
                    for (std::size_t v = 0; v < count; ++v)
                        for (int c = 0; c < 4; ++c) {
                            const double w = ws[v * 4 + std::size_t(c)];
                            if (w == 0) continue;
                            const double jd = js[v * 4 + std::size_t(c)];
                            if (!(jd >= 0 && jd < double(nj)) || !std::isfinite(w) || w < 0)
                                doc.fail("invalid joint index or weight");
                            const int j = int(jd);
                            infl[std::size_t(base) + v].push_back({new_index[std::size_t(j)], w});
                        }
                }
            }
            int mat = -1;
            if (prim.material >= 0 && std::size_t(prim.material) < model.materials.size()) {
                auto it = material_of.find(prim.material);
                if (it == material_of.end()) {
                    rig.mesh.materials.push_back(doc.material(prim.material));
                    it = material_of.emplace(prim.material, int(rig.mesh.materials.size()) - 1).first;
                }
                mat = it->second;
            }
            const std::vector<std::size_t> idx = doc.corners(prim, count);
            if (idx.size() % 3 != 0) doc.fail("triangle index count is not a multiple of 3");
            for (std::size_t x : idx) F.push_back(base + int(x));
            FM.insert(FM.end(), idx.size() / 3, mat);
            face_ground.insert(face_ground.end(), idx.size() / 3, char(is_ground));
        }
    const Eigen::Index nv = Eigen::Index(V.size() / 3);
    if (nv == 0 || F.empty()) doc.fail("skinned mesh has no triangles");
    if (!std::all_of(V.begin(), V.end(), [](double x) { return std::isfinite(x); }))
        doc.fail("non-finite vertex position");
    rig.mesh.source = path;
    rig.mesh.V.resize(nv, 3);
    for (Eigen::Index i = 0; i < nv; ++i)
        rig.mesh.V.row(i) =
            (Rt * Vec3(V[std::size_t(i) * 3], V[std::size_t(i) * 3 + 1], V[std::size_t(i) * 3 + 2])).transpose();
    if (any_normals && N.size() == V.size()) {
        rig.mesh.N.resize(nv, 3);
        for (Eigen::Index i = 0; i < nv; ++i)
            rig.mesh.N.row(i) =
                (Rt * Vec3(N[std::size_t(i) * 3], N[std::size_t(i) * 3 + 1], N[std::size_t(i) * 3 + 2])).transpose();
    }
    if (any_uv && UV.size() == std::size_t(nv) * 2) {
        rig.mesh.UV.resize(nv, 2);
        for (Eigen::Index i = 0; i < nv; ++i) rig.mesh.UV.row(i) << UV[std::size_t(i) * 2], UV[std::size_t(i) * 2 + 1];
    }
    rig.mesh.F.resize(Eigen::Index(F.size() / 3), 3);
    for (Eigen::Index f = 0; f < rig.mesh.F.rows(); ++f)
        for (int c = 0; c < 3; ++c) rig.mesh.F(f, c) = F[std::size_t(f) * 3 + std::size_t(c)];
    if (!rig.mesh.materials.empty()) {
        rig.mesh.face_material.resize(Eigen::Index(FM.size()));
        for (std::size_t f = 0; f < FM.size(); ++f) rig.mesh.face_material[Eigen::Index(f)] = FM[f];
    }
    if (std::find(face_ground.begin(), face_ground.end(), char(1)) != face_ground.end()) {
        rig.ground.assign(std::size_t(nv), 0);
        for (std::size_t f = 0; f < face_ground.size(); ++f)
            if (face_ground[f])
                for (int c = 0; c < 3; ++c) rig.ground[std::size_t(F[f * 3 + std::size_t(c)])] = 1;
    }

    // --- weights: merge duplicates, renormalize -----------------------------------
    std::vector<Eigen::Triplet<double>> trips;
    for (Eigen::Index v = 0; v < nv; ++v) {
        auto& row = infl[std::size_t(v)];
        if (row.empty()) doc.fail("vertex " + std::to_string(v) + " has no skin weights");
        double sum = 0;
        for (const auto& [j, w] : row) sum += w;
        for (const auto& [j, w] : row) trips.emplace_back(int(v), j, w / sum);
    }
    rig.weights.resize(nv, nj);
    rig.weights.setFromTriplets(trips.begin(), trips.end());
    rig.weights.makeCompressed();

    // Frame centre and scale from the canonical bounding box (normalize.h's definition).
    {
        const Points C = rig.mesh.V * frame.rotation.transpose();
        const Vec3 lo = C.colwise().minCoeff(), hi = C.colwise().maxCoeff();
        frame.center = (lo + hi) / 2;
        const double side = (hi - lo).maxCoeff();
        frame.scale = side > 0 ? 1.0 / side : 1.0;
    }
    rig.frame = frame;

    // --- animations on the skin joints (sampled at the first channel's times) --------
    std::vector<Vec3> rest_t(static_cast<std::size_t>(nj));
    std::vector<Eigen::Quaterniond> rest_r(static_cast<std::size_t>(nj));
    for (int j = 0; j < nj; ++j) {
        const Eigen::Matrix4d L = doc.local_matrix(skin.joints[std::size_t(j)]);
        rest_t[std::size_t(new_index[std::size_t(j)])] = L.block<3, 1>(0, 3);
        rest_r[std::size_t(new_index[std::size_t(j)])] =
            Eigen::Quaterniond(Eigen::Matrix3d(L.block<3, 3>(0, 0))).normalized();
    }
    for (const auto& anim : model.animations) {
        AnimationClip clip;
        clip.name = anim.name;
        std::vector<double> times;
        for (const auto& ch : anim.channels) {
            if (ch.sampler < 0 || std::size_t(ch.sampler) >= anim.samplers.size())
                doc.fail("animation channel without sampler");
            if (ch.target_node < 0 || std::size_t(ch.target_node) >= nn ||
                skin_index_of[std::size_t(ch.target_node)] < 0)
                continue;
            times = doc.read(anim.samplers[std::size_t(ch.sampler)].input, 1);
            break;
        }
        if (times.empty()) continue;
        for (std::size_t f = 1; f < times.size(); ++f)
            if (!(times[f] > times[f - 1])) doc.fail("animation '" + anim.name + "' times are not increasing");
        const std::size_t nf = times.size();
        clip.times = times;
        clip.rotations.assign(nf, rest_r);
        clip.translations.assign(nf, rest_t);
        for (const auto& ch : anim.channels) {
            if (ch.target_node < 0 || std::size_t(ch.target_node) >= nn) continue;
            const int sj = skin_index_of[std::size_t(ch.target_node)];
            if (sj < 0) continue;
            const int j = new_index[std::size_t(sj)];
            const auto& smp = anim.samplers[std::size_t(ch.sampler)];
            const bool rot = ch.target_path == "rotation";
            if (!rot && ch.target_path != "translation") continue;
            const auto in = doc.read(smp.input, 1);
            const auto out = doc.read(smp.output, rot ? 4 : 3);
            const std::size_t per = smp.interpolation == "CUBICSPLINE" ? 3 : 1;
            if (in.empty() || out.size() != in.size() * per * (rot ? 4 : 3)) doc.fail("animation sampler sizes differ");
            auto value = [&](std::size_t i) -> std::vector<double> {
                const std::size_t nc = rot ? 4 : 3, k = i * per + (per == 3 ? 1 : 0);
                return std::vector<double>(out.begin() + std::ptrdiff_t(k * nc),
                                           out.begin() + std::ptrdiff_t((k + 1) * nc));
            };
            for (std::size_t f = 0; f < nf; ++f) {
                // Linear resampling (step sampling for STEP); enough for reuse and previews.
                const double t = times[f];
                std::size_t hi = std::size_t(std::lower_bound(in.begin(), in.end(), t) - in.begin());
                std::size_t lo = hi == 0 ? 0 : hi - 1;
                if (hi >= in.size()) hi = lo = in.size() - 1;
                double a = 0;
                if (hi != lo && in[hi] > in[lo]) a = (t - in[lo]) / (in[hi] - in[lo]);
                if (hi < in.size() && in[hi] == t) {
                    lo = hi;
                    a = 0;
                }
                if (smp.interpolation == "STEP") a = 0;
                const auto x = value(lo), y = value(hi);
                if (rot) {
                    Eigen::Quaterniond q0(x[3], x[0], x[1], x[2]), q1(y[3], y[0], y[1], y[2]);
                    clip.rotations[f][std::size_t(j)] = q0.normalized().slerp(a, q1.normalized()).normalized();
                } else {
                    clip.translations[f][std::size_t(j)] =
                        Vec3(x[0], x[1], x[2]) * (1 - a) + Vec3(y[0], y[1], y[2]) * a;
                }
            }
        }
        rig.clips.push_back(std::move(clip));
    }
    return rig;
}

} // namespace autorig
