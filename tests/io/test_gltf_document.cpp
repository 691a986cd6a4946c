// The glTF reader shared by load_mesh, load_rigged_gltf and load_animated_gltf, on small
// files written here: strided and normalized accessors, node hierarchies, refusals.
#include "test_util.h"

#include "autorig/core/errors.h"
#include "autorig/io/gltf_document.h"
#include "autorig/io/mesh_io.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <functional>

using namespace autorig;
using nlohmann::json;

namespace {

std::string base64(const std::string& bytes) {
    static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    for (std::size_t i = 0; i < bytes.size(); i += 3) {
        const std::size_t n = std::min<std::size_t>(3, bytes.size() - i);
        std::uint32_t v = 0;
        for (std::size_t k2 = 0; k2 < 3; ++k2) v = v << 8 | (k2 < n ? static_cast<unsigned char>(bytes[i + k2]) : 0u);
        for (std::size_t c = 0; c < 4; ++c) out += c <= n ? k[(v >> (18 - 6 * c)) & 63] : '=';
    }
    return out;
}

template <class T>
void put(std::string& buf, std::initializer_list<T> values) {
    for (T v : values) buf.append(reinterpret_cast<const char*>(&v), sizeof(T));
}

// A glTF with `buffer` embedded as its one buffer; `doc` holds everything else.
std::string write_gltf(const std::string& name, json doc, const std::string& buffer) {
    doc["asset"] = {{"version", "2.0"}};
    doc["buffers"] = json::array(
        {{{"byteLength", buffer.size()}, {"uri", "data:application/octet-stream;base64," + base64(buffer)}}});
    const std::string path = autorig::test::out("gltf_document_" + name + ".gltf");
    std::ofstream(path, std::ios::binary) << doc.dump();
    return path;
}

std::string error_of(const std::function<void()>& f) {
    try {
        f();
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

} // namespace

TEST_CASE("gltf_document: interleaved attributes are read at their byte stride") {
    // Two vertices of position (3 floats) + a 4-byte pad + uv (2 floats): 24-byte stride.
    std::string buf;
    put<float>(buf, {1, 2, 3});
    put<std::uint32_t>(buf, {0xDEADBEEF});
    put<float>(buf, {0.25f, 0.5f});
    put<float>(buf, {4, 5, 6});
    put<std::uint32_t>(buf, {0xDEADBEEF});
    put<float>(buf, {0.75f, 1.0f});
    json doc;
    doc["bufferViews"] = json::array({{{"buffer", 0}, {"byteLength", 48}, {"byteStride", 24}}});
    doc["accessors"] = json::array({
        {{"bufferView", 0}, {"componentType", 5126}, {"count", 2}, {"type", "VEC3"}},
        {{"bufferView", 0}, {"byteOffset", 16}, {"componentType", 5126}, {"count", 2}, {"type", "VEC2"}},
    });
    const GltfDocument d(write_gltf("stride", doc, buf), GltfFileAccess::None);
    CHECK(d.read(0, 3) == std::vector<double>{1, 2, 3, 4, 5, 6});
    CHECK(d.read(1, 2) == std::vector<double>{0.25, 0.5, 0.75, 1.0});
    // Asked for the wrong shape, or a stride below the element size: refused, not misread.
    CHECK_THAT(error_of([&] { d.read(1, 3); }), Catch::Contains("accessor 1 has 2 components, expected 3"));
    doc["bufferViews"][0]["byteStride"] = 8;
    const GltfDocument narrow(write_gltf("narrow_stride", doc, buf), GltfFileAccess::None);
    CHECK_THAT(error_of([&] { narrow.read(0, 3); }), Catch::Contains("less than its element size 12"));
    // The last element's end must lie inside the view, with the stride counted.
    doc["bufferViews"][0]["byteStride"] = 24;
    doc["accessors"][1]["count"] = 3;
    const GltfDocument past(write_gltf("stride_past", doc, buf), GltfFileAccess::None);
    CHECK_THAT(error_of([&] { past.read(1, 2); }), Catch::Contains("reaches past the end of its buffer"));
}

TEST_CASE("gltf_document: normalized integers map to [0, 1] and [-1, 1], plain integers stay integers") {
    std::string buf;
    put<std::uint8_t>(buf, {0, 51, 255, 0});            // UNSIGNED_BYTE, 4 (one VEC4)
    put<std::int16_t>(buf, {-32768, -32767, 32767, 0}); // SHORT, 4
    put<std::uint16_t>(buf, {0, 65535, 7, 1});          // UNSIGNED_SHORT, 4
    json doc;
    doc["bufferViews"] = json::array({{{"buffer", 0}, {"byteLength", 4}},
                                      {{"buffer", 0}, {"byteOffset", 4}, {"byteLength", 8}},
                                      {{"buffer", 0}, {"byteOffset", 12}, {"byteLength", 8}}});
    doc["accessors"] = json::array({
        {{"bufferView", 0}, {"componentType", 5121}, {"normalized", true}, {"count", 1}, {"type", "VEC4"}},
        {{"bufferView", 1}, {"componentType", 5122}, {"normalized", true}, {"count", 1}, {"type", "VEC4"}},
        {{"bufferView", 2}, {"componentType", 5123}, {"normalized", true}, {"count", 1}, {"type", "VEC4"}},
        {{"bufferView", 2}, {"componentType", 5123}, {"count", 1}, {"type", "VEC4"}},
        {{"bufferView", 0}, {"componentType", 5121}, {"count", 1}, {"type", "VEC4"}},
    });
    const GltfDocument d(write_gltf("normalized", doc, buf), GltfFileAccess::None);
    const auto ub = d.read(0, 4);
    CHECK(ub[0] == 0.0);
    CHECK(ub[1] == Approx(0.2));
    CHECK(ub[2] == 1.0);
    const auto s = d.read(1, 4);
    CHECK(s[0] == -1.0); // -32768 clamps: both ends of the range are exact
    CHECK(s[1] == -1.0);
    CHECK(s[2] == 1.0);
    const auto us = d.read(2, 4);
    CHECK(us[1] == 1.0);
    CHECK(us[2] == Approx(7.0 / 65535.0));
    CHECK(d.read(3, 4) == std::vector<double>{0, 65535, 7, 1});
    CHECK(d.read(4, 4) == std::vector<double>{0, 51, 255, 0});
}

TEST_CASE("gltf_document: indices must be unsigned integers inside the primitive") {
    std::string buf;
    put<float>(buf, {0, 0, 0, 1, 0, 0, 0, 1, 0}); // 3 positions
    put<float>(buf, {0, 1, 2});                   // float "indices"
    put<std::uint16_t>(buf, {0, 1, 3, 0});        // index 3 of 3 vertices, then padding
    json doc;
    doc["bufferViews"] = json::array({{{"buffer", 0}, {"byteLength", 36}},
                                      {{"buffer", 0}, {"byteOffset", 36}, {"byteLength", 12}},
                                      {{"buffer", 0}, {"byteOffset", 48}, {"byteLength", 6}}});
    doc["accessors"] = json::array({
        {{"bufferView", 0}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}},
        {{"bufferView", 1}, {"componentType", 5126}, {"count", 3}, {"type", "SCALAR"}},
        {{"bufferView", 2}, {"componentType", 5123}, {"count", 3}, {"type", "SCALAR"}},
    });
    const GltfDocument d(write_gltf("indices", doc, buf), GltfFileAccess::None);
    tinygltf::Primitive prim;
    CHECK(d.corners(prim, 3) == std::vector<std::size_t>{0, 1, 2}); // no indices: in order
    prim.indices = 1;
    CHECK_THAT(error_of([&] { d.corners(prim, 3); }), Catch::Contains("indices must be unsigned integers"));
    prim.indices = 2;
    CHECK_THAT(error_of([&] { d.corners(prim, 3); }),
               Catch::Contains("index 3 out of range (primitive has 3 vertices)"));
    CHECK(d.corners(prim, 4) == std::vector<std::size_t>{0, 1, 3});
}

TEST_CASE("gltf_document: world matrices compose parent before child, and load_mesh places vertices by them") {
    std::string buf;
    put<float>(buf, {1, 0, 0, 0, 1, 0, 0, 0, 1});
    json doc;
    doc["bufferViews"] = json::array({{{"buffer", 0}, {"byteLength", 36}}});
    doc["accessors"] = json::array({{{"bufferView", 0}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}}});
    doc["meshes"] = json::array({{{"primitives", json::array({{{"attributes", {{"POSITION", 0}}}}})}}});
    // Parent: translation (1, 2, 3). Child: uniform scale 2, then 90 degrees about +z.
    const double h = std::sqrt(0.5);
    doc["nodes"] = json::array({{{"translation", {1, 2, 3}}, {"children", {1}}},
                                {{"rotation", {0, 0, h, h}}, {"scale", {2, 2, 2}}, {"mesh", 0}}});
    doc["scenes"] = json::array({{{"nodes", {0}}}});
    doc["scene"] = 0;
    const std::string path = write_gltf("hierarchy", doc, buf);
    const GltfDocument d(path, GltfFileAccess::None);
    const GltfNodes nodes = d.walk(d.scene_roots());
    CHECK(nodes.order == std::vector<int>{0, 1});
    // (1, 0, 0) scaled to (2, 0, 0), turned to (0, 2, 0), moved to (1, 4, 3).
    const Eigen::Vector4d p = nodes.world[1] * Eigen::Vector4d(1, 0, 0, 1);
    CHECK((p.head<3>() - Vec3(1, 4, 3)).norm() < 1e-12);
    const Mesh m = load_mesh(path);
    REQUIRE(m.V.rows() == 3);
    CHECK((m.V.row(0) - Eigen::RowVector3d(1, 4, 3)).norm() < 1e-6);
    CHECK((m.V.row(1) - Eigen::RowVector3d(-1, 2, 3)).norm() < 1e-6);
    CHECK((m.V.row(2) - Eigen::RowVector3d(1, 2, 5)).norm() < 1e-6);

    // A node with two parents, and a cycle, are refused by both node views.
    doc["nodes"][1]["children"] = {0};
    const GltfDocument cyc(write_gltf("hierarchy_cycle", doc, buf), GltfFileAccess::None);
    CHECK_THAT(error_of([&] { cyc.walk(cyc.scene_roots()); }), Catch::Contains("cycle"));
    doc["nodes"][1].erase("children");
    doc["nodes"].push_back({{"children", {1}}});
    const GltfDocument shared(write_gltf("hierarchy_shared", doc, buf), GltfFileAccess::None);
    CHECK_THAT(error_of([&] { shared.node_parents(); }), Catch::Contains("invalid node hierarchy"));
    CHECK_THAT(error_of([&] { shared.walk({0, 2}); }), Catch::Contains("shared node (node 1)"));
}

TEST_CASE("gltf_document: matrices are column-major, sparse and non-glTF component types are refused") {
    std::string buf;
    put<float>(buf, {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 5, 6, 7, 1});
    json doc;
    doc["bufferViews"] = json::array({{{"buffer", 0}, {"byteLength", 64}}});
    doc["accessors"] = json::array({
        {{"bufferView", 0}, {"componentType", 5126}, {"count", 1}, {"type", "MAT4"}},
        {{"bufferView", 0},
         {"componentType", 5126},
         {"count", 1},
         {"type", "SCALAR"},
         {"sparse",
          {{"count", 1}, {"indices", {{"bufferView", 0}, {"componentType", 5125}}}, {"values", {{"bufferView", 0}}}}}},
        {{"bufferView", 0}, {"componentType", 5124}, {"count", 4}, {"type", "SCALAR"}},
        {{"componentType", 5126}, {"count", 2}, {"type", "VEC3"}},
    });
    const GltfDocument d(write_gltf("matrices", doc, buf), GltfFileAccess::None);
    const auto m = d.read_matrices(0);
    REQUIRE(m.size() == 1);
    CHECK(m[0].col(3) == Eigen::Vector4d(5, 6, 7, 1));
    CHECK(m[0].topLeftCorner<3, 3>() == Eigen::Matrix3d::Identity());
    CHECK_THAT(error_of([&] { d.read(1, 1); }), Catch::Contains("sparse accessors are not supported"));
    CHECK_THAT(error_of([&] { d.read(2, 1); }), Catch::Contains("unsupported component type"));
    CHECK(d.read(3, 3) == std::vector<double>(6, 0.0)); // no bufferView: zeros
    CHECK_THAT(error_of([&] { d.read(7, 1); }), Catch::Contains("accessor 7 does not exist"));
}

TEST_CASE("gltf_document: external buffers by access policy, and a .glb must be GLB") {
    std::string buf;
    put<float>(buf, {0, 0, 0, 1, 0, 0, 0, 1, 0});
    std::ofstream(autorig::test::out("gltf_document_external.bin"), std::ios::binary) << buf;
    json doc;
    doc["asset"] = {{"version", "2.0"}};
    doc["buffers"] = json::array({{{"byteLength", 36}, {"uri", "gltf_document_external.bin"}}});
    doc["bufferViews"] = json::array({{{"buffer", 0}, {"byteLength", 36}}});
    doc["accessors"] = json::array({{{"bufferView", 0}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}}});
    const std::string path = autorig::test::out("gltf_document_external.gltf");
    std::ofstream(path, std::ios::binary) << doc.dump();
    CHECK(GltfDocument(path, GltfFileAccess::InputFolder).read(0, 3)[3] == 1.0);
    CHECK_THAT(error_of([&] { const GltfDocument self_contained(path, GltfFileAccess::None); }),
               Catch::Contains("not found"));

    // JSON in a .glb: named as binary, so it must be one.
    const std::string glb = autorig::test::out("gltf_document_json.glb");
    std::ofstream(glb, std::ios::binary) << doc.dump();
    CHECK_THAT(error_of([&] { const GltfDocument binary(glb, GltfFileAccess::InputFolder); }),
               Catch::Contains("not a GLB file"));
}
