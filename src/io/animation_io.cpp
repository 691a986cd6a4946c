#include "autorig/io/animation_io.h"

#include "autorig/core/file_util.h"

#include "autorig/core/errors.h"
#include "autorig/io/mesh_io.h"

#include <tiny_gltf.h>

#include <glob.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>

namespace autorig {
namespace {

/// "frame2" < "frame10": digit runs compare as numbers.
bool natural_less(const std::string& a, const std::string& b) {
    std::size_t i = 0, j = 0;
    while (i < a.size() && j < b.size()) {
        if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
            std::size_t i2 = i, j2 = j;
            while (i2 < a.size() && a[i2] == '0') ++i2;
            while (j2 < b.size() && b[j2] == '0') ++j2;
            std::size_t ie = i2, je = j2;
            while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
            while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
            if (ie - i2 != je - j2) return ie - i2 < je - j2;
            const int c = a.compare(i2, ie - i2, b, j2, je - j2);
            if (c != 0) return c < 0;
            i = ie;
            j = je;
        } else {
            if (a[i] != b[j]) return a[i] < b[j];
            ++i;
            ++j;
        }
    }
    return a.size() - i < b.size() - j || (a.size() - i == b.size() - j && a < b);
}

[[noreturn]] void fail(const std::string& path, const std::string& what) { throw InputError(path + ": " + what); }

void check_frame(const std::string& path, const Points& P, Eigen::Index n) {
    if (P.rows() != n)
        fail(path, "has " + std::to_string(P.rows()) + " vertices, the rest pose has " + std::to_string(n));
    if (!P.allFinite()) fail(path, "has a non-finite vertex coordinate");
}

// ---- glTF accessors --------------------------------------------------------------

const unsigned char* accessor_data(const tinygltf::Model& m, const tinygltf::Accessor& a, std::size_t elem_size,
                                   std::size_t& stride, const std::string& path) {
    if (a.bufferView < 0 || a.bufferView >= static_cast<int>(m.bufferViews.size()))
        fail(path, "accessor without a buffer view (sparse accessors are not supported)");
    const auto& bv = m.bufferViews[a.bufferView];
    if (bv.buffer < 0 || bv.buffer >= static_cast<int>(m.buffers.size())) fail(path, "buffer view without a buffer");
    const auto& buf = m.buffers[bv.buffer];
    stride = bv.byteStride ? bv.byteStride : elem_size;
    const std::size_t start = bv.byteOffset + a.byteOffset;
    if (a.count > 0 && start + stride * (a.count - 1) + elem_size > std::min(buf.data.size(), bv.byteOffset + bv.byteLength))
        fail(path, "accessor runs past its buffer");
    return buf.data.data() + start;
}

Points read_vec3(const tinygltf::Model& m, int index, const std::string& path) {
    if (index < 0 || index >= static_cast<int>(m.accessors.size())) fail(path, "bad accessor index");
    const auto& a = m.accessors[index];
    if (a.type != TINYGLTF_TYPE_VEC3 || a.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT)
        fail(path, "positions must be FLOAT VEC3");
    std::size_t stride = 0;
    const unsigned char* d = accessor_data(m, a, 12, stride, path);
    Points P(static_cast<Eigen::Index>(a.count), 3);
    for (std::size_t i = 0; i < a.count; ++i) {
        float f[3];
        std::memcpy(f, d + i * stride, 12);
        P.row(i) << f[0], f[1], f[2];
    }
    return P;
}

std::vector<double> read_scalars(const tinygltf::Model& m, int index, const std::string& path) {
    if (index < 0 || index >= static_cast<int>(m.accessors.size())) fail(path, "bad accessor index");
    const auto& a = m.accessors[index];
    const int comps = tinygltf::GetNumComponentsInType(a.type);
    if (comps != 1 || a.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT) fail(path, "animation data must be FLOAT SCALAR");
    std::size_t stride = 0;
    const unsigned char* d = accessor_data(m, a, 4, stride, path);
    std::vector<double> out(a.count);
    for (std::size_t i = 0; i < a.count; ++i) {
        float f;
        std::memcpy(&f, d + i * stride, 4);
        out[i] = f;
    }
    return out;
}

std::vector<int> read_indices(const tinygltf::Model& m, const tinygltf::Primitive& p, std::size_t nverts,
                              const std::string& path) {
    std::vector<int> idx;
    if (p.indices < 0) {
        for (std::size_t i = 0; i < nverts; ++i) idx.push_back(static_cast<int>(i));
        return idx;
    }
    const auto& a = m.accessors.at(p.indices);
    std::size_t size = 0;
    if (a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE) size = 1;
    else if (a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) size = 2;
    else if (a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) size = 4;
    else fail(path, "indices must be unsigned integers");
    std::size_t stride = 0;
    const unsigned char* d = accessor_data(m, a, size, stride, path);
    for (std::size_t i = 0; i < a.count; ++i) {
        std::uint32_t v = 0;
        if (size == 1) v = d[i * stride];
        else if (size == 2) { std::uint16_t s; std::memcpy(&s, d + i * stride, 2); v = s; }
        else std::memcpy(&v, d + i * stride, 4);
        if (v >= nverts) fail(path, "index " + std::to_string(v) + " out of range");
        idx.push_back(static_cast<int>(v));
    }
    return idx;
}

/// Base positions, triangles and per-target displacements of all triangle primitives.
struct GltfMeshData {
    Points V;
    Triangles F;
    std::vector<Points> targets;
};

GltfMeshData read_mesh(const tinygltf::Model& model, const tinygltf::Mesh& mesh, const std::string& path) {
    GltfMeshData out;
    std::vector<Points> parts;
    std::vector<std::vector<Points>> part_targets;
    std::vector<int> tris;
    Eigen::Index offset = 0;
    std::size_t ntargets = std::string::npos;
    for (const auto& prim : mesh.primitives) {
        if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != -1) continue;
        auto it = prim.attributes.find("POSITION");
        if (it == prim.attributes.end()) continue;
        Points P = read_vec3(model, it->second, path);
        const std::vector<int> idx = read_indices(model, prim, static_cast<std::size_t>(P.rows()), path);
        for (int v : idx) tris.push_back(v + static_cast<int>(offset));
        std::vector<Points> tg;
        for (const auto& t : prim.targets) {
            auto pit = t.find("POSITION");
            tg.push_back(pit == t.end() ? Points(Points::Zero(P.rows(), 3)) : read_vec3(model, pit->second, path));
            if (tg.back().rows() != P.rows()) fail(path, "morph target size differs from its primitive");
        }
        if (ntargets == std::string::npos) ntargets = tg.size();
        else if (ntargets != tg.size()) fail(path, "primitives of the mesh have different morph target counts");
        offset += P.rows();
        parts.push_back(std::move(P));
        part_targets.push_back(std::move(tg));
    }
    if (parts.empty()) fail(path, "mesh '" + mesh.name + "' has no triangle primitive with positions");
    out.V.resize(offset, 3);
    Eigen::Index r = 0;
    for (const auto& P : parts) {
        out.V.middleRows(r, P.rows()) = P;
        r += P.rows();
    }
    out.F.resize(static_cast<Eigen::Index>(tris.size() / 3), 3);
    for (std::size_t f = 0; f < tris.size() / 3; ++f) out.F.row(f) << tris[3 * f], tris[3 * f + 1], tris[3 * f + 2];
    for (std::size_t k = 0; k < (ntargets == std::string::npos ? 0 : ntargets); ++k) {
        Points D(offset, 3);
        Eigen::Index rr = 0;
        for (std::size_t pi = 0; pi < parts.size(); ++pi) {
            D.middleRows(rr, parts[pi].rows()) = part_targets[pi][k];
            rr += parts[pi].rows();
        }
        out.targets.push_back(std::move(D));
    }
    return out;
}

} // namespace

std::vector<std::string> glob_files(const std::string& pattern) {
    glob_t g{};
    const int rc = ::glob(pattern.c_str(), 0, nullptr, &g);
    std::vector<std::string> files;
    if (rc == 0)
        for (std::size_t i = 0; i < g.gl_pathc; ++i) files.emplace_back(g.gl_pathv[i]);
    globfree(&g);
    if (files.empty()) throw InputError(pattern + ": no file matches");
    std::sort(files.begin(), files.end(), natural_less);
    return files;
}

AnimatedMesh load_frame_sequence(const std::vector<std::string>& files, const std::string& rest_path) {
    AnimatedMesh a;
    std::vector<std::string> frame_files;
    if (rest_path.empty()) {
        if (files.empty()) throw InputError("from-animation: no frame files");
        a.rest = load_mesh(files.front());
        frame_files = files;
    } else {
        a.rest = load_mesh(rest_path);
        std::error_code ec;
        for (const auto& f : files)
            if (!std::filesystem::equivalent(f, rest_path, ec)) frame_files.push_back(f);
        if (frame_files.empty()) throw InputError("from-animation: no frame files besides the rest pose " + rest_path);
    }
    for (const auto& f : frame_files) {
        Mesh m = load_mesh(f);
        check_frame(f, m.V, a.rest.V.rows());
        a.frames.push_back(std::move(m.V));
        a.sources.push_back(f);
    }
    return a;
}

AnimatedMesh load_animated_gltf(const std::string& path) {
    // Untrusted input: bounded size and nesting, and no file access beyond this file
    // (tinygltf's default callbacks would shell-expand paths and read any URI).
    const std::string bytes = read_file(path, (std::size_t(1) << 31) - 1);
    const bool binary = bytes.size() >= 20 && bytes.compare(0, 4, "glTF") == 0;
    if (binary) {
        std::uint32_t json_len = 0;
        std::memcpy(&json_len, bytes.data() + 12, 4);
        check_json_nesting(path, bytes.data() + 20, std::min<std::size_t>(json_len, bytes.size() - 20));
    } else {
        check_json_nesting(path, bytes.data(), bytes.size());
    }
    tinygltf::TinyGLTF loader;
    loader.SetFsCallbacks(tinygltf::FsCallbacks{
        [](const std::string&, void*) { return false; }, [](const std::string& p, void*) { return p; },
        [](std::vector<unsigned char>*, std::string* err, const std::string& p, void*) {
            if (err) *err += "external file '" + p + "' not read (embed buffers in the .glb or as data: URIs)";
            return false;
        },
        [](std::string*, const std::string&, const std::vector<unsigned char>&, void*) { return false; }, nullptr});
    tinygltf::Model model;
    std::string err, warn;
    const bool ok =
        binary ? loader.LoadBinaryFromMemory(&model, &err, &warn, reinterpret_cast<const unsigned char*>(bytes.data()),
                                             static_cast<unsigned int>(bytes.size()), "")
               : loader.LoadASCIIFromString(&model, &err, &warn, bytes.data(), static_cast<unsigned int>(bytes.size()), "");
    if (!ok) fail(path, "cannot read glTF: " + (err.empty() ? std::string("unknown error") : err.substr(0, err.find('\n'))));
    AnimatedMesh a;
    int morph_mesh = -1;
    for (std::size_t i = 0; i < model.meshes.size() && morph_mesh < 0; ++i)
        for (const auto& p : model.meshes[i].primitives)
            if (!p.targets.empty()) {
                morph_mesh = static_cast<int>(i);
                break;
            }
    if (morph_mesh >= 0) {
        const GltfMeshData md = read_mesh(model, model.meshes[morph_mesh], path);
        a.rest.V = md.V;
        a.rest.F = md.F;
        a.rest.source = path;
        const std::size_t nt = md.targets.size();
        // A weights animation on a node that uses this mesh gives the frames.
        for (const auto& anim : model.animations) {
            for (const auto& ch : anim.channels) {
                if (ch.target_path != "weights" || ch.target_node < 0 ||
                    ch.target_node >= static_cast<int>(model.nodes.size()) || model.nodes[ch.target_node].mesh != morph_mesh)
                    continue;
                const auto& smp = anim.samplers.at(ch.sampler);
                const std::vector<double> times = read_scalars(model, smp.input, path);
                const std::vector<double> values = read_scalars(model, smp.output, path);
                const bool cubic = smp.interpolation == "CUBICSPLINE";
                const std::size_t per_key = nt * (cubic ? 3 : 1);
                if (values.size() != times.size() * per_key) fail(path, "morph weight animation has the wrong output size");
                for (std::size_t k = 0; k < times.size(); ++k) {
                    Points P = md.V;
                    for (std::size_t j = 0; j < nt; ++j) {
                        const double wgt = values[k * per_key + (cubic ? nt : 0) + j];
                        if (wgt != 0.0) P += wgt * md.targets[j];
                    }
                    check_frame(path + " (key " + std::to_string(k) + ")", P, md.V.rows());
                    a.frames.push_back(std::move(P));
                    a.sources.push_back(path + " key " + std::to_string(k));
                    a.times.push_back(times[k]);
                }
                break;
            }
            if (!a.frames.empty()) break;
        }
        if (a.frames.empty()) {
            for (std::size_t j = 0; j < nt; ++j) {
                Points P = md.V + md.targets[j];
                check_frame(path + " (target " + std::to_string(j) + ")", P, md.V.rows());
                a.frames.push_back(std::move(P));
                a.sources.push_back(path + " target " + std::to_string(j));
            }
        }
    } else {
        if (model.meshes.size() < 2) fail(path, "no morph targets and fewer than two meshes: no animation to decompose");
        for (std::size_t i = 0; i < model.meshes.size(); ++i) {
            const GltfMeshData md = read_mesh(model, model.meshes[i], path);
            if (i == 0) {
                a.rest.V = md.V;
                a.rest.F = md.F;
                a.rest.source = path;
            }
            check_frame(path + " (mesh " + std::to_string(i) + ")", md.V, a.rest.V.rows());
            a.frames.push_back(md.V);
            a.sources.push_back(path + " mesh " + std::to_string(i));
        }
    }
    if (!a.rest.V.allFinite()) fail(path, "rest pose has a non-finite vertex coordinate");
    if (a.frames.empty()) fail(path, "no frames");
    return a;
}

} // namespace autorig
