#include "test_util.h"

#include "autorig/errors.h"
#include "autorig/mesh_io.h"
#include "autorig/repair.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <fstream>

using namespace autorig;
using autorig::test::data;

namespace {

// Sorted vertex positions and sorted faces as position triples: equal for the same
// geometry whatever the vertex order or duplication of the file format.
std::vector<std::array<double, 9>> face_geometry(const RepairedMesh& m) {
    std::vector<std::array<double, 9>> out;
    for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
        std::array<std::array<double, 3>, 3> c;
        for (int k = 0; k < 3; ++k)
            for (int d = 0; d < 3; ++d) c[k][d] = m.V(m.F(f, k), d);
        // rotate so the smallest corner comes first (keeps orientation)
        const auto first = std::min_element(c.begin(), c.end()) - c.begin();
        std::array<double, 9> g;
        for (int k = 0; k < 3; ++k)
            for (int d = 0; d < 3; ++d) g[k * 3 + d] = c[(first + k) % 3][d];
        out.push_back(g);
    }
    std::sort(out.begin(), out.end());
    return out;
}

} // namespace

TEST_CASE("every format loads the same small mesh to the same geometry") {
    const RepairedMesh ref = repair(load_mesh(data("formats/shape.obj")));
    REQUIRE(ref.F.rows() == 12);
    REQUIRE(ref.report.closed);
    const auto g_ref = face_geometry(ref);
    for (const char* name : {"shape.off", "shape.ply", "shape_binary.ply", "shape.stl", "shape_ascii.stl",
                             "shape.gltf", "shape.glb"}) {
        INFO(name);
        const Mesh m = load_mesh(data(std::string("formats/") + name));
        const RepairedMesh r = repair(m);
        CHECK(r.V.rows() == 8);
        CHECK(r.report.closed);
        const auto g = face_geometry(r);
        REQUIRE(g.size() == g_ref.size());
        for (std::size_t i = 0; i < g.size(); ++i)
            for (int k = 0; k < 9; ++k) CHECK(g[i][k] == Approx(g_ref[i][k]).margin(1e-6));
        CHECK(r.report.volume == Approx(ref.report.volume).epsilon(1e-6));
    }
}

TEST_CASE("glTF input applies node transforms and keeps UVs, normals and materials") {
    // The artist file and the OBJ derived from it hold the same bind-pose vertices.
    const Mesh glb = load_mesh(data("characters/cesiumman.orig.glb"));
    const Mesh obj = load_mesh(data("characters/cesiumman.obj"));
    REQUIRE(glb.V.rows() == obj.V.rows());
    REQUIRE(glb.F.rows() == obj.F.rows());
    CHECK((glb.V - obj.V).cwiseAbs().maxCoeff() < 1e-4);
    CHECK(glb.UV.rows() == glb.V.rows());
    CHECK(glb.N.rows() == glb.V.rows());
    REQUIRE(glb.materials.size() == 1);
    CHECK_FALSE(glb.materials[0].base_color_image.empty());
    CHECK(glb.face_material.size() == glb.F.rows());
    // Normals are unit length after the node transform.
    for (Eigen::Index i = 0; i < glb.N.rows(); i += 97) CHECK(glb.N.row(i).norm() == Approx(1.0).margin(1e-5));
}

TEST_CASE("unknown extension and unreadable content throw InputError naming the file") {
    CHECK_THROWS_AS(load_mesh(data("formats/LICENSE-NOTE.txt")), InputError);
    try {
        load_mesh(std::string(AUTORIG_TESTS_DIR) + "/bad-inputs/garbage.ply");
        FAIL("no exception");
    } catch (const InputError& e) {
        CHECK(std::string(e.what()).find("garbage.ply") != std::string::npos);
    }
    CHECK_THROWS_AS(load_mesh(data("formats/does-not-exist.obj")), InputError);
}
