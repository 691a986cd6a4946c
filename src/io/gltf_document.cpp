#include "autorig/io/gltf_document.h"
#include "texture_image.h"

#include "autorig/core/errors.h"
#include "autorig/core/file_util.h"

#include <tiny_gltf.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <utility>

namespace fs = std::filesystem;

namespace autorig {

namespace {

// Limits for untrusted input (docs/security.md). tinygltf takes sizes as unsigned int,
// so 2 GiB is also the most it can be handed safely.
constexpr std::size_t kMaxFileBytes = (std::size_t(1) << 31) - 1;
// An accessor without a bufferView is all zeros and costs nothing on disk: bound it.
constexpr std::size_t kMaxZeroAccessorValues = std::size_t(1) << 24;
// Far above the 252 the specification allows, and still a bound on what one element spans.
constexpr std::size_t kMaxByteStride = 4096;

[[noreturn]] void fail(const std::string& path, const std::string& why) { throw InputError(path + ": " + why); }

// File access confined by GltfFileAccess: tinygltf's default callbacks would shell-expand
// paths (wordexp) and read any URI.
struct FsContext {
    fs::path base;
    GltfFileAccess files = GltfFileAccess::None;
    std::size_t max_bytes = 0;
    std::string refused;
};

bool inside_base(const fs::path& base, const fs::path& file) { return io_detail::inside_folder(base, file); }

// tinygltf asks whether a file exists before reading it: refuse here already, so that
// the message says "outside the input's folder" rather than "not found".
bool fs_exists(const std::string& name, void* user) {
    auto* ctx = static_cast<FsContext*>(user);
    if (ctx->files == GltfFileAccess::None) return false;
    // tinygltf also probes the bare URI; a relative one means relative to the input's folder.
    const fs::path abs = fs::path(name).is_relative() ? ctx->base / name : fs::path(name);
    if (ctx->files == GltfFileAccess::InputFolder && !inside_base(ctx->base, abs)) {
        if (ctx->refused.empty()) ctx->refused = name;
        return false;
    }
    std::error_code ec;
    return fs::exists(abs, ec);
}

// Never shell-expand. tinygltf joins every URI to the base folder, so an absolute URI
// arrives as BASE + "/" + "/abs/path": give back the absolute path, so that confinement
// sees where it really points.
std::string fs_expand(const std::string& p, void* user) {
    const auto* ctx = static_cast<const FsContext*>(user);
    if (ctx->files == GltfFileAccess::None) return p;
    const std::string prefix = ctx->base.string() + "/";
    if (p.size() > prefix.size() && p.compare(0, prefix.size(), prefix) == 0 && p[prefix.size()] == '/')
        return p.substr(prefix.size());
    return p;
}

bool fs_read(std::vector<unsigned char>* out, std::string* err, const std::string& name, void* user) {
    auto* ctx = static_cast<FsContext*>(user);
    if (ctx->files == GltfFileAccess::None) {
        if (err) *err += "external file '" + name + "' not read (embed buffers in the .glb or as data: URIs)";
        return false;
    }
    const std::string path = fs::path(name).is_relative() ? (ctx->base / name).string() : name;
    if (ctx->files == GltfFileAccess::InputFolder && !inside_base(ctx->base, path)) {
        ctx->refused = path;
        if (err) *err += "refused to read '" + path + "' outside the input's folder (use --allow-external-uris)";
        return false;
    }
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) {
        if (err) *err += "cannot read '" + path + "'";
        return false;
    }
    const auto size = fs::file_size(path, ec);
    if (ec || (ctx->max_bytes && size > ctx->max_bytes)) {
        if (err) *err += "'" + path + "' is too large";
        return false;
    }
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) return false;
    out->resize(static_cast<std::size_t>(size));
    const std::size_t got = size ? std::fread(out->data(), 1, out->size(), f) : 0;
    std::fclose(f);
    return got == out->size();
}

bool fs_write(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
    if (err) *err = "writing is disabled while loading";
    return false;
}

// Keep encoded image bytes as they are: they are only passed through to the output.
bool keep_image_bytes(tinygltf::Image* image, const int, std::string*, std::string*, int, int,
                      const unsigned char* bytes, int size, void*) {
    if (size > 0) image->image.assign(bytes, bytes + size);
    image->as_is = true;
    return true;
}

void check_glb_header(const std::string& path, const std::string& data) {
    if (data.size() < 20) fail(path, "truncated GLB (" + std::to_string(data.size()) + " bytes)");
    std::uint32_t magic, version, length, chunk_len, chunk_type;
    std::memcpy(&magic, data.data(), 4);
    std::memcpy(&version, data.data() + 4, 4);
    std::memcpy(&length, data.data() + 8, 4);
    std::memcpy(&chunk_len, data.data() + 12, 4);
    std::memcpy(&chunk_type, data.data() + 16, 4);
    if (magic != 0x46546C67u) fail(path, "not a GLB file (bad magic)");
    if (version != 2) fail(path, "unsupported GLB version " + std::to_string(version));
    if (length > data.size())
        fail(path, "GLB header length " + std::to_string(length) + " is past the end of the file (" +
                       std::to_string(data.size()) + " bytes)");
    if (chunk_type != 0x4E4F534Au) fail(path, "GLB first chunk is not JSON");
    if (20ull + chunk_len > length) fail(path, "GLB JSON chunk length is past the end of the file");
    std::size_t off = 20 + ((chunk_len + 3u) & ~3u);
    if (off + 8 <= length) {
        std::uint32_t bin_len;
        std::memcpy(&bin_len, data.data() + off, 4);
        if (off + 8ull + bin_len > length) fail(path, "GLB binary chunk length is past the end of the file");
    }
}

bool is_glb_extension(const std::string& path) {
    std::string e = fs::path(path).extension().string();
    for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return e == ".glb";
}

} // namespace

GltfDocument::GltfDocument(const std::string& path, GltfFileAccess files)
    : path_(path), model_(std::make_unique<tinygltf::Model>()) {
    const std::string data = read_file(path, kMaxFileBytes);
    if (data.empty()) fail("empty file");
    const bool binary = is_glb_extension(path) || (data.size() >= 4 && data.compare(0, 4, "glTF") == 0);
    // tinygltf converts extras recursively: bound the nesting before it parses.
    if (binary) {
        check_glb_header(path, data);
        std::uint32_t json_len;
        std::memcpy(&json_len, data.data() + 12, 4);
        check_json_nesting(path, data.data() + 20, json_len);
    } else {
        check_json_nesting(path, data.data(), data.size());
    }
    FsContext ctx;
    ctx.base = fs::absolute(fs::path(path)).parent_path();
    ctx.files = files;
    ctx.max_bytes = 1ull << 31;
    tinygltf::TinyGLTF loader;
    tinygltf::FsCallbacks cb{&fs_exists, &fs_expand, &fs_read, &fs_write, &ctx};
    loader.SetFsCallbacks(cb);
    loader.SetImageLoader(&keep_image_bytes, nullptr);
    std::string err, warn;
    bool ok = false;
    const std::string base_dir = files == GltfFileAccess::None ? std::string() : ctx.base.string();
    try {
        if (binary)
            ok = loader.LoadBinaryFromMemory(model_.get(), &err, &warn,
                                             reinterpret_cast<const unsigned char*>(data.data()),
                                             static_cast<unsigned int>(data.size()), base_dir);
        else
            ok = loader.LoadASCIIFromString(model_.get(), &err, &warn, data.data(),
                                            static_cast<unsigned int>(data.size()), base_dir);
    } catch (const std::bad_alloc&) {
        fail("out of memory while parsing glTF (corrupt sizes?)");
    } catch (const std::exception& e) {
        fail(std::string("invalid glTF: ") + e.what());
    }
    if (!ctx.refused.empty())
        fail("buffer or image URI '" + ctx.refused +
             "' points outside the input's folder (refused; use --allow-external-uris)");
    if (!ok) {
        std::string msg = err.empty() ? "invalid glTF" : err;
        std::replace(msg.begin(), msg.end(), '\n', ' ');
        while (!msg.empty() && msg.back() == ' ') msg.pop_back();
        fail(msg);
    }
}

GltfDocument::~GltfDocument() = default;

void GltfDocument::fail(const std::string& why) const { autorig::fail(path_, why); }

std::size_t GltfDocument::count(int index) const {
    if (index < 0 || index >= static_cast<int>(model_->accessors.size()))
        fail("accessor " + std::to_string(index) + " does not exist");
    return model_->accessors[static_cast<std::size_t>(index)].count;
}

std::vector<double> GltfDocument::read(int index, int want_components) const {
    const std::size_t count = this->count(index);
    const tinygltf::Model& model = *model_;
    const auto& acc = model.accessors[static_cast<std::size_t>(index)];
    const std::string name = "accessor " + std::to_string(index);
    const int comps = tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(acc.type));
    const int csize = tinygltf::GetComponentSizeInBytes(static_cast<std::uint32_t>(acc.componentType));
    if (comps <= 0 || csize <= 0) fail(name + " has an invalid type");
    if (comps != want_components)
        fail(name + " has " + std::to_string(comps) + " components, expected " + std::to_string(want_components));
    // tinygltf knows two more than glTF allows.
    if (acc.componentType == TINYGLTF_COMPONENT_TYPE_INT || acc.componentType == TINYGLTF_COMPONENT_TYPE_DOUBLE)
        fail(name + " has an unsupported component type");
    if (acc.sparse.isSparse) fail("sparse accessors are not supported (" + name + ")");
    const auto n_comps = static_cast<std::size_t>(comps);
    if (acc.bufferView < 0) { // all zeros by the specification
        if (count > kMaxZeroAccessorValues / n_comps)
            fail(name + " claims " + std::to_string(count) + " elements without any data (refused)");
        return std::vector<double>(count * n_comps, 0.0);
    }
    if (acc.bufferView >= static_cast<int>(model.bufferViews.size())) fail(name + " refers to a missing bufferView");
    const auto& view = model.bufferViews[static_cast<std::size_t>(acc.bufferView)];
    if (view.buffer < 0 || view.buffer >= static_cast<int>(model.buffers.size()))
        fail("bufferView refers to a missing buffer");
    const auto& buf = model.buffers[static_cast<std::size_t>(view.buffer)].data;
    const std::size_t elem = n_comps * static_cast<std::size_t>(csize);
    const std::size_t stride = view.byteStride ? view.byteStride : elem;
    if (stride < elem)
        fail(name + " has a byte stride of " + std::to_string(stride) + ", less than its element size " +
             std::to_string(elem));
    // Each bound before any product of the counts: a hostile file's sizes can be anything.
    const bool view_fits = view.byteOffset <= buf.size() && view.byteLength <= buf.size() - view.byteOffset &&
                           acc.byteOffset <= view.byteLength && stride <= kMaxByteStride;
    const std::size_t room = view_fits ? view.byteLength - acc.byteOffset : 0;
    if (!view_fits || (count > 0 && (room < elem || count - 1 > (room - elem) / stride)))
        fail(name + " (count " + std::to_string(count) + ") reaches past the end of its buffer");
    const unsigned char* start = buf.data() + view.byteOffset + acc.byteOffset;
    std::vector<double> out(count * n_comps);
    for (std::size_t i = 0; i < count; ++i) {
        const unsigned char* p = start + i * stride;
        for (std::size_t c = 0; c < n_comps; ++c) {
            const unsigned char* q = p + c * static_cast<std::size_t>(csize);
            double v = 0;
            switch (acc.componentType) {
            case TINYGLTF_COMPONENT_TYPE_FLOAT: {
                float f;
                std::memcpy(&f, q, 4);
                v = f;
                break;
            }
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
                std::uint32_t u;
                std::memcpy(&u, q, 4);
                v = u;
                break;
            }
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
                std::uint16_t u;
                std::memcpy(&u, q, 2);
                v = acc.normalized ? u / 65535.0 : u;
                break;
            }
            case TINYGLTF_COMPONENT_TYPE_SHORT: {
                std::int16_t u;
                std::memcpy(&u, q, 2);
                v = acc.normalized ? std::max(u / 32767.0, -1.0) : u;
                break;
            }
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: {
                v = acc.normalized ? *q / 255.0 : *q;
                break;
            }
            default: { // BYTE: the others were refused above
                auto s = static_cast<std::int8_t>(*q);
                v = acc.normalized ? std::max(s / 127.0, -1.0) : s;
                break;
            }
            }
            out[i * n_comps + c] = v;
        }
    }
    return out;
}

std::vector<Eigen::Matrix4d> GltfDocument::read_matrices(int index) const {
    const std::vector<double> m = read(index, 16);
    std::vector<Eigen::Matrix4d> out(m.size() / 16);
    for (std::size_t k = 0; k < out.size(); ++k)
        for (int c = 0; c < 4; ++c)
            for (int r = 0; r < 4; ++r) out[k](r, c) = m[k * 16 + static_cast<std::size_t>(c * 4 + r)];
    return out;
}

std::vector<std::size_t> GltfDocument::corners(const tinygltf::Primitive& prim, std::size_t vertices) const {
    std::vector<std::size_t> idx;
    if (prim.indices < 0) {
        idx.resize(vertices);
        for (std::size_t i = 0; i < vertices; ++i) idx[i] = i;
        return idx;
    }
    count(prim.indices);
    const auto& acc = model_->accessors[static_cast<std::size_t>(prim.indices)];
    if ((acc.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
         acc.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
         acc.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) ||
        acc.normalized)
        fail("accessor " + std::to_string(prim.indices) + ": indices must be unsigned integers");
    const std::vector<double> values = read(prim.indices, 1);
    idx.reserve(values.size());
    for (double d : values) {
        if (d >= static_cast<double>(vertices))
            fail("index " + std::to_string(static_cast<long long>(d)) + " out of range (primitive has " +
                 std::to_string(vertices) + " vertices)");
        idx.push_back(static_cast<std::size_t>(d));
    }
    return idx;
}

Eigen::Matrix4d GltfDocument::local_matrix(int node) const {
    if (node < 0 || node >= static_cast<int>(model_->nodes.size()))
        fail("node " + std::to_string(node) + " does not exist");
    const tinygltf::Node& n = model_->nodes[static_cast<std::size_t>(node)];
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    if (n.matrix.size() == 16) {
        for (int c = 0; c < 4; ++c)
            for (int r = 0; r < 4; ++r) m(r, c) = n.matrix[static_cast<std::size_t>(c * 4 + r)];
        return m;
    }
    Eigen::Affine3d a = Eigen::Affine3d::Identity();
    if (n.translation.size() == 3) a.translate(Vec3(n.translation[0], n.translation[1], n.translation[2]));
    if (n.rotation.size() == 4) {
        const Eigen::Quaterniond q(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]);
        if (q.norm() > 0) a.rotate(q.normalized());
    }
    if (n.scale.size() == 3) a.scale(Vec3(n.scale[0], n.scale[1], n.scale[2]));
    return a.matrix();
}

std::vector<int> GltfDocument::scene_roots() const {
    const tinygltf::Model& model = *model_;
    if (!model.scenes.empty()) {
        const int s = model.defaultScene >= 0 && model.defaultScene < static_cast<int>(model.scenes.size())
                          ? model.defaultScene
                          : 0;
        return model.scenes[static_cast<std::size_t>(s)].nodes;
    }
    std::vector<char> is_child(model.nodes.size(), 0);
    for (const auto& n : model.nodes)
        for (int c : n.children)
            if (c >= 0 && c < static_cast<int>(model.nodes.size())) is_child[static_cast<std::size_t>(c)] = 1;
    std::vector<int> roots;
    for (std::size_t i = 0; i < model.nodes.size(); ++i)
        if (!is_child[i]) roots.push_back(static_cast<int>(i));
    return roots;
}

GltfNodes GltfDocument::walk(const std::vector<int>& roots) const {
    const std::size_t n_nodes = model_->nodes.size();
    GltfNodes out;
    out.world.assign(n_nodes, Eigen::Matrix4d::Identity());
    out.reached.assign(n_nodes, 0);
    std::vector<std::pair<int, int>> stack; // node, parent
    for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.emplace_back(*it, -1);
    while (!stack.empty()) {
        const auto [n, parent] = stack.back();
        stack.pop_back();
        if (n < 0 || n >= static_cast<int>(n_nodes)) fail("scene refers to missing node " + std::to_string(n));
        const auto i = static_cast<std::size_t>(n);
        if (out.reached[i]) fail("node graph has a cycle or a shared node (node " + std::to_string(n) + ")");
        out.reached[i] = 1;
        const Eigen::Matrix4d local = local_matrix(n);
        out.world[i] = parent < 0 ? local : Eigen::Matrix4d(out.world[static_cast<std::size_t>(parent)] * local);
        out.order.push_back(n);
        const auto& children = model_->nodes[i].children;
        for (auto c = children.rbegin(); c != children.rend(); ++c) stack.emplace_back(*c, n);
    }
    return out;
}

std::vector<int> GltfDocument::node_parents() const {
    const std::size_t nn = model_->nodes.size();
    std::vector<int> parent(nn, -1);
    for (std::size_t i = 0; i < nn; ++i)
        for (int c : model_->nodes[i].children) {
            if (c < 0 || static_cast<std::size_t>(c) >= nn || parent[static_cast<std::size_t>(c)] != -1)
                fail("invalid node hierarchy");
            parent[static_cast<std::size_t>(c)] = static_cast<int>(i);
        }
    return parent;
}

Material GltfDocument::material(int index) const {
    const tinygltf::Model& model = *model_;
    if (index < 0 || index >= static_cast<int>(model.materials.size()))
        fail("material " + std::to_string(index) + " does not exist");
    const auto& m = model.materials[static_cast<std::size_t>(index)];
    Material mat;
    mat.name = m.name;
    const auto& pbr = m.pbrMetallicRoughness;
    if (pbr.baseColorFactor.size() == 4)
        mat.base_color = Eigen::Vector4d(pbr.baseColorFactor[0], pbr.baseColorFactor[1], pbr.baseColorFactor[2],
                                         pbr.baseColorFactor[3]);
    mat.metallic = pbr.metallicFactor;
    mat.roughness = pbr.roughnessFactor;
    mat.double_sided = m.doubleSided;
    const int tex = pbr.baseColorTexture.index;
    if (tex >= 0 && tex < static_cast<int>(model.textures.size())) {
        const int src = model.textures[static_cast<std::size_t>(tex)].source;
        if (src >= 0 && src < static_cast<int>(model.images.size())) {
            const auto& img = model.images[static_cast<std::size_t>(src)];
            mat.base_color_image = img.image;
            mat.base_color_mime = img.mimeType;
            if (mat.base_color_mime.empty()) {
                const auto& b = img.image;
                if (b.size() > 4 && b[0] == 0x89 && b[1] == 'P')
                    mat.base_color_mime = "image/png";
                else if (b.size() > 2 && b[0] == 0xFF && b[1] == 0xD8)
                    mat.base_color_mime = "image/jpeg";
            }
            if (mat.base_color_mime.empty()) mat.base_color_image.clear();
        }
    }
    return mat;
}

} // namespace autorig
