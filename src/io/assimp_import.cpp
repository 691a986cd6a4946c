#include "autorig/io/assimp_import.h"

#include "autorig/core/errors.h"
#include "autorig/core/file_util.h"
#include "texture_image.h"

#include <assimp/DefaultIOSystem.h>
#include <assimp/IOStream.hpp>
#include <assimp/IOSystem.hpp>
#include <assimp/Importer.hpp>
#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>

#if defined(__unix__) || defined(__APPLE__)
#include <cerrno>
#include <chrono>
#include <csignal>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>
#define AUTORIG_CAN_FORK 1
#endif
#if defined(__linux__) && defined(__GLIBC__)
#include <malloc.h>
#include <sys/mman.h>
#endif

namespace fs = std::filesystem;

namespace autorig {

const std::vector<std::string>& assimp_extensions() {
    static const std::vector<std::string> ext{"fbx", "dae", "zae", "x", "b3d", "iqm", "md5mesh", "mdl", "3ds"};
    return ext;
}

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& why) { throw InputError(path + ": " + why); }

// The same limit as for the other mesh formats (mesh_io.cpp).
constexpr std::uintmax_t kMaxFileBytes = (std::uintmax_t(1) << 31) - 1;
// An embedded raw texture larger than this is left out rather than converted (memory).
constexpr long long kMaxTexels = 8192LL * 8192LL;

std::string lower_extension(const std::string& path) {
    std::string e = fs::path(path).extension().string();
    if (!e.empty() && e[0] == '.') e.erase(0, 1);
    for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return e;
}

// Assimp opens side files itself (COLLADA images, MD5 animations, X/3DS textures): keep them
// inside the input's folder unless the user allows otherwise, as for glTF (docs/security.md).
class ConfinedIO : public Assimp::DefaultIOSystem {
public:
    ConfinedIO(fs::path base, bool anywhere) : base_(std::move(base)), anywhere_(anywhere) {}
    bool Exists(const char* file) const override { return allowed(file) && Assimp::DefaultIOSystem::Exists(file); }
    Assimp::IOStream* Open(const char* file, const char* mode) override {
        if (!mode || std::strchr(mode, 'w') || std::strchr(mode, 'a') || !allowed(file)) return nullptr;
        return Assimp::DefaultIOSystem::Open(file, mode);
    }

private:
    bool allowed(const char* file) const {
        if (!file) return false;
        const fs::path p(file);
        // A side file that is a device or FIFO would read forever or block in open().
        std::error_code ec;
        if (fs::exists(fs::symlink_status(p, ec)) && !fs::is_regular_file(fs::status(p, ec))) return false;
        if (anywhere_) return true;
        return io_detail::inside_folder(base_, p.is_relative() ? fs::current_path() / p : p);
    }
    fs::path base_;
    bool anywhere_;
};

const char* format_name(const std::string& ext, const std::string& head) {
    if (ext == "fbx") return head.rfind("Kaydara FBX Binary", 0) == 0 ? "FBX (binary)" : "FBX (ASCII)";
    if (ext == "dae") return "COLLADA";
    if (ext == "zae") return "COLLADA (zipped)";
    if (ext == "x") return "DirectX X";
    if (ext == "b3d") return "Blitz3D B3D";
    if (ext == "iqm") return "Inter-Quake Model";
    if (ext == "md5mesh") return "Doom 3 MD5 mesh";
    if (ext == "mdl") return "Quake/Half-Life MDL";
    if (ext == "3ds") return "3D Studio 3DS";
    return "unknown";
}

bool meta_number(const aiScene* scene, const char* key, double* out) {
    const aiMetadata* md = scene->mMetaData;
    if (!md) return false;
    for (unsigned i = 0; i < md->mNumProperties; ++i) {
        if (std::strcmp(md->mKeys[i].C_Str(), key) != 0 || !md->mValues[i].mData) continue;
        const aiMetadataEntry& e = md->mValues[i];
        switch (e.mType) {
        case AI_INT32:
            *out = *static_cast<const int32_t*>(e.mData);
            return true;
        case AI_UINT64:
            *out = static_cast<double>(*static_cast<const uint64_t*>(e.mData));
            return true;
        case AI_FLOAT:
            *out = *static_cast<const float*>(e.mData);
            return true;
        case AI_DOUBLE:
            *out = *static_cast<const double*>(e.mData);
            return true;
        default:
            return false;
        }
    }
    return false;
}

// COLLADA states its unit and up axis in <asset>; Assimp applies both to the root node but
// does not report them, so they are read from the text for `info`.
void collada_asset(const std::string& head, double* metres, std::string* up) {
    const std::size_t u = head.find("<unit");
    if (u != std::string::npos) {
        const std::size_t end = head.find('>', u);
        const std::size_t m = head.find("meter=", u);
        if (m != std::string::npos && m < end) {
            const double v = std::strtod(head.c_str() + m + 7, nullptr);
            if (std::isfinite(v) && v > 0.0) *metres = v;
        }
    }
    const std::size_t a = head.find("<up_axis>");
    if (a != std::string::npos) {
        const char c = head.size() > a + 9 ? head[a + 9] : 'Y';
        *up = c == 'Z' ? "+Z" : c == 'X' ? "+X" : "+Y";
    }
}

Eigen::Matrix4d to_eigen(const aiMatrix4x4& m) {
    Eigen::Matrix4d r;
    r << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3, m.d4;
    return r;
}

Eigen::Matrix4d world_of(const aiNode* node) {
    Eigen::Matrix4d w = Eigen::Matrix4d::Identity();
    for (const aiNode* n = node; n; n = n->mParent) w = to_eigen(n->mTransformation) * w;
    return w;
}

// A rotation taking the file's up axis to +Y (the least turn: about x for ±Z, about z for ±X).
Eigen::Matrix3d up_to_y(int axis, int sign) {
    Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
    if (axis == 2 && sign > 0) r << 1, 0, 0, 0, 0, 1, 0, -1, 0;
    if (axis == 2 && sign < 0) r << 1, 0, 0, 0, 0, -1, 0, 1, 0;
    if (axis == 0 && sign > 0) r << 0, 1, 0, -1, 0, 0, 0, 0, 1;
    if (axis == 0 && sign < 0) r << 0, -1, 0, 1, 0, 0, 0, 0, 1;
    if (axis == 1 && sign < 0) r << 1, 0, 0, 0, -1, 0, 0, 0, -1;
    return r;
}

struct Importer {
    std::string path;
    LoadOptions options;
    fs::path base;
    const aiScene* scene = nullptr;
    Mesh mesh;

    void note(const std::string& s) { mesh.info.notes.push_back(s); }

    // A material's base-colour texture: embedded in the file, or a file beside it.
    void texture(const aiMaterial* m, Material* mat) {
        aiString tex;
        if (m->GetTexture(aiTextureType_BASE_COLOR, 0, &tex) != AI_SUCCESS &&
            m->GetTexture(aiTextureType_DIFFUSE, 0, &tex) != AI_SUCCESS)
            return;
        const std::string name = tex.C_Str();
        if (name.empty()) return;
        std::string why;
        if (const aiTexture* t = scene->GetEmbeddedTexture(tex.C_Str())) {
            if (t->mHeight == 0) {
                why = io_detail::take_image(reinterpret_cast<const unsigned char*>(t->pcData), t->mWidth, mat);
            } else if (static_cast<long long>(t->mWidth) * t->mHeight <= kMaxTexels) {
                std::vector<unsigned char> rgba(static_cast<std::size_t>(t->mWidth) * t->mHeight * 4);
                for (std::size_t i = 0; i < static_cast<std::size_t>(t->mWidth) * t->mHeight; ++i) {
                    rgba[4 * i + 0] = t->pcData[i].r;
                    rgba[4 * i + 1] = t->pcData[i].g;
                    rgba[4 * i + 2] = t->pcData[i].b;
                    rgba[4 * i + 3] = t->pcData[i].a;
                }
                if (!io_detail::take_rgba(rgba.data(), static_cast<int>(t->mWidth), static_cast<int>(t->mHeight), mat))
                    why = "an image that could not be re-encoded";
            } else {
                why = "too large";
            }
        } else {
            why = io_detail::take_image_file(name, base, options.allow_external_uris, mat);
        }
        if (!why.empty()) {
            mat->base_color_image.clear();
            mat->base_color_mime.clear();
            note("texture '" + name + "' of material '" + mat->name + "' left out: " + why +
                 "; its base colour is kept");
        }
    }

    Material material(const aiMaterial* m) {
        Material mat;
        mat.name = m->GetName().C_Str();
        aiColor4D c(1, 1, 1, 1);
        if (m->Get(AI_MATKEY_BASE_COLOR, c) == AI_SUCCESS || m->Get(AI_MATKEY_COLOR_DIFFUSE, c) == AI_SUCCESS)
            mat.base_color = Eigen::Vector4d(c.r, c.g, c.b, 1.0);
        float f = 1.0f;
        // Some exporters write a transparency where an opacity is meant (0 = opaque); a fully
        // transparent character is not what anyone exported, so such a value is read as opaque.
        if (m->Get(AI_MATKEY_OPACITY, f) == AI_SUCCESS && f >= 0.05f && f <= 1.0f) mat.base_color[3] = f;
        if (m->Get(AI_MATKEY_METALLIC_FACTOR, f) == AI_SUCCESS && f >= 0.0f && f <= 1.0f) mat.metallic = f;
        if (m->Get(AI_MATKEY_ROUGHNESS_FACTOR, f) == AI_SUCCESS && f >= 0.0f && f <= 1.0f) mat.roughness = f;
        int two = 0;
        if (m->Get(AI_MATKEY_TWOSIDED, two) == AI_SUCCESS) mat.double_sided = two != 0;
        for (int k = 0; k < 4; ++k)
            if (!std::isfinite(mat.base_color[k])) mat.base_color[k] = 1.0;
        mat.base_color = mat.base_color.cwiseMax(0.0).cwiseMin(1.0);
        return mat;
    }

    // Where a mesh's vertices are: its node's world transform. FBX stores a skinned mesh at
    // its bind pose in its node's frame, so that is where it stays; in the other formats a
    // skinned mesh is where its bones put it when they all agree on one matrix (COLLADA's
    // bind-shape matrix lives there), else at its node.
    Eigen::Matrix4d placement(const aiMesh* m, const aiNode* node, bool fbx, bool* posed) {
        const Eigen::Matrix4d at_node = world_of(node);
        *posed = false;
        if (m->mNumBones == 0) return at_node;
        const bool skinned_at_bind = !fbx;
        Eigen::Matrix4d first;
        bool have = false;
        for (unsigned b = 0; b < m->mNumBones; ++b) {
            const aiBone* bone = m->mBones[b];
            if (!bone || bone->mNumWeights == 0) continue;
            const aiNode* bn = scene->mRootNode->FindNode(bone->mName);
            if (!bn) continue;
            const Eigen::Matrix4d c = world_of(bn) * to_eigen(bone->mOffsetMatrix);
            if (!c.allFinite()) continue;
            if (!have) {
                first = c;
                have = true;
            } else if ((c - first).cwiseAbs().maxCoeff() > 1e-4 * (1.0 + first.cwiseAbs().maxCoeff())) {
                *posed = true;
                return at_node;
            }
        }
        if (have && fbx && (first - at_node).cwiseAbs().maxCoeff() > 1e-4 * (1.0 + at_node.cwiseAbs().maxCoeff()))
            *posed = true;
        return have && skinned_at_bind ? first : at_node;
    }

    // The file's skeleton: its bones in node-tree order, each under its nearest bone ancestor;
    // several root bones hang from one root joint at the node above them all.
    void skeleton_from_bones(const std::map<std::string, std::pair<Eigen::Matrix4d, bool>>& frames,
                             const Eigen::Matrix4d& to_output) {
        if (frames.empty()) return;
        Skeleton& sk = mesh.info.skeleton;
        sk.name = "input";
        sk.space = SkeletonSpace::Mesh;
        std::vector<const aiNode*> root_nodes;
        std::vector<std::pair<const aiNode*, int>> stack{{scene->mRootNode, -1}};
        std::set<const aiNode*> seen;
        while (!stack.empty()) {
            auto [n, parent] = stack.back();
            stack.pop_back();
            if (!n || !seen.insert(n).second) continue;
            const auto f = frames.find(n->mName.C_Str());
            if (f != frames.end() && sk.find(f->first) < 0) {
                Joint j;
                j.name = f->first;
                j.parent = parent;
                j.position = f->second.first.topRightCorner<3, 1>();
                j.tip = !f->second.second;
                if (parent < 0) root_nodes.push_back(n);
                parent = static_cast<int>(sk.joints.size());
                sk.joints.push_back(j);
            }
            for (unsigned c = n->mNumChildren; c-- > 0;) stack.push_back({n->mChildren[c], parent});
        }
        if (root_nodes.size() <= 1) return;
        // The nearest node above every root bone.
        auto above = [](const aiNode* anc, const aiNode* n) {
            for (const aiNode* p = n; p; p = p->mParent)
                if (p == anc) return true;
            return false;
        };
        const aiNode* top = root_nodes[0]->mParent;
        while (top &&
               !std::all_of(root_nodes.begin(), root_nodes.end(), [&](const aiNode* r) { return above(top, r); }))
            top = top->mParent;
        Joint root;
        root.name = top && top->mName.length ? top->mName.C_Str() : "root";
        while (sk.find(root.name) >= 0) root.name += "_root";
        root.position = (to_output * (top ? world_of(top) : Eigen::Matrix4d::Identity())).topRightCorner<3, 1>();
        root.tip = true;
        for (Joint& j : sk.joints) j.parent = j.parent < 0 ? 0 : j.parent + 1;
        sk.joints.insert(sk.joints.begin(), root);
        sk.joints[0].parent = -1;
    }

    void read() {
        std::error_code ec;
        const auto size = fs::file_size(path, ec);
        if (ec) fail(path, "cannot read the file");
        if (size == 0) fail(path, "empty file");
        if (size > kMaxFileBytes) fail(path, "larger than 2 GB (limit)");
        const std::string ext = lower_extension(path);
        std::string head;
        {
            std::FILE* f = std::fopen(path.c_str(), "rb");
            if (!f) fail(path, "cannot open the file");
            head.resize(65536);
            head.resize(std::fread(&head[0], 1, head.size(), f));
            std::fclose(f);
        }
        mesh.source = path;
        mesh.info.format = format_name(ext, head);

        Assimp::Importer imp;
        imp.SetIOHandler(new ConfinedIO(base, options.allow_external_uris)); // owned by imp
        const unsigned flags = aiProcess_Triangulate | aiProcess_SortByPType | aiProcess_ValidateDataStructure;
        scene = imp.ReadFile(path, flags);
        if (!scene) {
            std::string why = imp.GetErrorString();
            while (!why.empty() && std::isspace(static_cast<unsigned char>(why.back()))) why.pop_back();
            fail(path, "unreadable " + mesh.info.format + " file" + (why.empty() ? "" : ": " + why));
        }
        if (!scene->mRootNode) fail(path, "the file has no scene");

        // Units and up axis as the file states them.
        Eigen::Matrix4d to_output = Eigen::Matrix4d::Identity();
        if (ext == "fbx") {
            double unit = 0.0, up_axis = 1.0, up_sign = 1.0;
            if (meta_number(scene, "UnitScaleFactor", &unit) && std::isfinite(unit) && unit > 0.0) {
                // FBX counts its unit in centimetres.
                mesh.info.to_metres = unit / 100.0;
                to_output.topLeftCorner<3, 3>() *= mesh.info.to_metres;
            }
            if (meta_number(scene, "UpAxis", &up_axis) && meta_number(scene, "UpAxisSign", &up_sign) &&
                (up_axis == 0.0 || up_axis == 1.0 || up_axis == 2.0)) {
                const int a = static_cast<int>(up_axis), s = up_sign < 0 ? -1 : 1;
                mesh.info.up = std::string(s > 0 ? "+" : "-") + "XYZ"[a];
                to_output.topLeftCorner<3, 3>() = up_to_y(a, s) * to_output.topLeftCorner<3, 3>();
            }
        } else if (ext == "dae") {
            double metres = 1.0;
            std::string up = "+Y";
            collada_asset(head, &metres, &up);
            mesh.info.to_metres = metres;
            mesh.info.up = up;
        } else if (ext == "zae") {
            mesh.info.notes.push_back("the archive's unit and up axis are applied as its COLLADA file states them");
        }
        if (mesh.info.up.size() && mesh.info.up != "+Y")
            note("turned from the file's " + mesh.info.up + " up to +Y up");
        if (mesh.info.to_metres > 0.0 && mesh.info.to_metres != 1.0) {
            char b[96];
            std::snprintf(b, sizeof b, "scaled to metres (the file's unit is %g m)", mesh.info.to_metres);
            note(b);
        }

        // Every triangle mesh of the node tree, in tree order.
        std::vector<std::pair<const aiNode*, unsigned>> uses;
        std::vector<const aiNode*> stack{scene->mRootNode};
        std::set<const aiNode*> seen;
        while (!stack.empty()) {
            const aiNode* n = stack.back();
            stack.pop_back();
            if (!n || !seen.insert(n).second) continue;
            for (unsigned k = 0; k < n->mNumMeshes; ++k)
                if (n->mMeshes[k] < scene->mNumMeshes) uses.push_back({n, n->mMeshes[k]});
            for (unsigned c = n->mNumChildren; c-- > 0;) stack.push_back(n->mChildren[c]);
        }

        std::size_t nv = 0, nf = 0, lines = 0, morphs = 0, posed = 0;
        bool any_uv = false, all_normals = true;
        std::set<std::string> bones;
        for (const auto& [node, mi] : uses) {
            const aiMesh* m = scene->mMeshes[mi];
            if (!(m->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) {
                ++lines;
                continue;
            }
            nv += m->mNumVertices;
            nf += m->mNumFaces;
            any_uv = any_uv || m->HasTextureCoords(0);
            all_normals = all_normals && m->HasNormals();
            morphs += m->mNumAnimMeshes;
            for (unsigned b = 0; b < m->mNumBones; ++b)
                if (m->mBones[b]) bones.insert(m->mBones[b]->mName.C_Str());
        }
        if (nf > options.max_triangles && options.max_triangles > 0)
            fail(path, "more than " + std::to_string(options.max_triangles) + " triangles (limit)");
        if (nf == 0) fail(path, "the file holds no triangle mesh");

        mesh.V.resize(static_cast<Eigen::Index>(nv), 3);
        mesh.F.resize(static_cast<Eigen::Index>(nf), 3);
        if (all_normals) mesh.N.resize(static_cast<Eigen::Index>(nv), 3);
        if (any_uv) mesh.UV = TexCoords::Zero(static_cast<Eigen::Index>(nv), 2);
        mesh.face_material.resize(static_cast<Eigen::Index>(nf));
        std::map<unsigned, int> material_index; // Assimp material -> ours, in order of first use
        std::map<std::string, std::pair<Eigen::Matrix4d, bool>> bone_frame; // bind frame as read, weighted
        Eigen::Index v0 = 0, f0 = 0;
        std::size_t bad_faces = 0;
        for (const auto& [node, mi] : uses) {
            const aiMesh* m = scene->mMeshes[mi];
            if (!(m->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
            bool at_bind = false;
            const Eigen::Matrix4d T = to_output * placement(m, node, ext == "fbx", &at_bind);
            posed += at_bind ? 1 : 0;
            const Eigen::Matrix3d A = T.topLeftCorner<3, 3>();
            const Eigen::Vector3d t = T.topRightCorner<3, 1>();
            const Eigen::Matrix3d normal_matrix = A.inverse().transpose();
            // A bone's frame at the bind pose, where the mesh is read: the inverse of its
            // offset (mesh space -> bone space), placed as the mesh is.
            for (unsigned b = 0; b < m->mNumBones; ++b) {
                const aiBone* bone = m->mBones[b];
                if (!bone) continue;
                const Eigen::Matrix4d off = to_eigen(bone->mOffsetMatrix);
                if (!off.allFinite() || std::abs(off.determinant()) < 1e-300) continue;
                const bool weighted = std::any_of(bone->mWeights, bone->mWeights + bone->mNumWeights,
                                                  [](const aiVertexWeight& w) { return w.mWeight > 0.0f; });
                auto [it, fresh] = bone_frame.emplace(bone->mName.C_Str(),
                                                      std::make_pair(Eigen::Matrix4d(T * off.inverse()), weighted));
                if (!fresh) it->second.second = it->second.second || weighted;
            }
            const bool mirrored = A.determinant() < 0.0;
            for (unsigned i = 0; i < m->mNumVertices; ++i) {
                const aiVector3D& p = m->mVertices[i];
                mesh.V.row(v0 + i) = (A * Eigen::Vector3d(p.x, p.y, p.z) + t).transpose();
                if (all_normals) {
                    const aiVector3D& n = m->mNormals[i];
                    Eigen::Vector3d nn = normal_matrix * Eigen::Vector3d(n.x, n.y, n.z);
                    const double len = nn.norm();
                    mesh.N.row(v0 + i) = (len > 0.0 ? Eigen::Vector3d(nn / len) : nn).transpose();
                }
                if (any_uv && m->HasTextureCoords(0)) {
                    // Assimp puts the texture origin bottom-left; Mesh::UV uses glTF's top-left.
                    const aiVector3D& uv = m->mTextureCoords[0][i];
                    mesh.UV.row(v0 + i) = Eigen::RowVector2d(uv.x, 1.0 - uv.y);
                }
            }
            auto found = material_index.find(m->mMaterialIndex);
            if (found == material_index.end() && m->mMaterialIndex < scene->mNumMaterials) {
                found = material_index.emplace(m->mMaterialIndex, static_cast<int>(mesh.materials.size())).first;
                Material mat = material(scene->mMaterials[m->mMaterialIndex]);
                texture(scene->mMaterials[m->mMaterialIndex], &mat);
                mesh.materials.push_back(std::move(mat));
            }
            const int mat = found == material_index.end() ? -1 : found->second;
            for (unsigned f = 0; f < m->mNumFaces; ++f) {
                const aiFace& face = m->mFaces[f];
                int idx[3] = {0, 0, 0};
                if (face.mNumIndices == 3) {
                    for (int k = 0; k < 3; ++k) idx[k] = static_cast<int>(face.mIndices[k]);
                    if (std::any_of(idx, idx + 3,
                                    [&](int x) { return x < 0 || x >= static_cast<int>(m->mNumVertices); })) {
                        ++bad_faces;
                        idx[0] = idx[1] = idx[2] = 0;
                    }
                } else {
                    ++bad_faces;
                }
                if (mirrored) std::swap(idx[1], idx[2]);
                for (int k = 0; k < 3; ++k) mesh.F(f0 + f, k) = static_cast<int>(v0) + idx[k];
                mesh.face_material[f0 + f] = mat;
            }
            v0 += m->mNumVertices;
            f0 += m->mNumFaces;
        }
        if (bad_faces > 0) fail(path, std::to_string(bad_faces) + " face(s) with vertex indices out of range");
        if (std::any_of(mesh.face_material.data(), mesh.face_material.data() + mesh.face_material.size(),
                        [](int x) { return x < 0; }) ||
            mesh.materials.empty()) {
            mesh.face_material.resize(0);
            mesh.materials.clear();
        }

        skeleton_from_bones(bone_frame, to_output);
        if (!bones.empty())
            note("its own skeleton (" + std::to_string(bones.size()) +
                 " bones) and skin weights are replaced by autorig's rig (--joints input keeps the skeleton)");
        if (posed > 0)
            note("its skeleton is posed away from the bind pose in the file; the mesh is read at its bind pose");
        if (scene->mNumAnimations > 0)
            note("its " + std::to_string(scene->mNumAnimations) +
                 " animation(s) are left out (give motion to the rig with --motion)");
        if (morphs > 0) note(std::to_string(morphs) + " blend shape(s) left out");
        if (lines > 0) note(std::to_string(lines) + " line or point primitive(s) left out");
        if (scene->mNumCameras + scene->mNumLights > 0)
            note(std::to_string(scene->mNumCameras) + " camera(s) and " + std::to_string(scene->mNumLights) +
                 " light(s) left out");
        if (mesh.info.to_metres == 0.0 && (ext != "fbx" && ext != "dae" && ext != "zae"))
            note("the format states no unit: coordinates kept as they are");
    }
};

Mesh import_in_process(const std::string& path, const LoadOptions& options) {
    Importer imp;
    imp.path = path;
    imp.options = options;
    imp.base = fs::absolute(fs::path(path)).parent_path();
    imp.read();
    return std::move(imp.mesh);
}

#ifdef AUTORIG_CAN_FORK
// ---------------------------------------------------------------------------------------------
// The child hands the mesh back through a pipe as plain little records (same machine, same build).
struct Writer {
    std::string out;
    template <class T>
    void pod(const T& v) {
        out.append(reinterpret_cast<const char*>(&v), sizeof v);
    }
    void bytes(const void* p, std::size_t n) {
        pod(static_cast<std::uint64_t>(n));
        if (n > 0) out.append(static_cast<const char*>(p), n);
    }
    void str(const std::string& s) { bytes(s.data(), s.size()); }
    template <class M>
    void matrix(const M& m) {
        pod(static_cast<std::int64_t>(m.rows()));
        pod(static_cast<std::int64_t>(m.cols()));
        if (m.size() > 0) out.append(reinterpret_cast<const char*>(m.data()), sizeof(typename M::Scalar) * m.size());
    }
};

struct Reader {
    const std::string& in;
    std::size_t at = 0;
    void need(std::size_t n) {
        if (in.size() - at < n) throw std::runtime_error("short record");
    }
    template <class T>
    T pod() {
        need(sizeof(T));
        T v;
        std::memcpy(&v, in.data() + at, sizeof v);
        at += sizeof v;
        return v;
    }
    std::string str() {
        const auto n = pod<std::uint64_t>();
        need(n);
        std::string s = in.substr(at, n);
        at += n;
        return s;
    }
    template <class M>
    void matrix(M& m) {
        const auto r = pod<std::int64_t>(), c = pod<std::int64_t>();
        if (r < 0 || c < 0) throw std::runtime_error("bad size");
        need(sizeof(typename M::Scalar) * static_cast<std::size_t>(r * c));
        m.resize(r, c);
        if (r * c > 0) // an empty matrix's data() may be null
            std::memcpy(m.data(), in.data() + at, sizeof(typename M::Scalar) * static_cast<std::size_t>(r * c));
        at += sizeof(typename M::Scalar) * static_cast<std::size_t>(r * c);
    }
};

std::string serialize(const Mesh& m) {
    Writer w;
    w.matrix(m.V);
    w.matrix(m.F);
    w.matrix(m.N);
    w.matrix(m.UV);
    w.matrix(m.face_material);
    w.pod(static_cast<std::uint64_t>(m.materials.size()));
    for (const Material& mat : m.materials) {
        w.str(mat.name);
        for (int k = 0; k < 4; ++k) w.pod(mat.base_color[k]);
        w.pod(mat.metallic);
        w.pod(mat.roughness);
        w.pod(static_cast<std::uint8_t>(mat.double_sided));
        w.bytes(mat.base_color_image.data(), mat.base_color_image.size());
        w.str(mat.base_color_mime);
    }
    w.str(m.info.format);
    w.pod(m.info.to_metres);
    w.str(m.info.up);
    w.pod(static_cast<std::uint64_t>(m.info.notes.size()));
    for (const std::string& s : m.info.notes) w.str(s);
    w.pod(static_cast<std::uint64_t>(m.info.skeleton.joints.size()));
    for (const Joint& j : m.info.skeleton.joints) {
        w.str(j.name);
        w.pod(static_cast<std::int32_t>(j.parent));
        for (int k = 0; k < 3; ++k) w.pod(j.position[k]);
        w.pod(static_cast<std::uint8_t>(j.tip));
    }
    return w.out;
}

Mesh deserialize(const std::string& bytes, const std::string& path) {
    Reader r{bytes};
    Mesh m;
    m.source = path;
    r.matrix(m.V);
    r.matrix(m.F);
    r.matrix(m.N);
    r.matrix(m.UV);
    r.matrix(m.face_material);
    const auto nm = r.pod<std::uint64_t>();
    for (std::uint64_t i = 0; i < nm; ++i) {
        Material mat;
        mat.name = r.str();
        for (int k = 0; k < 4; ++k) mat.base_color[k] = r.pod<double>();
        mat.metallic = r.pod<double>();
        mat.roughness = r.pod<double>();
        mat.double_sided = r.pod<std::uint8_t>() != 0;
        const std::string img = r.str();
        mat.base_color_image.assign(img.begin(), img.end());
        mat.base_color_mime = r.str();
        m.materials.push_back(std::move(mat));
    }
    m.info.format = r.str();
    m.info.to_metres = r.pod<double>();
    m.info.up = r.str();
    const auto nn = r.pod<std::uint64_t>();
    for (std::uint64_t i = 0; i < nn; ++i) m.info.notes.push_back(r.str());
    const auto nj = r.pod<std::uint64_t>();
    for (std::uint64_t i = 0; i < nj; ++i) {
        Joint j;
        j.name = r.str();
        j.parent = r.pod<std::int32_t>();
        for (int k = 0; k < 3; ++k) j.position[k] = r.pod<double>();
        j.tip = r.pod<std::uint8_t>() != 0;
        m.info.skeleton.joints.push_back(j);
    }
    if (nj > 0) {
        m.info.skeleton.name = "input";
        m.info.skeleton.space = SkeletonSpace::Mesh;
    }
    return m;
}

void write_all(int fd, const std::string& s) {
    std::size_t at = 0;
    while (at < s.size()) {
        const ssize_t n = ::write(fd, s.data() + at, s.size() - at);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return;
        at += static_cast<std::size_t>(n);
    }
}

const char* signal_name(int sig) {
    switch (sig) {
    case SIGSEGV:
        return "SIGSEGV";
    case SIGABRT:
        return "SIGABRT";
    case SIGBUS:
        return "SIGBUS";
    case SIGFPE:
        return "SIGFPE";
    case SIGILL:
        return "SIGILL";
    case SIGKILL:
        return "SIGKILL";
    default:
        return "a signal";
    }
}

// The importers allocate tens of megabytes in small blocks, and in a new process every 4 KiB
// page faults on its first touch, which costs as much as the parsing itself where the kernel
// gives huge pages only on request: the child's heap asks for 2 MiB pages.
void ask_for_huge_pages() {
#if defined(__linux__) && defined(__GLIBC__) && defined(MADV_HUGEPAGE) && !defined(__SANITIZE_ADDRESS__)
    constexpr std::size_t kHuge = std::size_t(2) << 20, kReserve = std::size_t(64) << 20;
    mallopt(M_MMAP_THRESHOLD, 256 << 20); // keep big blocks on the heap the advice covers
    mallopt(M_TRIM_THRESHOLD, 512 << 20); // and the heap from shrinking under it
    char* p = static_cast<char*>(std::malloc(kReserve));
    if (!p) return;
    const auto a = (reinterpret_cast<std::uintptr_t>(p) + kHuge - 1) & ~std::uintptr_t(kHuge - 1);
    const auto e = (reinterpret_cast<std::uintptr_t>(p) + kReserve) & ~std::uintptr_t(kHuge - 1);
    if (e > a) ::madvise(reinterpret_cast<void*>(a), e - a, MADV_HUGEPAGE);
    std::free(p);
#endif
}

#if defined(__SANITIZE_ADDRESS__)
// True when this process runs more than one thread (Linux: /proc/self/status).
bool threaded() {
#if defined(__linux__)
    std::FILE* f = std::fopen("/proc/self/status", "r");
    if (!f) return true;
    char line[256];
    long threads = 0;
    while (std::fgets(line, sizeof line, f))
        if (std::strncmp(line, "Threads:", 8) == 0) threads = std::strtol(line + 8, nullptr, 10);
    std::fclose(f);
    return threads != 1;
#else
    return true;
#endif
}
#endif

Mesh import_isolated(const std::string& path, const LoadOptions& options) {
#if defined(__SANITIZE_ADDRESS__)
    // The sanitizer's allocator is not fork-safe: a thread holding its lock at the fork leaves
    // the child deadlocked. glibc's malloc takes its locks across fork, so release builds fork
    // from any thread; sanitizer builds only from a single-threaded process.
    if (threaded()) return import_in_process(path, options);
#endif
    int fds[2];
    if (::pipe(fds) != 0) return import_in_process(path, options);
    std::fflush(nullptr);
    const pid_t pid = ::fork();
    if (pid < 0) {
        ::close(fds[0]);
        ::close(fds[1]);
        return import_in_process(path, options);
    }
    if (pid == 0) {
        // Child: Ctrl-C stops it at once (the parent reports the cancel); no output but the pipe.
        // A fatal signal ends the child with that signal, whatever handlers the parent set.
        for (int sig : {SIGINT, SIGPIPE, SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) std::signal(sig, SIG_DFL);
        ::close(fds[0]);
        ask_for_huge_pages();
        std::string out;
        try {
            out = "M" + serialize(import_in_process(path, options));
        } catch (const InputError& e) {
            out = std::string("E") + e.what();
        } catch (const std::bad_alloc&) {
            out = "E" + path + ": out of memory while reading (corrupt counts?)";
        } catch (const std::exception& e) {
            out = "E" + path + ": unreadable: " + e.what();
        } catch (...) {
            out = "E" + path + ": unreadable";
        }
        write_all(fds[1], out);
        ::close(fds[1]);
        ::_exit(0);
    }
    ::close(fds[1]);
    std::string data;
    bool timed_out = false;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(options.import_timeout);
    char buf[1 << 16];
    for (;;) {
        const auto left =
            std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
        if (left.count() <= 0) {
            timed_out = true;
            break;
        }
        pollfd p{fds[0], POLLIN, 0};
        const int ready = ::poll(&p, 1, static_cast<int>(std::min<long long>(left.count(), 1000)));
        if (ready < 0 && errno == EINTR) continue;
        if (ready <= 0) continue;
        const ssize_t n = ::read(fds[0], buf, sizeof buf);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) break;
        data.append(buf, static_cast<std::size_t>(n));
    }
    ::close(fds[0]);
    if (timed_out) ::kill(pid, SIGKILL);
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {}
    if (timed_out) {
        char b[64];
        std::snprintf(b, sizeof b, "%g", options.import_timeout);
        fail(path, std::string("the importer took longer than ") + b + " s on this file; it was stopped");
    }
    if (WIFSIGNALED(status)) {
        if (WTERMSIG(status) == SIGINT) throw Cancelled();
        fail(path, std::string("the importer crashed on this file (") + signal_name(WTERMSIG(status)) +
                       "): it is corrupt or uses something the importer does not handle");
    }
    // A sanitizer's handler turns a crash into an exit code.
    if (data.empty())
        fail(path, WIFEXITED(status) && WEXITSTATUS(status) != 0
                       ? "the importer crashed on this file (exit " + std::to_string(WEXITSTATUS(status)) +
                             "): it is corrupt or uses something the importer does not handle"
                       : std::string("the importer stopped without a result"));
    if (data[0] == 'E') throw InputError(data.substr(1));
    try {
        return deserialize(data.substr(1), path);
    } catch (const std::exception&) {
        fail(path, "the importer's result was cut short");
    }
}
#endif

} // namespace

Mesh load_with_assimp(const std::string& path, const LoadOptions& options) {
#ifdef AUTORIG_CAN_FORK
    if (options.isolate_importer) return import_isolated(path, options);
#endif
    return import_in_process(path, options);
}

} // namespace autorig
