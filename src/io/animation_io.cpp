#include "autorig/io/animation_io.h"

#include "autorig/core/errors.h"
#include "autorig/io/gltf_document.h"
#include "autorig/io/mesh_io.h"

#include <tiny_gltf.h>

#include <glob.h>

#include <algorithm>
#include <cctype>
#include <cmath>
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

// Positions of accessor `index` as #count by 3 points.
Points read_points(const GltfDocument& doc, int index) {
    const std::vector<double> p = doc.read(index, 3);
    Points P(static_cast<Eigen::Index>(p.size() / 3), 3);
    for (Eigen::Index i = 0; i < P.rows(); ++i)
        P.row(i) << p[3 * std::size_t(i)], p[3 * std::size_t(i) + 1], p[3 * std::size_t(i) + 2];
    return P;
}

/// Base positions, triangles and per-target displacements of all triangle primitives.
struct GltfMeshData {
    Points V;
    Triangles F;
    std::vector<Points> targets;
};

GltfMeshData read_mesh(const GltfDocument& doc, const tinygltf::Mesh& mesh) {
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
        Points P = read_points(doc, it->second);
        for (std::size_t v : doc.corners(prim, static_cast<std::size_t>(P.rows())))
            tris.push_back(static_cast<int>(v) + static_cast<int>(offset));
        std::vector<Points> tg;
        for (const auto& t : prim.targets) {
            auto pit = t.find("POSITION");
            tg.push_back(pit == t.end() ? Points(Points::Zero(P.rows(), 3)) : read_points(doc, pit->second));
            if (tg.back().rows() != P.rows()) doc.fail("morph target size differs from its primitive");
        }
        if (ntargets == std::string::npos)
            ntargets = tg.size();
        else if (ntargets != tg.size())
            doc.fail("primitives of the mesh have different morph target counts");
        offset += P.rows();
        parts.push_back(std::move(P));
        part_targets.push_back(std::move(tg));
    }
    if (parts.empty()) doc.fail("mesh '" + mesh.name + "' has no triangle primitive with positions");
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
    // The file must be self-contained (GLB or data: URIs).
    const GltfDocument doc(path, GltfFileAccess::None);
    const tinygltf::Model& model = doc.model();
    AnimatedMesh a;
    int morph_mesh = -1;
    for (std::size_t i = 0; i < model.meshes.size() && morph_mesh < 0; ++i)
        for (const auto& p : model.meshes[i].primitives)
            if (!p.targets.empty()) {
                morph_mesh = static_cast<int>(i);
                break;
            }
    if (morph_mesh >= 0) {
        const GltfMeshData md = read_mesh(doc, model.meshes[morph_mesh]);
        a.rest.V = md.V;
        a.rest.F = md.F;
        a.rest.source = path;
        const std::size_t nt = md.targets.size();
        // A weights animation on a node that uses this mesh gives the frames.
        for (const auto& anim : model.animations) {
            for (const auto& ch : anim.channels) {
                if (ch.target_path != "weights" || ch.target_node < 0 ||
                    ch.target_node >= static_cast<int>(model.nodes.size()) ||
                    model.nodes[ch.target_node].mesh != morph_mesh)
                    continue;
                if (ch.sampler < 0 || std::size_t(ch.sampler) >= anim.samplers.size())
                    doc.fail("animation channel without sampler");
                const auto& smp = anim.samplers[std::size_t(ch.sampler)];
                const std::vector<double> times = doc.read(smp.input, 1);
                const std::vector<double> values = doc.read(smp.output, 1);
                const bool cubic = smp.interpolation == "CUBICSPLINE";
                const std::size_t per_key = nt * (cubic ? 3 : 1);
                if (values.size() != times.size() * per_key)
                    fail(path, "morph weight animation has the wrong output size");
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
        if (model.meshes.size() < 2)
            fail(path, "no morph targets and fewer than two meshes: no animation to decompose");
        for (std::size_t i = 0; i < model.meshes.size(); ++i) {
            const GltfMeshData md = read_mesh(doc, model.meshes[i]);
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
