#include "test_util.h"

#include "autorig/io/mesh_io.h"
#include "autorig/prep/normalize.h"
#include "autorig/prep/repair.h"

#include <catch2/catch.hpp>

#include <fstream>
#include <nlohmann/json.hpp>

using namespace autorig;
using autorig::test::require_shared;
using autorig::test::shared_data;

namespace {
nlohmann::json manifest_item(const std::string& name) {
    std::ifstream in(shared_data("characters/manifest.json"));
    nlohmann::json j;
    in >> j;
    return j["items"][name];
}
} // namespace

TEST_CASE("welding and topology on the shared characters match the manifest") {
    if (!require_shared("characters")) return;
    // The manifest's figures were computed independently (welding by exact position).
    for (const char* name : {"cesiumman", "brainstem", "riggedfigure", "fox"}) {
        INFO(name);
        const auto item = manifest_item(name);
        const Mesh mesh = load_mesh(shared_data(std::string("characters/") + name + ".obj"));
        REQUIRE(mesh.V.rows() == item["vertices"].get<long>());
        REQUIRE(mesh.F.rows() == item["faces"].get<long>());
        const RepairedMesh r = repair(mesh);
        CHECK(static_cast<long>(r.V.rows()) == item["welded_vertices"].get<long>());
        CHECK(static_cast<long>(r.report.components) == item["components"].get<long>());
        CHECK(static_cast<long>(r.report.boundary_edges) == item["boundary_edges"].get<long>());
        CHECK(static_cast<long>(r.report.nonmanifold_edges) == item["nonmanifold_edges"].get<long>());
        CHECK(r.report.closed == item["watertight"].get<bool>());
        CHECK(r.report.volume == Approx(std::abs(item["signed_volume"].get<double>())).epsilon(1e-4));
        // Every input vertex maps to a repaired vertex at the same position.
        for (Eigen::Index v = 0; v < mesh.V.rows(); ++v) {
            const int rv = r.from_input[static_cast<std::size_t>(v)];
            REQUIRE(rv >= 0);
            REQUIRE((r.V.row(rv) - mesh.V.row(v)).norm() < 1e-9);
        }
        for (std::size_t i = 0; i < r.to_input.size(); ++i)
            REQUIRE(r.from_input[static_cast<std::size_t>(r.to_input[i])] == static_cast<int>(i));
    }
}

TEST_CASE("Fox: every triangle's vertices are split and welding joins them") {
    if (!require_shared("characters")) return;
    const Mesh mesh = load_mesh(shared_data("characters/fox.obj"));
    CHECK(mesh.V.rows() == 3 * mesh.F.rows());
    const RepairedMesh r = repair(mesh);
    CHECK(r.report.welded_vertices == static_cast<std::size_t>(mesh.V.rows() - r.V.rows()));
    CHECK(r.report.components == 1);
    CHECK(r.report.closed);
}

TEST_CASE("degenerate, duplicate and unreferenced elements are dropped, the rest kept") {
    Mesh m;
    m.V.resize(6, 3);
    m.V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 2, 2, 2, 1, 0, 0; // vertex 5 duplicates vertex 1; 4 unused
    m.F.resize(5, 3);
    m.F << 0, 1, 2, 0, 2, 3, 0, 3, 5, 2, 1, 0, 1, 5, 3; // face 3 repeats face 0; face 4 collapses after welding
    const RepairedMesh r = repair(m);
    CHECK(r.report.welded_vertices == 1);
    CHECK(r.report.duplicate_faces == 1);
    CHECK(r.report.degenerate_faces == 1);
    CHECK(r.report.unreferenced_vertices == 1);
    CHECK(r.F.rows() == 3);
    CHECK(r.V.rows() == 4);
    CHECK(r.from_input[4] == -1);
    CHECK(r.from_input[5] == r.from_input[1]);
    CHECK(r.report.boundary_edges == 3); // an open tetrahedron corner: three faces, three rim edges
    CHECK_FALSE(r.report.closed);
}

TEST_CASE("welding far from the origin and at huge scales gives the same topology as near it") {
    // The same welded tetrahedron corner as above, moved to georeferenced offsets and scaled
    // to CAD extremes: cell indices must not overflow (UBSan checks it in the sanitizer build).
    Mesh base;
    base.V.resize(6, 3);
    base.V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 2, 2, 2, 1, 0, 0;
    base.F.resize(5, 3);
    base.F << 0, 1, 2, 0, 2, 3, 0, 3, 5, 2, 1, 0, 1, 5, 3;
    const RepairedMesh ref = repair(base);
    for (const auto& [offset, scale] :
         {std::pair<double, double>{1e9, 1.0}, {-3e12, 1e3}, {1e18, 1e10}, {0.0, 1e39}, {1e300, 1e295}, {0.0, 1e-30}}) {
        INFO("offset " << offset << " scale " << scale);
        Mesh m = base;
        m.V = (base.V * scale).array() + offset;
        REQUIRE(m.V.allFinite());
        const RepairedMesh r = repair(m);
        CHECK(r.report.welded_vertices == ref.report.welded_vertices);
        CHECK(r.F.rows() == ref.F.rows());
        CHECK(r.V.rows() == ref.V.rows());
        CHECK(r.report.boundary_edges == ref.report.boundary_edges);
    }
}

TEST_CASE("normalization maps the bounding box into the unit box and back") {
    if (!require_shared("characters")) return;
    const RepairedMesh r = repair(load_mesh(shared_data("characters/fox.obj")));
    NormalizeOptions o;
    o.up = Axis::PosZ;
    o.forward = Axis::NegY;
    const Frame f = normalize(r.V, o);
    CHECK(f.rotation.determinant() == Approx(1.0));
    CHECK((f.rotation * Vec3(0, 0, 1) - Vec3(0, 1, 0)).norm() < 1e-12);
    CHECK((f.rotation * Vec3(0, -1, 0) - Vec3(0, 0, 1)).norm() < 1e-12);
    const Points U = f.to_unit(r.V);
    CHECK(U.minCoeff() >= -1e-12);
    CHECK(U.maxCoeff() <= 1 + 1e-12);
    CHECK((U.colwise().maxCoeff() - U.colwise().minCoeff()).maxCoeff() == Approx(1.0));
    for (Eigen::Index i = 0; i < r.V.rows(); i += 31)
        CHECK((f.to_input(U.row(i).transpose()) - r.V.row(i).transpose()).norm() < 1e-9);
}
