// The example character: closed outward pieces, mirror symmetry, joints inside the body,
// options that do what they say, and `autorig rig` of it through the CLI finding the
// joints it was built around.
#include "test_util.h"

#include "autorig/core/errors.h"
#include "autorig/core/winding_number.h"
#include "autorig/embed/templates.h"
#include "autorig/io/gltf_export.h"
#include "autorig/io/mesh_io.h"
#include "autorig/io/skeleton_io.h"
#include "autorig/tools/example_character.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <numeric>
#include <set>

using namespace autorig;
using autorig::test::out;
using autorig::test::quote;
using autorig::test::run_cli;

namespace {

// Faces grouped into edge-connected pieces (union-find over shared vertices).
std::vector<int> face_pieces(const Mesh& m, int& count) {
    std::vector<int> parent(static_cast<std::size_t>(m.V.rows()));
    std::iota(parent.begin(), parent.end(), 0);
    auto find = [&](int v) {
        while (parent[std::size_t(v)] != v) v = parent[std::size_t(v)] = parent[std::size_t(parent[std::size_t(v)])];
        return v;
    };
    for (Eigen::Index f = 0; f < m.F.rows(); ++f)
        for (int c = 1; c < 3; ++c) parent[std::size_t(find(m.F(f, c)))] = find(m.F(f, 0));
    std::map<int, int> id;
    std::vector<int> piece(static_cast<std::size_t>(m.F.rows()));
    for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
        const int root = find(m.F(f, 0));
        piece[std::size_t(f)] = id.emplace(root, int(id.size())).first->second;
    }
    count = int(id.size());
    return piece;
}

void check_closed_outward(const ExampleCharacter& ch) {
    const Mesh& m = ch.mesh;
    // Closed and consistently wound: every directed edge once, and its reverse once.
    std::map<std::pair<int, int>, int> directed;
    for (Eigen::Index f = 0; f < m.F.rows(); ++f)
        for (int c = 0; c < 3; ++c) ++directed[{m.F(f, c), m.F(f, (c + 1) % 3)}];
    for (const auto& [e, n] : directed) {
        REQUIRE(n == 1);
        REQUIRE(directed.count({e.second, e.first}) == 1);
    }
    int count = 0;
    const std::vector<int> piece = face_pieces(m, count);
    CHECK(count == ch.pieces);
    CHECK(ch.pieces >= 15); // trunk, head, neck and both arms, hands, legs, feet
    // Outward: each piece encloses a positive volume; sphere-like: V - E + F = 2.
    std::vector<double> volume(static_cast<std::size_t>(count), 0.0);
    std::vector<long> faces(static_cast<std::size_t>(count), 0);
    std::vector<std::set<int>> verts(static_cast<std::size_t>(count));
    for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
        const Vec3 a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
        const std::size_t p = std::size_t(piece[std::size_t(f)]);
        volume[p] += a.dot(b.cross(c)) / 6;
        ++faces[p];
        for (int k = 0; k < 3; ++k) verts[p].insert(m.F(f, k));
    }
    for (std::size_t p = 0; p < volume.size(); ++p) {
        INFO("piece " << p);
        CHECK(volume[p] > 0);
        const long V = long(verts[p].size()), F = faces[p], E = 3 * F / 2;
        CHECK(V - E + F == 2);
    }
    long used = 0; // no vertex shared between pieces, none unused
    for (const auto& v : verts) used += long(v.size());
    CHECK(used == long(m.V.rows()));
}

double height_of(const Mesh& m) { return m.V.col(1).maxCoeff() - m.V.col(1).minCoeff(); }

/// Largest distance, over joints of the same name, between two skeletons.
double max_joint_distance(const Skeleton& a, const Skeleton& b, std::string& worst) {
    double d = 0;
    for (const Joint& j : a.joints) {
        const int k = b.find(j.name);
        REQUIRE(k >= 0);
        const double e = (j.position - b.joints[std::size_t(k)].position).norm();
        if (e > d) {
            d = e;
            worst = j.name;
        }
    }
    return d;
}

} // namespace

TEST_CASE("example character: closed primitives wound outward, standing on the floor at its height") {
    for (const double arm : {30.0, 0.0}) {
        INFO("arm angle " << arm);
        ExampleCharacterOptions o;
        o.arm_angle = arm;
        const ExampleCharacter ch = example_character(o);
        check_closed_outward(ch);
        CHECK(ch.mesh.V.col(1).minCoeff() == Approx(0).margin(1e-12));
        CHECK(ch.mesh.V.col(1).maxCoeff() == Approx(o.height));
        CHECK(ch.mesh.N.rows() == 0);
    }
}

TEST_CASE("example character: left and right mirror each other, the joints lie inside the body") {
    const ExampleCharacter ch = example_character();
    const Mesh& m = ch.mesh;
    const double tol = 1e-9 * height_of(m);
    // Every vertex has a mirror image through x = 0 among the vertices.
    std::vector<Vec3> sorted;
    for (Eigen::Index v = 0; v < m.V.rows(); ++v) sorted.push_back(m.V.row(v));
    auto less = [](const Vec3& a, const Vec3& b) { return a.y() < b.y(); };
    std::sort(sorted.begin(), sorted.end(), less);
    long unmatched = 0;
    for (const Vec3& p : sorted) {
        const Vec3 q(-p.x(), p.y(), p.z());
        auto it = std::lower_bound(sorted.begin(), sorted.end(), Vec3(0, q.y() - tol, 0), less);
        bool found = false;
        for (; it != sorted.end() && it->y() <= q.y() + tol && !found; ++it) found = (*it - q).norm() <= tol;
        if (!found) ++unmatched;
    }
    CHECK(unmatched == 0);
    CHECK(std::abs(m.V.col(0).maxCoeff() + m.V.col(0).minCoeff()) < tol);

    // The skeleton is the human template's, mirrored like the mesh.
    const Skeleton templ = template_skeleton("human");
    REQUIRE(ch.skeleton.joints.size() == templ.joints.size());
    CHECK(ch.skeleton.space == SkeletonSpace::Mesh);
    const WindingNumber wn(m.V, m.F);
    for (std::size_t j = 0; j < templ.joints.size(); ++j) {
        const Joint& joint = ch.skeleton.joints[j];
        INFO(joint.name);
        CHECK(joint.name == templ.joints[j].name);
        CHECK(joint.parent == templ.joints[j].parent);
        if (joint.symmetric >= 0) {
            const Vec3 other = ch.skeleton.joints[std::size_t(joint.symmetric)].position;
            CHECK((Vec3(-other.x(), other.y(), other.z()) - joint.position).norm() < tol);
            CHECK(joint.position.x() * other.x() < 0);
        } else {
            CHECK(std::abs(joint.position.x()) < tol);
        }
        // Inside (the winding number sums overlapping pieces); tips may sit on the surface.
        if (!joint.tip) CHECK(wn.exact(joint.position) > 0.9);
    }
}

TEST_CASE("example character: options scale it, lower the arms and spread the legs") {
    ExampleCharacterOptions small, tall;
    small.height = 1.0;
    tall.height = 2.5;
    const ExampleCharacter a = example_character(small), b = example_character(tall);
    REQUIRE(a.mesh.V.rows() == b.mesh.V.rows());
    CHECK((b.mesh.V - 2.5 * a.mesh.V).cwiseAbs().maxCoeff() < 1e-12);
    CHECK((a.mesh.F - b.mesh.F).cwiseAbs().maxCoeff() == 0);

    // T-pose: hands level with the shoulders; A-pose: below them by sin(30 deg) of the arm.
    ExampleCharacterOptions t;
    t.arm_angle = 0;
    const Skeleton& A = a.skeleton;
    const Skeleton T = example_character(t).skeleton;
    auto at = [](const Skeleton& s, const char* name) { return s.joints[std::size_t(s.find(name))].position; };
    CHECK(at(T, "leftHandTip").y() == Approx(at(T, "leftUpperArm").y()));
    const Vec3 arm = at(A, "leftHandTip") - at(A, "leftUpperArm");
    CHECK(-arm.y() == Approx(0.5 * arm.norm()));
    CHECK(at(A, "leftHandTip").x() > 0);
    CHECK(at(A, "rightHandTip").x() < 0);

    ExampleCharacterOptions straight, wide;
    straight.leg_spread = 0;
    wide.leg_spread = 15;
    const Skeleton S = example_character(straight).skeleton, W = example_character(wide).skeleton;
    CHECK(at(S, "leftFoot").x() == Approx(at(S, "leftUpperLeg").x()));
    CHECK(at(W, "leftFoot").x() > at(W, "leftUpperLeg").x() + 0.05 * 1.8);

    ExampleCharacterOptions bad;
    bad.arm_angle = 90;
    CHECK_THROWS_AS(example_character(bad), InputError);
    bad = {};
    bad.segments = 7;
    CHECK_THROWS_AS(example_character(bad), InputError);
    bad = {};
    bad.height = -1;
    CHECK_THROWS_AS(example_character(bad), InputError);
}

TEST_CASE("autorig example, then autorig rig: every joint near the one the character was built around", "[cli]") {
    // Limb segments are a tenth to a quarter of the height: a joint off by one segment, or
    // on the wrong limb, is far outside these bounds; a good rig of so plain a figure is well inside.
    const double max_bound = 0.06, mean_bound = 0.035;
    std::map<std::string, Skeleton> truths, rigs;
    for (const char* pose : {"a", "t"}) {
        INFO("pose " << pose);
        const std::string obj = out(std::string("example_") + pose + ".obj");
        const std::string joints = out(std::string("example_") + pose + ".joints.json");
        const std::string glb = out(std::string("example_") + pose + ".rigged.glb");
        for (const auto& f : {obj, joints, glb}) std::filesystem::remove(f);
        const auto ex =
            run_cli("example -o " + quote(obj) + " --pose " + pose + " --joints-out " + quote(joints) + " -q");
        REQUIRE(ex.exit_code == 0);
        CHECK(ex.out.empty());
        const Mesh mesh = load_mesh(obj);
        ExampleCharacterOptions o;
        o.arm_angle = pose[0] == 'a' ? 30 : 0;
        const ExampleCharacter ch = example_character(o);
        REQUIRE(mesh.V.rows() == ch.mesh.V.rows());
        CHECK((mesh.V - ch.mesh.V).cwiseAbs().maxCoeff() < 1e-6);
        const Skeleton truth = load_skeleton(joints);
        REQUIRE(truth.joints.size() == ch.skeleton.joints.size());
        for (std::size_t j = 0; j < truth.joints.size(); ++j)
            CHECK((truth.joints[j].position - ch.skeleton.joints[j].position).norm() < 1e-9);

        const auto rig = run_cli("rig " + quote(obj) + " -o " + quote(glb) + " -q");
        REQUIRE(rig.exit_code == 0);
        const Rig r = load_rigged_gltf(glb);
        REQUIRE(r.skeleton.joints.size() == truth.joints.size());
        const double h = height_of(mesh);
        double sum = 0;
        for (const Joint& j : truth.joints) {
            INFO(j.name);
            const int k = r.skeleton.find(j.name);
            REQUIRE(k >= 0);
            const double e = (j.position - r.skeleton.joints[std::size_t(k)].position).norm() / h;
            CHECK(e < max_bound);
            sum += e;
        }
        CHECK(sum / double(truth.joints.size()) < mean_bound);
        truths[pose] = truth;
        rigs[pose] = r.skeleton;
    }
    // The measure tells the poses apart: each rig is far from the other pose's joints.
    std::string worst;
    CHECK(max_joint_distance(truths["t"], rigs["a"], worst) / ExampleCharacterOptions{}.height > max_bound);
    CHECK(max_joint_distance(truths["a"], rigs["t"], worst) / ExampleCharacterOptions{}.height > max_bound);
}

TEST_CASE("autorig example rejects a bad pose and a non-OBJ output, writing nothing", "[cli]") {
    const std::string glb = out("example_bad.glb"), obj = out("example_bad.obj");
    std::filesystem::remove(glb);
    std::filesystem::remove(obj);
    CHECK(run_cli("example -o " + quote(glb) + " -q").exit_code == 2);
    CHECK(!std::filesystem::exists(glb));
    CHECK(run_cli("example -o " + quote(obj) + " --pose x -q").exit_code == 2);
    CHECK(run_cli("example -o " + quote(obj) + " --arm-angle 95 -q").exit_code == 2);
    CHECK(!std::filesystem::exists(obj));
    CHECK(run_cli("example -q").exit_code == 1); // -o is required
}
