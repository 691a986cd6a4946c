#include "autorig/io/mesh_io.h"
#include "autorig/io/assimp_import.h"

#include "autorig/core/errors.h"
#include "autorig/core/file_util.h"
#include "autorig/io/gltf_document.h"
#include "texture_image.h"

#include <OpenMesh/Core/IO/IOManager.hh>
#include <OpenMesh/Core/IO/importer/BaseImporter.hh>
#include <OpenMesh/Core/System/omstream.hh>

#include <tiny_gltf.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
#include <sstream>

namespace fs = std::filesystem;

namespace autorig {

const std::vector<std::string>& mesh_extensions() {
    static const std::vector<std::string> ext = [] {
        std::vector<std::string> e{"obj", "off", "ply", "stl", "gltf", "glb"};
        e.insert(e.end(), assimp_extensions().begin(), assimp_extensions().end());
        return e;
    }();
    return ext;
}

namespace {

std::string lower_extension(const std::string& path) {
    std::string e = fs::path(path).extension().string();
    if (!e.empty() && e[0] == '.') e.erase(0, 1);
    for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return e;
}

[[noreturn]] void fail(const std::string& path, const std::string& why) { throw InputError(path + ": " + why); }

// Limit for untrusted input (docs/security.md), the same as for glTF (gltf_document.cpp).
constexpr std::size_t kMaxMeshBytes = (std::size_t(1) << 31) - 1;
// Coordinates a rig can be written with: a glTF stores 32-bit floats (to about 3.4e38).
constexpr double kMaxCoordinate = 1e30;

// ---------------------------------------------------------------------------------------------
// OpenMesh readers, with an importer that records raw arrays. OpenMesh's own mesh kernel
// would reject or duplicate non-manifold faces and reorder nothing we can map back; the
// raw importer keeps the file's vertices and faces exactly.
using OpenMesh::FaceHandle;
using OpenMesh::HalfedgeHandle;
using OpenMesh::VertexHandle;

class RawImporter : public OpenMesh::IO::BaseImporter {
public:
    std::vector<Vec3> points;
    std::vector<Vec3> normals;
    std::vector<Eigen::Vector2d> texcoords;
    std::vector<char> has_normal, has_texcoord;
    std::vector<std::array<int, 3>> triangles;
    std::size_t bad_faces = 0;
    std::size_t max_triangles = 0;
    bool too_many = false;
    // OBJ materials (autorig's OBJ reader only): `mtllib` files, `usemtl` names in order of
    // first use, and each triangle's index into them (-1 before any usemtl).
    std::vector<std::string> mtllibs, material_names;
    std::vector<int> triangle_material;

    VertexHandle add_vertex(const OpenMesh::Vec3f& p) override { return add_vertex(OpenMesh::Vec3d(p)); }
    VertexHandle add_vertex(const OpenMesh::Vec3d& p) override {
        points.emplace_back(p[0], p[1], p[2]);
        normals.emplace_back(0, 0, 0);
        texcoords.emplace_back(0, 0);
        has_normal.push_back(0);
        has_texcoord.push_back(0);
        return VertexHandle(static_cast<int>(points.size()) - 1);
    }
    VertexHandle add_vertex() override { return add_vertex(OpenMesh::Vec3d(0, 0, 0)); }
    HalfedgeHandle add_edge(VertexHandle, VertexHandle) override { return HalfedgeHandle(); }
    FaceHandle add_face(const VHandles& idx) override {
        if (idx.size() < 3) {
            ++bad_faces;
            return FaceHandle();
        }
        for (const auto& v : idx)
            if (!v.is_valid() || v.idx() >= static_cast<int>(points.size())) {
                ++bad_faces;
                return FaceHandle();
            }
        for (std::size_t k = 1; k + 1 < idx.size(); ++k) {
            if (max_triangles && triangles.size() >= max_triangles) {
                too_many = true;
                return FaceHandle();
            }
            triangles.push_back({idx[0].idx(), idx[k].idx(), idx[k + 1].idx()});
        }
        return FaceHandle(static_cast<int>(triangles.size()) - 1);
    }
    FaceHandle add_face(HalfedgeHandle) override { return FaceHandle(); }
    void add_face_texcoords(FaceHandle, VertexHandle, const std::vector<OpenMesh::Vec2f>&) override {}
    void add_face_texcoords(FaceHandle, VertexHandle, const std::vector<OpenMesh::Vec3f>&) override {}
    void set_face_texindex(FaceHandle, int) override {}
    void set_point(VertexHandle v, const OpenMesh::Vec3f& p) override {
        if (valid(v)) points[v.idx()] = Vec3(p[0], p[1], p[2]);
    }
    void set_halfedge(VertexHandle, HalfedgeHandle) override {}
    void set_normal(VertexHandle v, const OpenMesh::Vec3f& n) override { set_normal(v, OpenMesh::Vec3d(n)); }
    void set_normal(VertexHandle v, const OpenMesh::Vec3d& n) override {
        if (!valid(v)) return;
        normals[v.idx()] = Vec3(n[0], n[1], n[2]);
        has_normal[v.idx()] = 1;
    }
    void set_color(VertexHandle, const OpenMesh::Vec3uc&) override {}
    void set_color(VertexHandle, const OpenMesh::Vec4uc&) override {}
    void set_color(VertexHandle, const OpenMesh::Vec3f&) override {}
    void set_color(VertexHandle, const OpenMesh::Vec4f&) override {}
    void set_texcoord(VertexHandle v, const OpenMesh::Vec2f& t) override {
        if (!valid(v)) return;
        texcoords[v.idx()] = Eigen::Vector2d(t[0], t[1]);
        has_texcoord[v.idx()] = 1;
    }
    void set_status(VertexHandle, const OpenMesh::Attributes::StatusInfo&) override {}
    void set_next(HalfedgeHandle, HalfedgeHandle) override {}
    void set_face(HalfedgeHandle, FaceHandle) override {}
    void request_face_texcoords2D() override {}
    void set_texcoord(HalfedgeHandle, const OpenMesh::Vec2f&) override {}
    void set_texcoord(VertexHandle v, const OpenMesh::Vec3f& t) override {
        set_texcoord(v, OpenMesh::Vec2f(t[0], t[1]));
    }
    void set_texcoord(HalfedgeHandle, const OpenMesh::Vec3f&) override {}
    void set_status(HalfedgeHandle, const OpenMesh::Attributes::StatusInfo&) override {}
    void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec3uc&) override {}
    void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec4uc&) override {}
    void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec3f&) override {}
    void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec4f&) override {}
    void set_status(OpenMesh::EdgeHandle, const OpenMesh::Attributes::StatusInfo&) override {}
    void set_normal(FaceHandle, const OpenMesh::Vec3f&) override {}
    void set_normal(FaceHandle, const OpenMesh::Vec3d&) override {}
    void set_color(FaceHandle, const OpenMesh::Vec3uc&) override {}
    void set_color(FaceHandle, const OpenMesh::Vec4uc&) override {}
    void set_color(FaceHandle, const OpenMesh::Vec3f&) override {}
    void set_color(FaceHandle, const OpenMesh::Vec4f&) override {}
    void set_status(FaceHandle, const OpenMesh::Attributes::StatusInfo&) override {}
    void add_texture_information(int, std::string) override {}
    void reserve(unsigned int, unsigned int, unsigned int) override {} // never trust header counts
    size_t n_vertices() const override { return points.size(); }
    size_t n_faces() const override { return triangles.size(); }
    size_t n_edges() const override { return 0; }

private:
    bool valid(VertexHandle v) const { return v.is_valid() && v.idx() < static_cast<int>(points.size()); }
};

// Header sanity checks, so a lying count cannot make a reader allocate or loop for it.
struct HeaderCounts {
    long long vertices = -1, faces = -1; // as the header declares them; -1 when the format has none
};

// OpenMesh's ASCII readers skip or garble numbers they cannot use, so a NaN or infinite
// coordinate would surface later as a confusing "index out of range" or "no faces".
// Refuse any token from `from` on that parses completely as a non-finite number.
void check_ascii_finite(const std::string& path, const std::string& data, std::size_t from) {
    const std::size_t size = data.size();
    from = std::min(from, size);
    std::size_t line =
        1 + static_cast<std::size_t>(std::count(data.begin(), data.begin() + static_cast<std::ptrdiff_t>(from), '\n'));
    std::size_t i = from;
    while (i < size) {
        const char c = data[i];
        if (c == '\n') ++line;
        if (std::isspace(static_cast<unsigned char>(c))) {
            ++i;
            continue;
        }
        std::size_t j = i;
        while (j < size && !std::isspace(static_cast<unsigned char>(data[j]))) ++j;
        if (std::strchr("+-.0123456789nNiI", c) != nullptr && j - i < 64) {
            const std::string tok = data.substr(i, j - i);
            char* end = nullptr;
            const double v = std::strtod(tok.c_str(), &end);
            if (end == tok.c_str() + tok.size() && !std::isfinite(v))
                fail(path, "line " + std::to_string(line) + ": non-finite number '" + tok + "'");
        }
        i = j;
    }
}

// ASCII OFF holds nothing but numbers after its magic word (and # comments); anything
// else can send OpenMesh's reader into an endless loop (found by fuzzing).
void check_ascii_numbers(const std::string& path, const std::string& data, std::size_t from) {
    const std::size_t size = data.size();
    from = std::min(from, size);
    std::size_t line =
        1 + static_cast<std::size_t>(std::count(data.begin(), data.begin() + static_cast<std::ptrdiff_t>(from), '\n'));
    std::size_t i = from;
    while (i < size) {
        const char c = data[i];
        if (c == '\n') ++line;
        if (std::isspace(static_cast<unsigned char>(c))) {
            ++i;
            continue;
        }
        if (c == '#') {
            while (i < size && data[i] != '\n') ++i;
            continue;
        }
        std::size_t j = i;
        while (j < size && !std::isspace(static_cast<unsigned char>(data[j]))) ++j;
        std::string tok = data.substr(i, std::min<std::size_t>(j - i, 64));
        char* end = nullptr;
        const double v = std::strtod(tok.c_str(), &end);
        if (j - i > 64 || end != tok.c_str() + tok.size()) {
            for (char& ch : tok)
                if (!std::isprint(static_cast<unsigned char>(ch))) ch = '?';
            fail(path, "line " + std::to_string(line) + ": '" + tok.substr(0, 20) + "' is not a number");
        }
        if (!std::isfinite(v)) fail(path, "line " + std::to_string(line) + ": non-finite number '" + tok + "'");
        i = j;
    }
}

HeaderCounts check_counts_against_size(const std::string& path, const std::string& ext, const std::string& data) {
    HeaderCounts counts;
    const std::size_t size = data.size();
    if (ext == "stl") {
        const bool ascii = size >= 5 && data.compare(0, 5, "solid") == 0 && data.find("facet", 0) != std::string::npos;
        if (!ascii) {
            if (size < 84) fail(path, "truncated binary STL (" + std::to_string(size) + " bytes, header needs 84)");
            std::uint32_t n;
            std::memcpy(&n, data.data() + 80, 4);
            const std::uint64_t need = 84ull + 50ull * n;
            if (need > size)
                fail(path, "binary STL header claims " + std::to_string(n) + " triangles but the file holds " +
                               std::to_string((size - 84) / 50));
        } else {
            check_ascii_finite(path, data, data.find('\n')); // from line 2: "solid NAME" may be anything
        }
    } else if (ext == "ply") {
        if (data.compare(0, 3, "ply") != 0) fail(path, "not a PLY file (missing 'ply' magic)");
        // The header is checked line by line, strictly: OpenMesh's reader crashes on a
        // property before any element and loops on some malformed lines (found by fuzzing).
        static const char* const types[] = {"char",  "uchar",  "short",   "ushort", "int",   "uint",
                                            "float", "double", "int8",    "uint8",  "int16", "uint16",
                                            "int32", "uint32", "float32", "float64"};
        auto is_type = [&](const std::string& t) {
            return std::any_of(std::begin(types), std::end(types), [&](const char* k) { return t == k; });
        };
        // Elements as declared, for the walk of a binary body below.
        struct PlyProperty {
            int size = 0;       // scalar's or list item's bytes
            int count_size = 0; // list count's bytes (0: a scalar)
            bool count_signed = false;
        };
        struct PlyElement {
            std::string kind;
            std::uint64_t count = 0;
            std::vector<PlyProperty> props;
        };
        std::vector<PlyElement> elements;
        auto type_size = [](const std::string& t) {
            if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
            if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
            if (t == "double" || t == "float64") return 8;
            return 4;
        };
        auto is_integral = [](const std::string& t) {
            return t != "float" && t != "double" && t.rfind("float", 0) != 0;
        };
        bool big_endian = false;
        std::size_t pos = 0, line_no = 0, body = std::string::npos;
        bool binary = false, have_format = false, in_element = false;
        while (pos < size && body == std::string::npos) {
            std::size_t end = data.find('\n', pos);
            if (end == std::string::npos) break;
            std::string line = data.substr(pos, std::min<std::size_t>(end - pos, 1024));
            pos = end + 1;
            ++line_no;
            std::istringstream ls(line);
            std::vector<std::string> w;
            for (std::string t; ls >> t;) w.push_back(t);
            auto bad = [&]() {
                std::string shown = line.substr(0, 60);
                for (char& c : shown)
                    if (!std::isprint(static_cast<unsigned char>(c))) c = '?';
                fail(path, "PLY header line " + std::to_string(line_no) + " is not valid: '" + shown + "'");
            };
            if (line_no == 1) {
                if (w.size() != 1 || w[0] != "ply") bad();
            } else if (w.empty()) {
                bad();
            } else if (w[0] == "comment" || w[0] == "obj_info") {
            } else if (w[0] == "end_header") {
                if (w.size() != 1 || !have_format) bad();
                body = pos;
            } else if (w[0] == "format") {
                if (w.size() != 3 || have_format ||
                    (w[1] != "ascii" && w[1] != "binary_little_endian" && w[1] != "binary_big_endian"))
                    bad();
                binary = w[1] != "ascii";
                big_endian = w[1] == "binary_big_endian";
                have_format = true;
            } else if (w[0] == "element") {
                if (w.size() != 3 || !have_format) bad();
                const std::string& kind = w[1];
                const std::string& n = w[2];
                if (n.empty() || n.size() > 18 ||
                    !std::all_of(n.begin(), n.end(), [](char c) { return c >= '0' && c <= '9'; }))
                    fail(path, "PLY header has a bad element count: '" + line.substr(0, 60) + "'");
                const double count = std::stod(n);
                // Every element takes at least one byte in binary and two characters in ASCII.
                const double min_bytes = count * (binary ? 1.0 : 2.0);
                if (min_bytes > static_cast<double>(size))
                    fail(path, "PLY header claims " + n + " " + kind + " elements, more than the file can hold");
                if (kind == "vertex") counts.vertices = static_cast<long long>(count);
                if (kind == "face") counts.faces = static_cast<long long>(count);
                elements.push_back({kind, static_cast<std::uint64_t>(count), {}});
                in_element = true;
            } else if (w[0] == "property") {
                const bool scalar = w.size() == 3 && is_type(w[1]);
                const bool list = w.size() == 5 && w[1] == "list" && is_type(w[2]) && is_type(w[3]);
                if (!in_element || !(scalar || list)) bad();
                // A list counted by a float, or face corners given as floats, sends the reader
                // into an endless run of warnings.
                if (list && (!is_integral(w[2]) || (elements.back().kind == "face" && !is_integral(w[3]))))
                    fail(path, "PLY header line " + std::to_string(line_no) + ": list '" + w[4] + "' of " +
                                   elements.back().kind + " must be counted and indexed by integers, not '" + w[2] +
                                   " " + w[3] + "'");
                PlyProperty prop;
                prop.size = type_size(list ? w[3] : w[1]);
                if (list) {
                    prop.count_size = type_size(w[2]);
                    prop.count_signed = w[2][0] != 'u';
                }
                elements.back().props.push_back(prop);
            } else {
                bad();
            }
        }
        if (body == std::string::npos) fail(path, "PLY header has no end_header");
        if (!binary) check_ascii_finite(path, data, body);
        if (binary) {
            // Walk the body record by record before the reader sees it: a negative or huge list
            // count would have it allocate gigabytes and read for minutes.
            std::size_t p = body;
            for (const PlyElement& e : elements) {
                for (std::uint64_t r = 0; r < e.count; ++r) {
                    for (const PlyProperty& prop : e.props) {
                        std::uint64_t items = 1;
                        if (prop.count_size) {
                            if (p + static_cast<std::size_t>(prop.count_size) > size)
                                fail(path, "PLY body is shorter than its header and counts say (" + e.kind + " " +
                                               std::to_string(r) + " of " + std::to_string(e.count) + ")");
                            unsigned char b[8] = {};
                            std::memcpy(b, data.data() + p, static_cast<std::size_t>(prop.count_size));
                            if (big_endian) std::reverse(b, b + prop.count_size);
                            std::uint64_t u = 0;
                            for (int k = prop.count_size - 1; k >= 0; --k) u = u << 8 | b[k];
                            if (prop.count_signed && (b[prop.count_size - 1] & 0x80))
                                fail(path, "PLY " + e.kind + " " + std::to_string(r) + " has a negative list count");
                            items = u;
                            p += static_cast<std::size_t>(prop.count_size);
                        }
                        if (items > (size - std::min(p, size)) / static_cast<std::uint64_t>(prop.size) + 1 ||
                            p + items * static_cast<std::uint64_t>(prop.size) > size)
                            fail(path, "PLY body is shorter than its header and counts say (" + e.kind + " " +
                                           std::to_string(r) + " of " + std::to_string(e.count) + ")");
                        p += static_cast<std::size_t>(items * static_cast<std::uint64_t>(prop.size));
                    }
                    if (p > size)
                        fail(path, "PLY body is shorter than its header and counts say (" + e.kind + " " +
                                       std::to_string(r) + " of " + std::to_string(e.count) + ")");
                }
            }
        }
    } else if (ext == "obj") {
        // OpenMesh silently skips vertices it cannot parse (nan, inf) and wraps huge face
        // indices; check both here so the message names the real problem and line.
        std::size_t line_no = 0, nv = 0, pos = 0;
        while (pos < size) {
            std::size_t end = data.find('\n', pos);
            if (end == std::string::npos) end = size;
            ++line_no;
            std::size_t p = pos;
            while (p < end && (data[p] == ' ' || data[p] == '\t')) ++p;
            if (p + 1 < end && data[p] == 'v' && (data[p + 1] == ' ' || data[p + 1] == '\t')) {
                const std::string line = data.substr(p + 2, end - p - 2);
                const char* s = line.c_str();
                for (int k = 0; k < 3; ++k) {
                    char* e = nullptr;
                    const double v = std::strtod(s, &e);
                    if (e == s) fail(path, "line " + std::to_string(line_no) + ": vertex with fewer than 3 numbers");
                    if (!std::isfinite(v))
                        fail(path, "line " + std::to_string(line_no) + ": vertex has a non-finite coordinate");
                    // Positions are stored as 32-bit floats (as OpenMesh reads them): past their
                    // range a coordinate would be dropped with its vertex, shifting every index.
                    if (std::abs(v) > std::numeric_limits<float>::max())
                        fail(path, "line " + std::to_string(line_no) + ": vertex '" + line.substr(0, 40) +
                                       "' has a coordinate beyond the range of 32-bit floats (about 3.4e38)");
                    s = e;
                }
                ++nv;
            } else if (p + 1 < end && data[p] == 'f' && (data[p + 1] == ' ' || data[p + 1] == '\t')) {
                // Tokens as std::istream >> std::string splits them, read as std::atoll does.
                std::size_t q = p + 2;
                std::string tok;
                auto space = [](char c) { return c == ' ' || (c >= '\t' && c <= '\r'); }; // isspace, "C" locale
                for (;;) {
                    while (q < end && space(data[q])) ++q;
                    if (q >= end) break;
                    const std::size_t t = q;
                    while (q < end && !space(data[q])) ++q;
                    tok.assign(data, t, q - t);
                    const long long idx = std::strtoll(tok.c_str(), nullptr, 10);
                    const long long n = static_cast<long long>(nv);
                    if (idx == 0 || idx > n || idx < -n)
                        fail(path, "line " + std::to_string(line_no) + ": face refers to vertex " +
                                       tok.substr(0, tok.find('/')) + " but only " + std::to_string(nv) +
                                       " vertices are defined before it");
                }
            }
            pos = end + 1;
        }
    } else if (ext == "off") {
        std::istringstream in(data.substr(0, std::min<std::size_t>(size, 4096)));
        std::string magic;
        in >> magic;
        if (magic.find("OFF") == std::string::npos) fail(path, "not an OFF file (missing 'OFF' magic)");
        if (magic.find("BINARY") == std::string::npos) {
            std::string tok;
            // skip comments
            double nv = -1, nf = -1;
            while (in >> tok) {
                if (tok[0] == '#') {
                    std::getline(in, tok);
                    continue;
                }
                nv = std::atof(tok.c_str());
                in >> nf;
                break;
            }
            if (!(nv >= 0) || !(nf >= 0) || nv != std::floor(nv) || nf != std::floor(nf))
                fail(path, "OFF header has no vertex/face counts");
            if ((nv + nf) * 2.0 > static_cast<double>(size))
                fail(path, "OFF header claims " + std::to_string(static_cast<long long>(nv)) + " vertices and " +
                               std::to_string(static_cast<long long>(nf)) + " faces, more than the file can hold");
            counts.vertices = static_cast<long long>(nv);
            counts.faces = static_cast<long long>(nf);
            check_ascii_numbers(path, data, data.find(magic) + magic.size());
        }
    }
    return counts;
}

// ---------------------------------------------------------------------------------------------
// OBJ without OpenMesh's stream machinery, which is slow per byte read. It makes exactly
// the importer calls OpenMesh 9's OBJ reader makes for the files it understands: two passes
// (vertex data, then faces), positions, normals and texture coordinates rounded to float,
// negative indices counted from the lines seen so far, a corner's texture coordinate and
// normal set on its vertex even when the face is dropped, repeated corners removed, faces
// of fewer than three corners skipped. Anything it is not sure to read the same way (a
// number that is not plain decimal, an out-of-range value, a malformed corner, old Mac line
// ends, control characters) makes it give up, and OpenMesh reads the file instead.
namespace obj {

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

// A plain decimal number [+-]?(d+[.d*]|.d+)([eE][+-]?d+)? at the start of [p, end), parsed
// as std::istream >> double would (strtod in the C locale, failing on overflow and
// underflow), then rounded to float as OpenMesh stores it. Advances p past it.
bool number(const char*& p, const char* end, float* out) {
    const char* q = p;
    if (q < end && (*q == '+' || *q == '-')) ++q;
    const char* digits = q;
    while (q < end && std::isdigit(static_cast<unsigned char>(*q))) ++q;
    bool any = q > digits;
    if (q < end && *q == '.') {
        ++q;
        const char* frac = q;
        while (q < end && std::isdigit(static_cast<unsigned char>(*q))) ++q;
        any = any || q > frac;
    }
    if (!any) return false;
    if (q < end && (*q == 'e' || *q == 'E')) {
        ++q;
        if (q < end && (*q == '+' || *q == '-')) ++q;
        const char* exp = q;
        while (q < end && std::isdigit(static_cast<unsigned char>(*q))) ++q;
        if (q == exp) return false;
    }
    if (q < end && !is_space(*q)) return false; // "1.0abc", "1,5", "0x1p3"
    const std::string token(p, q);
    errno = 0;
    char* stop = nullptr;
    const double v = std::strtod(token.c_str(), &stop);
    // Beyond float's range the conversion is undefined: not plain either.
    if (errno == ERANGE || stop != token.c_str() + token.size() || !(std::abs(v) <= 3.0e38)) return false;
    *out = static_cast<float>(v);
    p = q;
    return true;
}

void skip_spaces(const char*& p, const char* end) {
    while (p < end && is_space(*p)) ++p;
}

// One corner index field: [+-]?d+ fitting an int.
bool index(const char* p, const char* end, int* out) {
    const char* q = p;
    bool neg = false;
    if (q < end && (*q == '+' || *q == '-')) neg = *q++ == '-';
    if (q == end) return false;
    long long v = 0;
    for (; q < end; ++q) {
        if (!std::isdigit(static_cast<unsigned char>(*q))) return false;
        v = v * 10 + (*q - '0');
        if (v > 2147483647LL) return false;
    }
    *out = static_cast<int>(neg ? -v : v);
    return true;
}

// The line's keyword, one of those the reader knows, or kOther.
enum Keyword { kV, kVt, kVn, kF, kUsemtl, kMtllib, kOther };
Keyword keyword(const char*& p, const char* end) {
    const char* k = p;
    while (p < end && !is_space(*p)) ++p;
    const std::size_t n = static_cast<std::size_t>(p - k);
    if (n == 1 && k[0] == 'v') return kV;
    if (n == 1 && k[0] == 'f') return kF;
    if (n == 2 && k[0] == 'v' && k[1] == 't') return kVt;
    if (n == 2 && k[0] == 'v' && k[1] == 'n') return kVn;
    if (n == 6 && std::memcmp(k, "usemtl", 6) == 0) return kUsemtl;
    if (n == 6 && std::memcmp(k, "mtllib", 6) == 0) return kMtllib;
    return kOther;
}

struct Line {
    const char* begin; ///< just after the keyword
    const char* end;
    Keyword key;
};

// Lines as std::getline splits them, trimmed of " \t\r\n" at both ends; false for text
// OpenMesh might split or trim differently.
bool lines(const std::string& data, std::vector<Line>& out) {
    const char* p = data.data();
    const char* end = p + data.size();
    while (p < end) {
        const char* e = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
        if (!e) e = end;
        const char* b = p;
        const char* t = e;
        while (b < t && is_space(*b)) ++b;
        while (t > b && is_space(t[-1])) --t;
        for (const char* c = b; c < t; ++c) {
            const unsigned char u = static_cast<unsigned char>(*c);
            if (u == '\r' || (u < 0x20 && u != '\t') || u == 0x7f) return false;
        }
        if (b < t && *b != '#') {
            const Keyword key = keyword(b, t);
            out.push_back({b, t, key});
        }
        p = e < end ? e + 1 : end;
    }
    return true;
}

} // namespace obj

/// Reads OBJ text into `importer` the way OpenMesh would; false (importer in any state)
/// when the text holds something this reader does not handle.
bool read_obj(const std::string& data, RawImporter& importer) {
    std::vector<obj::Line> text;
    if (!obj::lines(data, text)) return false;
    std::vector<OpenMesh::Vec3f> normals;
    std::vector<OpenMesh::Vec2f> texcoords;
    std::vector<OpenMesh::Vec3f> texcoords3d;
    const auto n_v = static_cast<std::size_t>(
        std::count_if(text.begin(), text.end(), [](const obj::Line& l) { return l.key == obj::kV; }));
    importer.points.reserve(n_v);
    importer.normals.reserve(n_v);
    importer.texcoords.reserve(n_v);
    importer.has_normal.reserve(n_v);
    importer.has_texcoord.reserve(n_v);
    // A normal's or texture coordinate's "nan" or "inf" is read as NaN: such attributes are
    // dropped after reading (load_mesh), where OpenMesh would refuse the whole file.
    const auto attribute = [](const char*& p, const char* end, float* out) {
        if (obj::number(p, end, out)) return true;
        const char* q = p;
        if (q < end && (*q == '+' || *q == '-')) ++q;
        const char* w = q;
        while (w < end && std::isalpha(static_cast<unsigned char>(*w))) ++w;
        std::string word(q, w);
        for (char& c : word) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        if (word != "nan" && word != "inf" && word != "infinity") return false;
        *out = std::numeric_limits<float>::quiet_NaN();
        p = w;
        return true;
    };
    // Pass 1: vertex data.
    for (const obj::Line& line : text) {
        const char* p = line.begin;
        const obj::Keyword key = line.key;
        if (key == obj::kV || key == obj::kVn) {
            OpenMesh::Vec3f v;
            for (int k = 0; k < 3; ++k) {
                obj::skip_spaces(p, line.end);
                if (!(key == obj::kV ? obj::number(p, line.end, &v[k]) : attribute(p, line.end, &v[k]))) return false;
            }
            if (key == obj::kV)
                importer.add_vertex(v); // further numbers (colours) are not read
            else
                normals.push_back(v);
        } else if (key == obj::kVt) {
            OpenMesh::Vec3f t;
            for (int k = 0; k < 2; ++k) {
                obj::skip_spaces(p, line.end);
                if (!attribute(p, line.end, &t[k])) return false;
            }
            texcoords.push_back(OpenMesh::Vec2f(t[0], t[1]));
            obj::skip_spaces(p, line.end);
            if (p < line.end) {
                if (!attribute(p, line.end, &t[2])) return false;
                texcoords3d.push_back(t);
            }
        }
    }
    // Pass 2: faces and their materials. Other keywords (o, g, s, vc, ...) carry nothing the
    // importer keeps.
    int n_positions = 0, n_texcoords = 0, n_normals = 0;
    int material = -1;
    OpenMesh::IO::BaseImporter::VHandles corners;
    for (const obj::Line& line : text) {
        const char* p = line.begin;
        const obj::Keyword key = line.key;
        if (key == obj::kV) {
            ++n_positions;
        } else if (key == obj::kVt) {
            ++n_texcoords;
        } else if (key == obj::kVn) {
            ++n_normals;
        } else if (key == obj::kUsemtl || key == obj::kMtllib) {
            obj::skip_spaces(p, line.end);
            const std::string name(p, line.end);
            if (key == obj::kMtllib) {
                if (!name.empty()) importer.mtllibs.push_back(name);
            } else {
                const auto it = std::find(importer.material_names.begin(), importer.material_names.end(), name);
                material = static_cast<int>(it - importer.material_names.begin());
                if (it == importer.material_names.end()) importer.material_names.push_back(name);
            }
        } else if (key == obj::kF) {
            corners.clear();
            for (;;) {
                obj::skip_spaces(p, line.end);
                if (p == line.end) break;
                const char* t = p;
                while (p < line.end && !obj::is_space(*p)) ++p;
                // Up to three fields v[/vt[/vn]]; the vertex field is required.
                const char* fields[3][2];
                int n_fields = 0;
                for (const char* f = t;;) {
                    const char* slash = std::find(f, p, '/');
                    if (n_fields == 3) return false;
                    fields[n_fields][0] = f;
                    fields[n_fields][1] = slash;
                    ++n_fields;
                    if (slash == p) break;
                    f = slash + 1;
                }
                int v = 0;
                if (!obj::index(fields[0][0], fields[0][1], &v)) return false;
                if (v < 0) v = n_positions + v + 1;
                const VertexHandle vh(v - 1);
                corners.push_back(vh);
                for (int k = 1; k < n_fields; ++k) {
                    if (fields[k][0] == fields[k][1]) continue; // "v//vn": no texture coordinate
                    int value = 0;
                    if (!obj::index(fields[k][0], fields[k][1], &value)) return false;
                    if (k == 1) {
                        if (value < 0) value = n_texcoords + value + 1;
                        if (!texcoords.empty() && static_cast<unsigned>(value - 1) < texcoords.size()) {
                            importer.set_texcoord(vh, texcoords[static_cast<std::size_t>(value - 1)]);
                            if (static_cast<unsigned>(value - 1) < texcoords3d.size())
                                importer.set_texcoord(vh, texcoords3d[static_cast<std::size_t>(value - 1)]);
                        }
                    } else {
                        if (value < 0) value = n_normals + value + 1;
                        if (static_cast<unsigned>(value - 1) < normals.size())
                            importer.set_normal(vh, normals[static_cast<std::size_t>(value - 1)]);
                    }
                }
            }
            // Repeated corners removed, the first of each kept.
            auto last = corners.end();
            for (auto it = corners.begin(); it != last; ++it) last = std::remove(it + 1, last, *it);
            corners.erase(last, corners.end());
            if (corners.size() > 2) importer.add_face(corners);
            importer.triangle_material.resize(importer.triangles.size(), material);
        }
    }
    return true;
}

std::mutex openmesh_mutex; // OpenMesh's IO manager and log streams are global state

// mesh.face_material from one material index per face; faces without one (-1) get a white
// "default" material appended, so that every face has an index.
void set_face_materials(const std::vector<int>& per_face, Mesh& mesh) {
    int fallback = -1;
    mesh.face_material.resize(static_cast<Eigen::Index>(per_face.size()));
    for (std::size_t f = 0; f < per_face.size(); ++f) {
        int m = per_face[f];
        if (m < 0) {
            if (fallback < 0) {
                fallback = static_cast<int>(mesh.materials.size());
                Material d;
                d.name = "default";
                mesh.materials.push_back(d);
            }
            m = fallback;
        }
        mesh.face_material[static_cast<Eigen::Index>(f)] = m;
    }
}

// ---------------------------------------------------------------------------------------------
// OBJ materials: the MTL files `mtllib` names, read for the names `usemtl` uses.
namespace mtl {

constexpr std::size_t kMaxMtlBytes = 16u << 20;

std::string trim(const std::string& t) {
    std::size_t b = 0, e = t.size();
    while (b < e && obj::is_space(t[b])) ++b;
    while (e > b && obj::is_space(t[e - 1])) --e;
    return t.substr(b, e - b);
}

bool is_number(const std::string& t) {
    char* end = nullptr;
    std::strtod(t.c_str(), &end);
    return !t.empty() && end == t.c_str() + t.size();
}

// The file name of a map_Kd line: what follows its options (-s 1 1 1, -clamp on, ...).
std::string map_file(const std::string& rest) {
    std::istringstream in(rest);
    std::vector<std::string> tok;
    for (std::string t; in >> t;) tok.push_back(t);
    static const std::map<std::string, int> arity{{"-blendu", 1}, {"-blendv", 1}, {"-bm", 1},      {"-boost", 1},
                                                  {"-cc", 1},     {"-clamp", 1},  {"-imfchan", 1}, {"-texres", 1},
                                                  {"-mm", 2},     {"-o", 3},      {"-s", 3},       {"-t", 3}};
    std::size_t i = 0;
    while (i < tok.size()) {
        const auto a = arity.find(tok[i]);
        if (a == arity.end()) break;
        ++i;
        for (int k = 0; k < a->second && i + 1 < tok.size(); ++k) {
            if (a->second == 3 && k > 0 && !is_number(tok[i])) break; // -o/-s/-t take 1 to 3 numbers
            ++i;
        }
    }
    std::string name;
    for (; i < tok.size(); ++i) name += (name.empty() ? "" : " ") + tok[i];
    return name;
}

void read(const std::string& obj_path, const RawImporter& importer, const LoadOptions& options, Mesh& mesh) {
    const fs::path base = fs::absolute(fs::path(obj_path)).parent_path();
    std::map<std::string, Material> found;
    std::map<std::string, std::string> texture_of;
    for (const std::string& lib : importer.mtllibs) {
        // One name with spaces, or (as the format has it) several names separated by spaces.
        std::vector<std::string> files{lib};
        std::error_code ec;
        if (!fs::is_regular_file(base / lib, ec)) {
            files.clear();
            std::istringstream in(lib);
            for (std::string t; in >> t;) files.push_back(t);
        }
        for (const std::string& f : files) {
            const fs::path file = fs::path(f).is_relative() ? base / f : fs::path(f);
            if (!fs::is_regular_file(file, ec)) {
                mesh.info.notes.push_back("material library '" + f + "' not found beside the input");
                continue;
            }
            if (!options.allow_external_uris && !io_detail::inside_folder(base, file)) {
                mesh.info.notes.push_back("material library '" + f +
                                          "' is outside the input's folder (use --allow-external-uris)");
                continue;
            }
            std::string text;
            try {
                text = read_file(file.string(), kMaxMtlBytes);
            } catch (const InputError&) {
                mesh.info.notes.push_back("material library '" + f + "' could not be read");
                continue;
            }
            std::istringstream in(text);
            Material* cur = nullptr;
            std::string current;
            bool have_d = false;
            for (std::string raw; std::getline(in, raw);) {
                const std::string line = trim(raw);
                if (line.empty() || line[0] == '#') continue;
                std::istringstream ls(line);
                std::string key;
                ls >> key;
                std::string rest;
                std::getline(ls, rest);
                rest = trim(rest);
                if (key == "newmtl") {
                    current = rest;
                    cur = &found[current];
                    *cur = Material();
                    cur->name = current;
                    have_d = false;
                    continue;
                }
                if (!cur) continue;
                std::istringstream vs(rest);
                double a = 0, b = 0, c = 0;
                if (key == "Kd" && (vs >> a >> b >> c) && std::isfinite(a + b + c)) {
                    cur->base_color.head<3>() = Eigen::Vector3d(a, b, c).cwiseMax(0.0).cwiseMin(1.0);
                } else if (key == "d" && (vs >> a) && a >= 0.05 && a <= 1.0) {
                    cur->base_color[3] = a;
                    have_d = true;
                } else if (key == "Tr" && !have_d && (vs >> a) && a >= 0.0 && a <= 0.95) {
                    cur->base_color[3] = 1.0 - a;
                } else if (key == "Pr" && (vs >> a) && a >= 0.0 && a <= 1.0) {
                    cur->roughness = a;
                } else if (key == "Pm" && (vs >> a) && a >= 0.0 && a <= 1.0) {
                    cur->metallic = a;
                } else if (key == "map_Kd") {
                    texture_of[current] = map_file(rest);
                }
            }
        }
    }
    // One material per usemtl name, in order of first use; faces before any usemtl get a default.
    mesh.materials.clear();
    for (const std::string& name : importer.material_names) {
        const auto it = found.find(name);
        Material m;
        if (it != found.end()) {
            m = it->second;
            const auto tex = texture_of.find(name);
            if (tex != texture_of.end() && !tex->second.empty()) {
                const std::string why = io_detail::take_image_file(tex->second, base, options.allow_external_uris, &m);
                if (!why.empty()) {
                    m.base_color_image.clear();
                    m.base_color_mime.clear();
                    mesh.info.notes.push_back("texture '" + tex->second + "' of material '" + name +
                                              "' left out: " + why + "; its base colour is kept");
                }
            }
        } else {
            m.name = name;
            if (!importer.mtllibs.empty())
                mesh.info.notes.push_back("material '" + name + "' is in no material library: white is used");
        }
        mesh.materials.push_back(std::move(m));
    }
    set_face_materials(importer.triangle_material, mesh);
}

} // namespace mtl

Mesh load_with_openmesh(const std::string& path, const std::string& ext, const LoadOptions& options) {
    const std::string data = read_file(path, kMaxMeshBytes);
    if (data.empty()) fail(path, "empty file");
    const HeaderCounts declared = check_counts_against_size(path, ext, data);
    RawImporter importer;
    importer.max_triangles = options.max_triangles;
    bool ok = false;
    if (ext == "obj" && !options.openmesh_obj) {
        ok = read_obj(data, importer);
        if (!ok) {
            importer = RawImporter();
            importer.max_triangles = options.max_triangles;
        }
    }
    if (!ok) {
        std::lock_guard<std::mutex> lock(openmesh_mutex);
        omerr().disable();
        omlog().disable();
        omout().disable();
        OpenMesh::IO::Options opt;
        opt += OpenMesh::IO::Options::VertexNormal;
        opt += OpenMesh::IO::Options::VertexTexCoord;
        try {
            ok = OpenMesh::IO::IOManager().read(path, importer, opt);
        } catch (const std::bad_alloc&) {
            fail(path, "out of memory while reading (corrupt counts?)");
        } catch (const std::exception& e) {
            fail(path, std::string("unreadable: ") + e.what());
        }
    }
    if (importer.too_many) fail(path, "more than " + std::to_string(options.max_triangles) + " triangles (limit)");
    if (declared.vertices >= 0 && static_cast<long long>(importer.points.size()) < declared.vertices)
        fail(path, "header declares " + std::to_string(declared.vertices) + " vertices but only " +
                       std::to_string(importer.points.size()) + " could be read (truncated or unparsable data)");
    if (!ok && importer.triangles.empty()) fail(path, "unreadable or corrupt " + ext + " content");
    if (importer.bad_faces > 0 && importer.triangles.empty())
        fail(path, std::to_string(importer.bad_faces) + " faces with vertex indices out of range, no valid face");
    if (declared.vertices >= 0 && static_cast<long long>(importer.points.size()) != declared.vertices)
        fail(path, "header declares " + std::to_string(declared.vertices) + " vertices but " +
                       std::to_string(importer.points.size()) + " could be read (truncated or unparsable data)");
    if (importer.bad_faces > 0)
        fail(path, std::to_string(importer.bad_faces) + " face(s) with vertex indices out of range");
    if (declared.faces >= 0 && static_cast<long long>(importer.triangles.size()) < declared.faces)
        fail(path, "header declares " + std::to_string(declared.faces) + " faces but " +
                       std::to_string(importer.triangles.size()) + " could be read (truncated or unparsable data)");
    Mesh mesh;
    mesh.source = path;
    const auto nv = static_cast<Eigen::Index>(importer.points.size());
    mesh.V.resize(nv, 3);
    for (Eigen::Index i = 0; i < nv; ++i) mesh.V.row(i) = importer.points[i].transpose();
    mesh.F.resize(static_cast<Eigen::Index>(importer.triangles.size()), 3);
    for (std::size_t f = 0; f < importer.triangles.size(); ++f)
        for (int k = 0; k < 3; ++k) mesh.F(static_cast<Eigen::Index>(f), k) = importer.triangles[f][k];
    const bool all_normals =
        nv > 0 && std::all_of(importer.has_normal.begin(), importer.has_normal.end(), [](char c) { return c; });
    if (all_normals) {
        mesh.N.resize(nv, 3);
        for (Eigen::Index i = 0; i < nv; ++i) mesh.N.row(i) = importer.normals[i].transpose();
    }
    const bool all_uv =
        nv > 0 && std::all_of(importer.has_texcoord.begin(), importer.has_texcoord.end(), [](char c) { return c; });
    if (all_uv) {
        mesh.UV.resize(nv, 2);
        // OBJ/PLY/OFF put the texture origin bottom-left; Mesh::UV uses glTF's top-left.
        for (Eigen::Index i = 0; i < nv; ++i)
            mesh.UV.row(i) = Eigen::RowVector2d(importer.texcoords[static_cast<std::size_t>(i)].x(),
                                                1.0 - importer.texcoords[static_cast<std::size_t>(i)].y());
    }
    if (ext == "obj" && !importer.material_names.empty() &&
        importer.triangle_material.size() == importer.triangles.size())
        mtl::read(path, importer, options, mesh);
    return mesh;
}

// The skin of the first skinned mesh node reached, as the file's skeleton: joints at their
// nodes' rest positions (where the mesh is read), each under its nearest joint ancestor,
// chain ends as tips; several roots hang from one root joint at the origin.
void gltf_skeleton(const GltfDocument& doc, const GltfNodes& nodes, Mesh& mesh) {
    const tinygltf::Model& model = doc.model();
    const tinygltf::Skin* skin = nullptr;
    for (int n : nodes.order) {
        const auto& node = model.nodes[static_cast<std::size_t>(n)];
        if (node.mesh >= 0 && node.skin >= 0 && node.skin < static_cast<int>(model.skins.size())) {
            skin = &model.skins[static_cast<std::size_t>(node.skin)];
            break;
        }
    }
    if (!skin || skin->joints.empty()) return;
    const std::vector<int> parents = doc.node_parents();
    std::vector<int> joint_of(model.nodes.size(), -1);
    for (int jn : skin->joints)
        if (jn >= 0 && jn < static_cast<int>(model.nodes.size()) && nodes.reached[static_cast<std::size_t>(jn)])
            joint_of[static_cast<std::size_t>(jn)] = 0;
    Skeleton& sk = mesh.info.skeleton;
    int roots = 0;
    for (int n : nodes.order) { // depth first: parents before children
        if (joint_of[static_cast<std::size_t>(n)] < 0) continue;
        int parent = -1;
        for (int p = parents[static_cast<std::size_t>(n)]; p >= 0 && parent < 0;
             p = parents[static_cast<std::size_t>(p)])
            if (joint_of[static_cast<std::size_t>(p)] >= 0) parent = joint_of[static_cast<std::size_t>(p)];
        Joint j;
        const auto& node = model.nodes[static_cast<std::size_t>(n)];
        // An unnamed joint is named by its place in the skin, as skinning counts it.
        const auto at = std::find(skin->joints.begin(), skin->joints.end(), n) - skin->joints.begin();
        j.name = node.name.empty() ? "joint" + std::to_string(at) : node.name;
        while (sk.find(j.name) >= 0) j.name += "_";
        j.parent = parent;
        j.position = nodes.world[static_cast<std::size_t>(n)].topRightCorner<3, 1>();
        roots += parent < 0 ? 1 : 0;
        joint_of[static_cast<std::size_t>(n)] = static_cast<int>(sk.joints.size());
        sk.joints.push_back(j);
    }
    if (sk.joints.empty()) return;
    if (roots > 1) {
        Joint root;
        root.name = "root";
        while (sk.find(root.name) >= 0) root.name += "_";
        for (Joint& j : sk.joints) j.parent = j.parent < 0 ? 0 : j.parent + 1;
        sk.joints.insert(sk.joints.begin(), root);
        sk.joints[0].parent = -1;
    }
    std::vector<char> has_child(sk.joints.size(), 0);
    for (const Joint& j : sk.joints)
        if (j.parent >= 0) has_child[static_cast<std::size_t>(j.parent)] = 1;
    for (std::size_t j = 0; j < sk.joints.size(); ++j) sk.joints[j].tip = !has_child[j];
    sk.name = "input";
    sk.space = SkeletonSpace::Mesh;
}

// ---------------------------------------------------------------------------------------------
// glTF: every triangle primitive of the default scene, placed by its node.
Mesh load_gltf(const std::string& path, const LoadOptions& options) {
    const GltfDocument doc(path, options.allow_external_uris ? GltfFileAccess::Anywhere : GltfFileAccess::InputFolder);
    const tinygltf::Model& model = doc.model();
    Mesh mesh;
    mesh.source = path;
    for (std::size_t m = 0; m < model.materials.size(); ++m)
        mesh.materials.push_back(doc.material(static_cast<int>(m)));

    const GltfNodes nodes = doc.walk(doc.scene_roots());
    const std::size_t n_nodes = model.nodes.size();
    std::vector<Vec3> P, N;
    std::vector<Eigen::Vector2d> T;
    std::map<std::array<int, 3>, int> shared_vertices; // accessors -> first vertex of their first placement
    std::vector<std::array<int, 3>> tris;
    std::vector<int> tri_mat;
    bool any_normal = false, any_uv = false;
    bool all_normal = true, all_uv = true;
    for (int n : nodes.order) {
        const auto& node = model.nodes[static_cast<std::size_t>(n)];
        if (node.mesh < 0) continue;
        if (node.mesh >= static_cast<int>(model.meshes.size())) fail(path, "node refers to missing mesh");
        Eigen::Matrix4d M = nodes.world[static_cast<std::size_t>(n)];
        // A skinned mesh is posed by its joints, not its node (glTF 2.0, 3.7.3): where every
        // joint agrees on one matrix (the file's rest pose is its bind pose) that one places
        // it; otherwise each vertex is skinned by its JOINTS_0/WEIGHTS_0 at the rest pose.
        std::vector<Eigen::Matrix4d> skinning; // per joint of the skin, when they disagree
        if (node.skin >= 0 && node.skin < static_cast<int>(model.skins.size())) {
            const auto& skin = model.skins[static_cast<std::size_t>(node.skin)];
            std::vector<Eigen::Matrix4d> ibm;
            if (skin.inverseBindMatrices >= 0) ibm = doc.read_matrices(skin.inverseBindMatrices);
            std::vector<Eigen::Matrix4d> S;
            for (std::size_t j = 0; j < skin.joints.size(); ++j) {
                const int jn = skin.joints[j];
                const bool reached =
                    jn >= 0 && jn < static_cast<int>(n_nodes) && nodes.reached[static_cast<std::size_t>(jn)];
                S.push_back(reached ? Eigen::Matrix4d(nodes.world[static_cast<std::size_t>(jn)] *
                                                      (j < ibm.size() ? ibm[j] : Eigen::Matrix4d::Identity()))
                                    : M);
            }
            if (!S.empty() && skin.joints[0] >= 0 && skin.joints[0] < static_cast<int>(n_nodes) &&
                nodes.reached[static_cast<std::size_t>(skin.joints[0])]) {
                const double scale = 1.0 + S[0].cwiseAbs().maxCoeff();
                const bool agree = std::all_of(S.begin(), S.end(), [&](const Eigen::Matrix4d& m) {
                    return m.allFinite() && (m - S[0]).cwiseAbs().maxCoeff() <= 1e-5 * scale;
                });
                M = S[0];
                if (!agree) skinning = std::move(S);
            }
        }
        const Eigen::Matrix3d L = M.topLeftCorner<3, 3>();
        const Eigen::Matrix3d NM = L.determinant() != 0 ? Eigen::Matrix3d(L.inverse().transpose()) : L;
        const bool flip = L.determinant() < 0;
        for (const auto& prim : model.meshes[static_cast<std::size_t>(node.mesh)].primitives) {
            const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
            if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
                mode != TINYGLTF_MODE_TRIANGLE_FAN)
                continue; // points and lines carry no surface
            auto pos_it = prim.attributes.find("POSITION");
            if (pos_it == prim.attributes.end()) continue;
            const auto pos = doc.read(pos_it->second, 3);
            const std::size_t nv = pos.size() / 3;
            const auto nit = prim.attributes.find("NORMAL");
            const auto tit = prim.attributes.find("TEXCOORD_0");
            // Primitives that read the same vertex accessors, placed alike, share their
            // vertices (a rigged file's materials and its ground node: docs/gltf.md), so that
            // the file's vertex buffer comes back once, in its order.
            const std::array<int, 3> key{pos_it->second, nit == prim.attributes.end() ? -1 : nit->second,
                                         tit == prim.attributes.end() ? -1 : tit->second};
            std::vector<Vec3> placed(nv);
            std::vector<Eigen::Matrix3d> vertex_normal_matrix; // skinned vertices' own
            std::vector<double> joints, weights;
            if (!skinning.empty()) {
                const auto jit = prim.attributes.find("JOINTS_0"), wit = prim.attributes.find("WEIGHTS_0");
                if (jit != prim.attributes.end() && wit != prim.attributes.end()) {
                    joints = doc.read(jit->second, 4);
                    weights = doc.read(wit->second, 4);
                    if (joints.size() != 4 * nv || weights.size() != 4 * nv) joints.clear(), weights.clear();
                }
            }
            double extent = 0.0;
            for (std::size_t i = 0; i < nv; ++i) {
                const Eigen::Vector4d p(pos[3 * i], pos[3 * i + 1], pos[3 * i + 2], 1.0);
                Eigen::Matrix4d B = Eigen::Matrix4d::Zero();
                double sum = 0.0;
                for (std::size_t k = 0; k < 4 && !joints.empty(); ++k) {
                    const double w = weights[4 * i + k], j = joints[4 * i + k];
                    if (!(w > 0.0) || !(j >= 0.0) || j >= static_cast<double>(skinning.size())) continue;
                    B += w * skinning[static_cast<std::size_t>(j)];
                    sum += w;
                }
                if (sum > 0.0) {
                    B /= sum;
                    placed[i] = (B * p).head<3>();
                    if (vertex_normal_matrix.empty()) vertex_normal_matrix.assign(nv, NM);
                    const Eigen::Matrix3d BL = B.topLeftCorner<3, 3>();
                    if (BL.determinant() != 0) vertex_normal_matrix[i] = BL.inverse().transpose();
                } else {
                    placed[i] = (M * p).head<3>();
                }
                extent = std::max(extent, placed[i].cwiseAbs().maxCoeff());
            }
            // Only the accessors' first placement is compared: instances placed elsewhere
            // stay linear in their number.
            int base = -1;
            const auto first = shared_vertices.find(key);
            if (first != shared_vertices.end()) {
                bool same = true;
                for (std::size_t i = 0; i < nv && same; ++i)
                    same = (P[static_cast<std::size_t>(first->second) + i] - placed[i]).cwiseAbs().maxCoeff() <=
                           1e-6 * (1.0 + extent);
                if (same) base = first->second;
            }
            if (base < 0) { // new vertices, with their normals and UVs
                base = static_cast<int>(P.size());
                shared_vertices.emplace(key, base); // keeps the first
                P.insert(P.end(), placed.begin(), placed.end());
                if (nit != prim.attributes.end()) {
                    const auto nrm = doc.read(nit->second, 3);
                    if (nrm.size() != pos.size()) fail(path, "NORMAL count differs from POSITION count");
                    for (std::size_t i = 0; i < nv; ++i) {
                        const Eigen::Matrix3d& nm = vertex_normal_matrix.empty() ? NM : vertex_normal_matrix[i];
                        Vec3 v = nm * Vec3(nrm[3 * i], nrm[3 * i + 1], nrm[3 * i + 2]);
                        const double len = v.norm();
                        N.push_back(len > 0 ? Vec3(v / len) : v);
                    }
                    any_normal = true;
                } else {
                    all_normal = false;
                    N.resize(P.size(), Vec3::Zero());
                }
                if (tit != prim.attributes.end()) {
                    const auto uv = doc.read(tit->second, 2);
                    if (uv.size() != 2 * nv) fail(path, "TEXCOORD_0 count differs from POSITION count");
                    for (std::size_t i = 0; i < nv; ++i) T.emplace_back(uv[2 * i], uv[2 * i + 1]);
                    any_uv = true;
                } else {
                    all_uv = false;
                    T.resize(P.size(), Eigen::Vector2d::Zero());
                }
            }
            const std::vector<std::size_t> idx = doc.corners(prim, nv);
            auto add = [&](std::size_t a, std::size_t b, std::size_t c) {
                if (options.max_triangles && tris.size() >= options.max_triangles)
                    fail(path, "more than " + std::to_string(options.max_triangles) + " triangles (limit)");
                std::array<int, 3> t{base + static_cast<int>(a), base + static_cast<int>(b),
                                     base + static_cast<int>(c)};
                if (flip) std::swap(t[1], t[2]);
                tris.push_back(t);
                tri_mat.push_back(
                    prim.material >= 0 && prim.material < static_cast<int>(mesh.materials.size()) ? prim.material : -1);
            };
            if (mode == TINYGLTF_MODE_TRIANGLES) {
                for (std::size_t i = 0; i + 2 < idx.size(); i += 3) add(idx[i], idx[i + 1], idx[i + 2]);
            } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
                for (std::size_t i = 0; i + 2 < idx.size(); ++i)
                    if (i % 2 == 0)
                        add(idx[i], idx[i + 1], idx[i + 2]);
                    else
                        add(idx[i + 1], idx[i], idx[i + 2]);
            } else {
                for (std::size_t i = 1; i + 1 < idx.size(); ++i) add(idx[0], idx[i], idx[i + 1]);
            }
        }
    }
    if (tris.empty()) fail(path, "no triangles in the default scene");
    gltf_skeleton(doc, nodes, mesh);
    const auto nv = static_cast<Eigen::Index>(P.size());
    mesh.V.resize(nv, 3);
    for (Eigen::Index i = 0; i < nv; ++i) mesh.V.row(i) = P[static_cast<std::size_t>(i)].transpose();
    mesh.F.resize(static_cast<Eigen::Index>(tris.size()), 3);
    for (std::size_t f = 0; f < tris.size(); ++f)
        for (int k = 0; k < 3; ++k) mesh.F(static_cast<Eigen::Index>(f), k) = tris[f][k];
    if (any_normal && all_normal) {
        mesh.N.resize(nv, 3);
        for (Eigen::Index i = 0; i < nv; ++i) mesh.N.row(i) = N[static_cast<std::size_t>(i)].transpose();
    }
    if (any_uv) {
        (void)all_uv; // vertices of primitives without UVs get (0, 0)
        mesh.UV.resize(nv, 2);
        for (Eigen::Index i = 0; i < nv; ++i) mesh.UV.row(i) = T[static_cast<std::size_t>(i)].transpose();
    }
    const bool any_material = std::any_of(tri_mat.begin(), tri_mat.end(), [](int m) { return m >= 0; });
    if (any_material) {
        set_face_materials(tri_mat, mesh);
    } else {
        mesh.materials.clear();
    }
    return mesh;
}

void validate(const std::string& path, const Mesh& mesh) {
    if (mesh.F.rows() == 0) fail(path, "mesh has no faces");
    if (mesh.V.rows() == 0) fail(path, "mesh has no vertices");
    for (Eigen::Index i = 0; i < mesh.V.rows(); ++i)
        for (int k = 0; k < 3; ++k)
            if (!std::isfinite(mesh.V(i, k))) {
                fail(path, "vertex " + std::to_string(i) + " has a non-finite coordinate (" +
                               (std::isnan(mesh.V(i, k)) ? std::string("nan") : std::string("inf")) + ")");
            } else if (std::abs(mesh.V(i, k)) > kMaxCoordinate) {
                // After the file's own transforms (a node scaled by 1e38): the rig's positions
                // and matrices would not fit the 32-bit floats a glTF stores.
                char v[32];
                std::snprintf(v, sizeof v, "%g", mesh.V(i, k));
                fail(path, "vertex " + std::to_string(i) + " has a coordinate of " + v +
                               " (after the file's transforms), out of range (at most 1e30)");
            }
    const int nv = static_cast<int>(mesh.V.rows());
    for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
        for (int k = 0; k < 3; ++k)
            if (mesh.F(f, k) < 0 || mesh.F(f, k) >= nv)
                fail(path, "face " + std::to_string(f) + " refers to vertex " + std::to_string(mesh.F(f, k)) + " of " +
                               std::to_string(nv));
}

} // namespace

Mesh load_mesh(const std::string& path, const LoadOptions& options) {
    const std::string ext = lower_extension(path);
    if (std::find(mesh_extensions().begin(), mesh_extensions().end(), ext) == mesh_extensions().end()) {
        std::string list;
        for (const std::string& e : mesh_extensions()) list += (list.empty() ? "." : ", .") + e;
        fail(path, (ext.empty() ? std::string("no file extension") : "unknown extension '." + ext + "'") +
                       " (expected one of " + list + ")");
    }
    check_regular_file(path); // a device or FIFO is never handed to a reader
    const bool by_assimp =
        std::find(assimp_extensions().begin(), assimp_extensions().end(), ext) != assimp_extensions().end();
    Mesh mesh = by_assimp                         ? load_with_assimp(path, options)
                : (ext == "gltf" || ext == "glb") ? load_gltf(path, options)
                                                  : load_with_openmesh(path, ext, options);
    if (mesh.info.format.empty()) {
        static const std::map<std::string, std::string> names{
            {"obj", "OBJ"}, {"off", "OFF"}, {"ply", "PLY"}, {"stl", "STL"}, {"gltf", "glTF"}, {"glb", "glTF (binary)"}};
        mesh.info.format = names.at(ext);
        if (ext == "gltf" || ext == "glb") mesh.info.to_metres = 1.0; // glTF is in metres, +Y up by definition
        if (ext == "gltf" || ext == "glb") mesh.info.up = "+Y";
    }
    validate(path, mesh);
    if (mesh.N.rows() != 0 && !mesh.N.allFinite()) mesh.N.resize(0, 3);
    if (mesh.UV.rows() != 0 && !mesh.UV.allFinite()) mesh.UV.resize(0, 2);
    return mesh;
}

} // namespace autorig
