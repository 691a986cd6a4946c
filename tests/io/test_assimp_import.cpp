#include "test_util.h"

#include "autorig/core/errors.h"
#include "autorig/io/assimp_import.h"
#include "autorig/io/mesh_io.h"
#include "autorig/pipeline/pipeline.h"
#include "autorig/tools/eval.h"

#include <catch2/catch.hpp>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <sys/wait.h>
#include <tuple>
#include <unistd.h>

using namespace autorig;
using autorig::test::out;
using autorig::test::require_shared;
using autorig::test::shared_data;

namespace fs = std::filesystem;

namespace {

// Debian's assimp-testmodels package (installed by scripts/install-deps.sh).
const std::string kModels = "/usr/share/assimp/models";

bool require_models() {
    if (fs::is_directory(kModels)) return true;
    WARN("skipped: " << kModels << " not found (Debian's assimp-testmodels package)");
    return false;
}

void write(const std::string& path, const std::string& text) {
    fs::create_directories(fs::path(path).parent_path());
    std::ofstream(path, std::ios::binary) << text;
}

// A unit cube (corners 0..1) as an ASCII FBX 7.4 file, its model moved by (10, 20, 30) in file units.
std::string fbx_cube(double unit_cm, int up_axis) {
    return R"(; FBX 7.4.0 project file
FBXHeaderExtension:  {
	FBXHeaderVersion: 1003
	FBXVersion: 7400
}
GlobalSettings:  {
	Version: 1000
	Properties70:  {
		P: "UpAxis", "int", "Integer", "",)" +
           std::to_string(up_axis) + R"(
		P: "UpAxisSign", "int", "Integer", "",1
		P: "UnitScaleFactor", "double", "Number", "",)" +
           std::to_string(unit_cm) + R"(
	}
}
Objects:  {
	Geometry: 1000, "Geometry::Cube", "Mesh" {
		Vertices: *24 {
			a: 0,0,0,1,0,0,1,1,0,0,1,0,0,0,1,1,0,1,1,1,1,0,1,1
		}
		PolygonVertexIndex: *24 {
			a: 0,3,2,-2,4,5,6,-8,0,1,5,-5,1,2,6,-6,2,3,7,-7,3,0,4,-8
		}
		GeometryVersion: 124
	}
	Model: 2000, "Model::Cube", "Mesh" {
		Version: 232
		Properties70:  {
			P: "Lcl Translation", "Lcl Translation", "", "A",10,20,30
		}
	}
}
Connections:  {
	C: "OO",1000,2000
	C: "OO",2000,0
}
)";
}

// One triangle (file units) under a node moved by (1, 2, 3), in a COLLADA file with the
// given unit and up axis, its material red and textured with `image`.
std::string dae_triangle(double meter, const std::string& up, const std::string& image) {
    return R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="u" meter=")" +
           std::to_string(meter) + R"("/><up_axis>)" + up + R"(</up_axis></asset>
  <library_images><image id="img"><init_from>)" +
           image + R"(</init_from></image></library_images>
  <library_effects><effect id="fx"><profile_COMMON>
    <newparam sid="surf"><surface type="2D"><init_from>img</init_from></surface></newparam>
    <newparam sid="samp"><sampler2D><source>surf</source></sampler2D></newparam>
    <technique sid="common"><lambert><diffuse><texture texture="samp" texcoord="UV"/></diffuse></lambert></technique>
  </profile_COMMON></effect></library_effects>
  <library_materials><material id="red" name="red"><instance_effect url="#fx"/></material></library_materials>
  <library_geometries><geometry id="tri"><mesh>
    <source id="p"><float_array id="pa" count="9">0 0 0 4 0 0 0 5 0</float_array>
      <technique_common><accessor source="#pa" count="3" stride="3">
        <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
      </accessor></technique_common></source>
    <source id="t"><float_array id="ta" count="6">0 0 1 0 0 1</float_array>
      <technique_common><accessor source="#ta" count="3" stride="2">
        <param name="S" type="float"/><param name="T" type="float"/>
      </accessor></technique_common></source>
    <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
    <triangles count="1" material="m"><input semantic="VERTEX" source="#v" offset="0"/>
      <input semantic="TEXCOORD" source="#t" offset="1" set="0"/><p>0 0 1 1 2 2</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="s"><node id="n"><translate>1 2 3</translate>
    <instance_geometry url="#tri"><bind_material><technique_common>
      <instance_material symbol="m" target="#red"/></technique_common></bind_material></instance_geometry>
  </node></visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
)";
}

// A 3 x 2 uncompressed 24-bit TGA (not a format glTF takes).
std::string tga_3x2() {
    std::string t(18, '\0');
    t[2] = 2;                         // uncompressed true colour
    t[12] = 3, t[14] = 2, t[16] = 24; // width, height, bits per pixel
    for (int i = 0; i < 6; ++i) t += std::string{char(10 * i), char(100), char(200)};
    return t;
}

Vec3 lo(const Mesh& m) { return m.V.colwise().minCoeff().transpose(); }
Vec3 hi(const Mesh& m) { return m.V.colwise().maxCoeff().transpose(); }

bool has_note(const Mesh& m, const std::string& part) {
    for (const std::string& n : m.info.notes)
        if (n.find(part) != std::string::npos) return true;
    return false;
}

} // namespace

TEST_CASE("FBX: the file's unit becomes metres and its up axis +Y") {
    // centimetres (FBX's default unit), Z up: (x, y, z) cm -> (x, z, -y) / 100 m
    const std::string zup = out("assimp/cube_cm_zup.fbx");
    write(zup, fbx_cube(1.0, 2));
    const Mesh a = load_mesh(zup);
    CHECK(a.info.format == "FBX (ASCII)");
    CHECK(a.info.to_metres == Approx(0.01));
    CHECK(a.info.up == "+Z");
    CHECK(a.F.rows() == 12);
    CHECK((lo(a) - Vec3(0.10, 0.30, -0.21)).norm() < 1e-6);
    CHECK((hi(a) - Vec3(0.11, 0.31, -0.20)).norm() < 1e-6);
    CHECK(has_note(a, "turned from the file's +Z up"));

    // metres (UnitScaleFactor 100), Y up: unchanged
    const std::string m = out("assimp/cube_m_yup.fbx");
    write(m, fbx_cube(100.0, 1));
    const Mesh b = load_mesh(m);
    CHECK(b.info.to_metres == Approx(1.0));
    CHECK(b.info.up == "+Y");
    CHECK((lo(b) - Vec3(10, 20, 30)).norm() < 1e-5);
    CHECK((hi(b) - Vec3(11, 21, 31)).norm() < 1e-5);
    CHECK_FALSE(has_note(b, "turned"));

    // The winding stays outward: the cube's signed volume is positive both ways.
    for (const Mesh* mesh : {&a, &b}) {
        double vol = 0.0;
        for (Eigen::Index f = 0; f < mesh->F.rows(); ++f)
            vol += Vec3(mesh->V.row(mesh->F(f, 0)))
                       .dot(Vec3(mesh->V.row(mesh->F(f, 1))).cross(mesh->V.row(mesh->F(f, 2))));
        CHECK(vol > 0.0);
    }
}

TEST_CASE("COLLADA: <unit> and Z_UP applied, node transform kept, material and a TGA texture through as PNG") {
    const std::string dir = out("assimp/dae");
    write(dir + "/skin.tga", tga_3x2());
    write(dir + "/tri.dae", dae_triangle(0.01, "Z_UP", "skin.tga"));
    const Mesh m = load_mesh(dir + "/tri.dae");
    CHECK(m.info.format == "COLLADA");
    CHECK(m.info.to_metres == Approx(0.01));
    CHECK(m.info.up == "+Z");
    REQUIRE(m.V.rows() == 3);
    // (x, y, z) + (1, 2, 3) in cm, Z up  ->  (x, z, -y) in metres
    std::vector<Vec3> expect{{0.01, 0.03, -0.02}, {0.05, 0.03, -0.02}, {0.01, 0.03, -0.07}};
    for (const Vec3& e : expect) {
        double best = 1e9;
        for (Eigen::Index i = 0; i < m.V.rows(); ++i) best = std::min(best, (Vec3(m.V.row(i)) - e).norm());
        CHECK(best < 1e-6); // Assimp keeps single precision
    }
    REQUIRE(m.UV.rows() == 3);
    CHECK(m.UV.minCoeff() >= 0.0);
    REQUIRE(m.materials.size() == 1);
    REQUIRE(m.face_material.size() == 1);
    const Material& mat = m.materials[0];
    CHECK(mat.base_color_mime == "image/png");
    REQUIRE(mat.base_color_image.size() > 24);
    // PNG signature, then IHDR with the TGA's width and height
    CHECK(std::string(mat.base_color_image.begin() + 1, mat.base_color_image.begin() + 4) == "PNG");
    const auto be32 = [&](int at) {
        return (mat.base_color_image[at] << 24) | (mat.base_color_image[at + 1] << 16) |
               (mat.base_color_image[at + 2] << 8) | mat.base_color_image[at + 3];
    };
    CHECK(be32(16) == 3);
    CHECK(be32(20) == 2);
}

TEST_CASE("a texture outside the input's folder is left out unless external files are allowed") {
    const std::string dir = out("assimp/confined");
    write(dir + "/outside.tga", tga_3x2());
    write(dir + "/in/tri.dae", dae_triangle(1.0, "Y_UP", "../outside.tga"));
    const Mesh refused = load_mesh(dir + "/in/tri.dae");
    REQUIRE(refused.materials.size() == 1);
    CHECK(refused.materials[0].base_color_image.empty());
    CHECK(has_note(refused, "outside the input's folder"));
    LoadOptions anywhere;
    anywhere.allow_external_uris = true;
    const Mesh allowed = load_mesh(dir + "/in/tri.dae", anywhere);
    REQUIRE(allowed.materials.size() == 1);
    CHECK(allowed.materials[0].base_color_mime == "image/png");
    // A missing texture is a note, not an error.
    write(dir + "/in/missing.dae", dae_triangle(1.0, "Y_UP", "C:\\Users\\artist\\textures\\none.png"));
    const Mesh missing = load_mesh(dir + "/in/missing.dae");
    CHECK(has_note(missing, "not found beside the input"));
}

TEST_CASE("garbage, empty and cut-short scene files: one line naming the file") {
    const std::string dir = out("assimp/bad");
    std::string garbage;
    for (int i = 0; i < 4096; ++i) garbage += static_cast<char>((i * 7919) % 251);
    for (const std::string ext : {"fbx", "dae", "x", "b3d", "iqm", "md5mesh", "mdl", "3ds"}) {
        const std::string g = dir + "/garbage." + ext, e = dir + "/empty." + ext;
        write(g, garbage);
        write(e, "");
        for (const std::string& p : {g, e}) {
            try {
                load_mesh(p);
                FAIL("no error for " << p);
            } catch (const InputError& err) {
                const std::string what = err.what();
                CHECK(what.rfind(p + ": ", 0) == 0);
                CHECK(what.find('\n') == std::string::npos);
            }
        }
    }
    if (!require_models()) return;
    // A binary FBX cut in half.
    std::ifstream in(kModels + "/FBX/spider.fbx", std::ios::binary);
    const std::string whole((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    REQUIRE(whole.size() > 1000);
    write(dir + "/half.fbx", whole.substr(0, whole.size() / 2));
    CHECK_THROWS_AS(load_mesh(dir + "/half.fbx"), InputError);
}

TEST_CASE("an importer that crashes on a file fails that file, not the process") {
    if (!require_models()) return;
    // Assimp 5.2's MD5 reader reads past the end of this cut-short file.
    std::ifstream in(kModels + "/MD5/SimpleCube.md5mesh", std::ios::binary);
    const std::string whole((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    REQUIRE(whole.size() > 1200);
    const std::string cut = out("assimp/crash/cut.md5mesh");
    write(cut, whole.substr(0, 1200));
    // In a child of our own, read in-process: does this importer crash on it?
    const pid_t pid = ::fork();
    if (pid == 0) {
        for (int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) std::signal(sig, SIG_DFL); // not Catch's
        LoadOptions inside;
        inside.isolate_importer = false;
        try {
            load_mesh(cut, inside);
        } catch (...) {}
        ::_exit(0);
    }
    int status = 0;
    REQUIRE(::waitpid(pid, &status, 0) == pid);
    const bool crashes = WIFSIGNALED(status);
    try {
        load_mesh(cut);
        CHECK_FALSE(crashes);
    } catch (const InputError& e) {
        const std::string what = e.what();
        CHECK(what.rfind(cut + ": ", 0) == 0);
        if (crashes) CHECK(what.find("the importer crashed on this file") != std::string::npos);
    }
    INFO("the in-process importer " << (crashes ? "crashes" : "does not crash") << " on the cut file");
    // The process is still here and reads the next file.
    CHECK(load_mesh(kModels + "/MD5/SimpleCube.md5mesh").F.rows() > 0);
}

TEST_CASE("Debian's test models: the characters of every family read, in one piece per mesh") {
    if (!require_models()) return;
    struct Case {
        std::string file, format;
        bool rigged;
    };
    const std::vector<Case> cases{
        {"FBX/spider.fbx", "FBX (binary)", false},
        {"Collada/human.zae", "COLLADA (zipped)", false},
        {"Collada/duck.dae", "COLLADA", false},
        {"X/Testwuson.X", "DirectX X", true},
        {"X/BCN_Epileptic.X", "DirectX X", true},
        {"B3D/WusonBlitz.b3d", "Blitz3D B3D", false},
        {"IQM/mrfixit.iqm", "Inter-Quake Model", false},
        {"MD5/SimpleCube.md5mesh", "Doom 3 MD5 mesh", true},
        {"MDL/MDL (HL1)/man.mdl", "Quake/Half-Life MDL", true},
        {"3DS/test1.3ds", "3D Studio 3DS", false},
    };
    for (const Case& c : cases) {
        INFO(c.file);
        const Mesh m = load_mesh(kModels + "/" + c.file);
        CHECK(m.info.format == c.format);
        CHECK(m.F.rows() > 0);
        CHECK(m.V.allFinite());
        if (c.rigged) CHECK(has_note(m, "skeleton"));
    }
    // duck.dae is in centimetres with its texture beside it: metres, and the texture re-encoded.
    const Mesh duck = load_mesh(kModels + "/Collada/duck.dae");
    CHECK(duck.info.to_metres == Approx(0.01));
    CHECK((hi(duck) - lo(duck)).maxCoeff() < 2.0);
    REQUIRE_FALSE(duck.materials.empty());
    CHECK(duck.materials[0].base_color_mime == "image/png");
}

TEST_CASE("the shared characters' FBX, COLLADA and glTF originals: the same surface as their OBJ, in metres") {
    if (!require_shared("characters")) return;
    for (const auto& entry : fs::directory_iterator(shared_data("characters"))) {
        const std::string file = entry.path().filename().string();
        const auto dot = file.find(".orig.");
        if (dot == std::string::npos) continue;
        const std::string name = file.substr(0, dot);
        INFO(file);
        const Reference ref = load_reference(shared_data("characters/" + name));
        const Mesh m = load_mesh(entry.path().string());
        const ReferenceAlignment a = align_to_reference(m.V, ref);
        // The OBJ exports kept the file's own units (centimetres for FBX): 100 where the file
        // says centimetres, 1 where it says metres (glTF, this COLLADA).
        const double expect = m.info.to_metres > 0.0 ? 1.0 / m.info.to_metres : 1.0;
        CHECK(a.scale == Approx(expect).epsilon(1e-4));
        Points V = m.V;
        Skeleton none;
        apply_alignment(a, V, none);
        CHECK_NOTHROW(match_rig_vertices(V, ref, file)); // every OBJ vertex has one here
    }
}

TEST_CASE("an FBX or COLLADA original rigs as its OBJ export does: joints within 1 % of the height, the same weights") {
    if (!require_shared("characters")) return;
    for (const auto& [name, ext, tmpl] : std::vector<std::tuple<std::string, std::string, std::string>>{
             {"horse", "fbx", "quadruped"}, {"trex", "fbx", "human"}, {"stormtrooper", "dae", "human"}}) {
        INFO(name << ".orig." << ext);
        const Reference ref = load_reference(shared_data("characters/" + name));
        RigOptions o;
        o.skeleton = tmpl;
        o.threads = 2;
        Rig a = rig_mesh(load_mesh(shared_data("characters/" + name + ".obj")), o);
        Rig b = rig_mesh(load_mesh(shared_data("characters/" + name + ".orig." + ext)), o);
        for (Rig* r : {&a, &b}) apply_alignment(align_to_reference(r->mesh.V, ref), r->mesh.V, r->skeleton);
        const double height = reference_height(ref);
        REQUIRE(a.skeleton.joints.size() == b.skeleton.joints.size());
        for (std::size_t j = 0; j < a.skeleton.joints.size(); ++j) {
            INFO(a.skeleton.joints[j].name);
            CHECK((a.skeleton.joints[j].position - b.skeleton.joints[j].position).norm() <= 0.01 * height);
        }
        const Weights wa = weights_for_reference(a.weights, match_rig_vertices(a.mesh.V, ref, name + ".obj"));
        const Weights wb = weights_for_reference(b.weights, match_rig_vertices(b.mesh.V, ref, name + ".orig." + ext));
        const Eigen::MatrixXd d = Eigen::MatrixXd(wa) - Eigen::MatrixXd(wb);
        CHECK(d.cwiseAbs().rowwise().sum().mean() < 0.02); // mean L1 per vertex, of 2 at most
    }
}

TEST_CASE("the originals' own skeletons: the artists' joints where the files put them, and --joints input skins them") {
    if (!require_shared("characters")) return;
    int files = 0;
    for (const auto& entry : fs::directory_iterator(shared_data("characters"))) {
        const std::string file = entry.path().filename().string();
        const auto dot = file.find(".orig.");
        if (dot == std::string::npos) continue;
        const std::string name = file.substr(0, dot);
        INFO(file);
        const Reference ref = load_reference(shared_data("characters/" + name));
        const Mesh m = load_mesh(entry.path().string());
        REQUIRE_FALSE(m.info.skeleton.joints.empty());
        CHECK(m.info.skeleton.space == SkeletonSpace::Mesh);
        for (std::size_t j = 0; j < m.info.skeleton.joints.size(); ++j) // parents first, one root
            CHECK(m.info.skeleton.joints[j].parent < static_cast<int>(j));
        CHECK(m.info.skeleton.joints[0].parent == -1);
        Points V = m.V;
        Skeleton sk = m.info.skeleton;
        apply_alignment(align_to_reference(m.V, ref), V, sk);
        const double height = reference_height(ref);
        int compared = 0;
        for (const Joint& a : ref.skeleton.joints) {
            const int k = sk.find(a.name);
            // The references list weighted joints; files also hold helpers, and some
            // converters renamed joints (name clashes): those are not compared.
            if (k < 0) continue;
            INFO(a.name);
            CHECK((sk.joints[static_cast<std::size_t>(k)].position - a.position).norm() <= 1e-4 * height);
            ++compared;
        }
        CHECK(compared >= static_cast<int>(ref.skeleton.joints.size()) / 2);
        ++files;
    }
    CHECK(files >= 19);
    // Weights only, on the file's skeleton: every joint that carries weight in the file gets some.
    RigOptions o;
    o.joints = "input";
    o.threads = 2;
    const Rig rig = rig_mesh(load_mesh(shared_data("characters/horse.orig.fbx")), o);
    const Mesh m = load_mesh(shared_data("characters/horse.orig.fbx"));
    REQUIRE(rig.skeleton.joints.size() == m.info.skeleton.joints.size());
    const Eigen::VectorXd column_sum = Eigen::MatrixXd(rig.weights).colwise().sum().transpose();
    int weighted = 0;
    for (std::size_t j = 0; j < rig.skeleton.joints.size(); ++j) {
        CHECK((rig.skeleton.joints[j].position - m.info.skeleton.joints[j].position).norm() == 0.0);
        if (!m.info.skeleton.joints[j].tip) weighted += column_sum[static_cast<Eigen::Index>(j)] > 0.0 ? 1 : 0;
    }
    CHECK(weighted >= 10);
}
