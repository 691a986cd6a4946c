#include "test_util.h"

#include "autorig/core/errors.h"
#include "autorig/io/mesh_io.h"
#include "autorig/prep/repair.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <sstream>

using namespace autorig;
using autorig::test::data;
using autorig::test::require_shared;
using autorig::test::shared_data;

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
    for (const char* name :
         {"shape.off", "shape.ply", "shape_binary.ply", "shape.stl", "shape_ascii.stl", "shape.gltf", "shape.glb"}) {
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
    if (!require_shared("characters")) return;
    // The artist file and the OBJ derived from it hold the same bind-pose vertices.
    const Mesh glb = load_mesh(shared_data("characters/cesiumman.orig.glb"));
    const Mesh obj = load_mesh(shared_data("characters/cesiumman.obj"));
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

namespace {

// The two readers must agree bit for bit: positions, faces, and normals and UVs where
// every vertex has them.
void require_same_mesh(const Mesh& a, const Mesh& b) {
    REQUIRE(a.V.rows() == b.V.rows());
    CHECK((a.V.array() == b.V.array()).all());
    REQUIRE(a.F.rows() == b.F.rows());
    CHECK((a.F.array() == b.F.array()).all());
    REQUIRE(a.N.rows() == b.N.rows());
    if (a.N.rows() != 0) CHECK((a.N.array() == b.N.array()).all());
    REQUIRE(a.UV.rows() == b.UV.rows());
    if (a.UV.rows() != 0) CHECK((a.UV.array() == b.UV.array()).all());
}

LoadOptions openmesh_reader() {
    LoadOptions o;
    o.openmesh_obj = true;
    return o;
}

} // namespace

TEST_CASE("OBJ: autorig's reader gives exactly OpenMesh's mesh, on real files and on OBJ's corner cases") {
    if (!require_shared("characters") || !require_shared("pinocchio") || !require_shared("anim")) return;
    std::vector<std::string> files = {data("formats/shape.obj"), shared_data("anim/cragl-cube/cube.obj")};
    for (const char* name : {"brainstem", "cesiumman", "fox", "riggedfigure"})
        files.push_back(shared_data(std::string("characters/") + name + ".obj"));
    for (const char* name : {"anime_female", "cheb", "human_half_male", "test"})
        files.push_back(shared_data(std::string("pinocchio/meshes/") + name + ".obj"));
    // Negative and relative indices, v//vn, mixed 2D/3D texture coordinates (OpenMesh indexes
    // its 3D list separately), repeated corners, two-corner faces, attributes out of range,
    // colours after positions, CRLF, tabs, comments, ignored keywords, no final newline,
    // attributes set again by a later face, scientific notation.
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"neg", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf -4 -3 -2 -1\n"},
        {"vn", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvn 0 0 -1\nf 1//1 2//2 3//1\n"},
        {"vt", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n"},
        {"vt3d", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0 0.5\nvt 1 0\nvt 0 1 0.25\nvn 0 0 1\nf 1/1/1 2/2/1 3/3/1\n"},
        {"crlf", "v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nv 1 1 0\r\nf 1 2 3\r\nf 2 4 3\r\n"},
        {"misc", "# c\n  v\t0 0 0  \nv 1 0 0 # x\no a\ng b\ns 1\nusemtl m\nmtllib none.mtl\nv 0 1 0\n\nf 1 2 3\n"},
        {"colors", "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nf 1 2 3\n"},
        {"dup", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 2 3\nf 1 1 2\nf 2 4 3 4\n"},
        {"two", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\nf 1 2 3\n"},
        {"sci", "v 1e-3 2.5E+2 -3.\nv .5 +1 -0\nv 0.0 1.0e0 0\nf 1 2 3\n"},
        {"oob_attr", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.5 0.5\nvn 0 0 1\nf 1/5/7 2/1/1 3/1/1\n"},
        {"slash", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/ 2/ 3/\n"},
        {"plus", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf +1 +2 +3\n"},
        {"negvt", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/-3 2/-2 3/-1\n"},
        {"vt_after", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nvt 0 0\nvt 1 1\nvt 0 1\nf 3/1 2/2 1/3\n"},
        {"nonl", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3"},
        {"keywords", "v 0 0 0\nv 1 0 0\nv 0 1 0\nF 1 2 3\nf 1 2 3\nfo 1 2 3\n"},
        {"precision", "v 0.1234567890123456789 0.3 0.7\nv 1e29 0 0\nv 0 1 0\nf 1 2 3\n"},
        {"vn_again", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 1 0 0\nvn 0 1 0\nf 1//1 2//1 3//1\nf 1//2 3//2 2//2\n"},
        // Handed to OpenMesh: a four-field corner, a lone CR, a bad normal, a vertical tab.
        {"fourfield", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1/1/1 2 3\n"},
        {"lone_cr", "v 0 0 0\nv 1 0 0\nv 0 1 0\rv 1 1 1\nf 1 2 3\n"},
        {"vn_bad", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 abc\nf 1 2 3\n"},
        {"vtab", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0 \x0b\nf 1 2 3\n"},
    };
    for (const auto& [name, text] : cases) {
        const std::string path = autorig::test::out("obj_reader_" + name + ".obj");
        std::ofstream(path, std::ios::binary) << text;
        files.push_back(path);
    }
    for (const std::string& f : files) {
        INFO(f);
        require_same_mesh(load_mesh(f), load_mesh(f, openmesh_reader()));
    }
    // The UVs of "vt" flip to glTF's origin; the negative indices of "neg" make a quad.
    const Mesh vt = load_mesh(autorig::test::out("obj_reader_vt.obj"));
    REQUIRE(vt.UV.rows() == 3);
    CHECK(vt.UV(1, 0) == 1.0);
    CHECK(vt.UV(2, 1) == 0.0);
    CHECK(load_mesh(autorig::test::out("obj_reader_neg.obj")).F.rows() == 2);
    // Bad input still fails the same way, naming the file.
    for (const char* bad : {"garbage.obj", "inf.obj", "oob.obj", "obj_negative_index.obj", "obj_truncated.obj"}) {
        const std::string path = std::string(AUTORIG_TESTS_DIR) + "/bad-inputs/" + bad;
        std::string ours, theirs;
        try {
            load_mesh(path);
        } catch (const InputError& e) {
            ours = e.what();
        }
        try {
            load_mesh(path, openmesh_reader());
        } catch (const InputError& e) {
            theirs = e.what();
        }
        CHECK_FALSE(ours.empty());
        CHECK(ours == theirs);
    }
}

TEST_CASE("OBJ: autorig's reader is the one that runs (the whole load at least 1.5x faster than through OpenMesh's)") {
    // A 100k-triangle OBJ: grid of quads with normals and UVs.
    std::ostringstream text;
    const int n = 224;
    for (int i = 0; i <= n; ++i)
        for (int j = 0; j <= n; ++j)
            text << "v " << i * 0.01 << " " << j * 0.01 << " " << ((i * j) % 7) * 0.001 << "\n";
    for (int i = 0; i <= n; ++i)
        for (int j = 0; j <= n; ++j) text << "vt " << i / double(n) << " " << j / double(n) << "\n";
    text << "vn 0 0 1\n";
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            const int a = i * (n + 1) + j + 1, b = a + n + 1;
            text << "f " << a << "/" << a << "/1 " << b << "/" << b << "/1 " << b + 1 << "/" << b + 1 << "/1 " << a + 1
                 << "/" << a + 1 << "/1\n";
        }
    const std::string path = autorig::test::out("obj_reader_grid.obj");
    std::ofstream(path, std::ios::binary) << text.str();
    auto seconds = [&](const LoadOptions& o) {
        const auto t0 = std::chrono::steady_clock::now();
        const Mesh m = load_mesh(path, o);
        CHECK(m.F.rows() == 2 * n * n);
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    };
    // Fastest of three, interleaved (the machine's speed drifts).
    double ours = 1e9, theirs = 1e9;
    for (int r = 0; r < 3; ++r) {
        ours = std::min(ours, seconds(LoadOptions{}));
        theirs = std::min(theirs, seconds(openmesh_reader()));
    }
    INFO("autorig " << ours << " s, OpenMesh " << theirs << " s");
#if !defined(__SANITIZE_ADDRESS__)
    // Under a sanitizer our code is instrumented and OpenMesh's library is not: no ratio there.
    CHECK(ours * 1.5 < theirs); // a margin: reading the file, checks and arrays are shared
#endif
    require_same_mesh(load_mesh(path), load_mesh(path, openmesh_reader()));
}

TEST_CASE("OBJ materials: MTL colours, opacity and a map_Kd texture per usemtl, faces before any usemtl a default") {
    const std::string dir = autorig::test::out("obj_mtl");
    std::filesystem::create_directories(dir + "/tex");
    // A 2 x 1 uncompressed 24-bit TGA (BGR), re-encoded as PNG on reading.
    std::string tga(18, '\0');
    tga[2] = 2, tga[12] = 2, tga[14] = 1, tga[16] = 24;
    tga += std::string("\x00\x00\xff\x00\xff\x00", 6);
    std::ofstream(dir + "/tex/skin.tga", std::ios::binary) << tga;
    std::ofstream(dir + "/my mats.mtl")
        << "# two materials\n"
           "newmtl red coat\nKd 0.9 0.1 0.1\nd 0.5\n"
           "newmtl skin\nKd 0.2 0.4 0.6\nTr 0.25\nmap_Kd -s 1 1 1 -clamp on C:\\art\\tex\\skin.tga\n";
    std::ofstream(dir + "/box.obj") << "mtllib my mats.mtl\n"
                                       "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                                       "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                                       "f 1/1 2/2 3/3\n"
                                       "usemtl skin\nf 1/1 3/3 4/4\n"
                                       "usemtl red coat\nf 1/1 2/2 4/4\n"
                                       "usemtl nowhere\nf 2/2 3/3 4/4\n";
    const Mesh m = load_mesh(dir + "/box.obj");
    REQUIRE(m.F.rows() == 4);
    REQUIRE(m.face_material.size() == 4);
    auto material_of = [&](int f) { return m.materials[static_cast<std::size_t>(m.face_material[f])]; };
    CHECK(material_of(0).name == "default");
    CHECK(material_of(1).name == "skin");
    CHECK(material_of(1).base_color.isApprox(Eigen::Vector4d(0.2, 0.4, 0.6, 0.75)));
    CHECK(material_of(1).base_color_mime == "image/png"); // C:\art\tex\skin.tga found as tex/skin.tga
    CHECK(material_of(2).name == "red coat");
    CHECK(material_of(2).base_color.isApprox(Eigen::Vector4d(0.9, 0.1, 0.1, 0.5)));
    CHECK(material_of(2).base_color_image.empty());
    CHECK(material_of(3).name == "nowhere");
    CHECK(material_of(3).base_color.isApprox(Eigen::Vector4d(1, 1, 1, 1)));
    bool noted = false;
    for (const std::string& n : m.info.notes)
        noted = noted || n.find("'nowhere' is in no material library") != std::string::npos;
    CHECK(noted);
}
