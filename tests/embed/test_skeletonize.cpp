// Automatic skeletons (skeletonize.h): procedural shapes with a known answer, the shared
// humanoids against their artists' joints, --reuse after an edit, and the CLI.
#include "discretize_test_util.h"
#include "test_util.h"

#include "autorig/core/errors.h"
#include "autorig/core/skeleton.h"
#include "autorig/embed/skeletonize.h"
#include "autorig/io/gltf_export.h"
#include "autorig/io/skeleton_io.h"
#include "autorig/prep/normalize.h"
#include "autorig/prep/repair.h"
#include "autorig/tools/eval.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <map>
#include <set>

using namespace autorig;
using autorig::test::Shape;

namespace {

/// Rotation taking +x to direction d in the xy plane (angle a).
Eigen::Matrix3d rot_z(double a) { return Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix(); }

/// Several shapes as one multi-piece mesh.
Shape merge(const std::vector<Shape>& parts) {
    Shape s;
    Eigen::Index nv = 0, nf = 0;
    for (const Shape& p : parts) {
        nv += p.V.rows();
        nf += p.F.rows();
    }
    s.V.resize(nv, 3);
    s.F.resize(nf, 3);
    nv = nf = 0;
    for (const Shape& p : parts) {
        s.V.middleRows(nv, p.V.rows()) = p.V;
        s.F.middleRows(nf, p.F.rows()) = p.F.array() + static_cast<int>(nv);
        nv += p.V.rows();
        nf += p.F.rows();
    }
    return s;
}

/// Capsule from the origin along direction angle a (xy plane), axis length len, radius r.
Shape leg(double a, double len, double r) {
    Shape c = test::capsule(Vec3(0.5 * len, 0, 0), 0.5 * len, r, 12, 24, 40);
    const Eigen::Matrix3d R = rot_z(a);
    for (Eigen::Index i = 0; i < c.V.rows(); ++i) c.V.row(i) = (R * c.V.row(i).transpose()).transpose();
    return c;
}

/// Three legs 120 degrees apart around a ball at the origin.
Shape star() {
    return merge({test::sphere(Vec3::Zero(), 0.3, 24, 48), leg(0.0, 1.0, 0.18), leg(2 * M_PI / 3, 1.0, 0.18),
                  leg(4 * M_PI / 3, 1.0, 0.18)});
}

/// A closed tube of radius r around a centre line given by points (an open polyline),
/// with hemispherical caps. Rings are normal to the line; the line lies in the xy plane.
Shape tube(const std::vector<Vec3>& line, double r, int segments = 32, int cap_rings = 8) {
    std::vector<std::pair<Vec3, Vec3>> rings; // centre, tangent
    std::vector<double> radius;
    const int n = static_cast<int>(line.size());
    auto tangent = [&](int i) {
        const Vec3 a = line[std::max(i - 1, 0)], b = line[std::min(i + 1, n - 1)];
        return Vec3((b - a).normalized());
    };
    for (int k = cap_rings; k >= 1; --k) { // start cap
        const double t = 0.5 * M_PI * k / cap_rings;
        rings.push_back({line[0] - tangent(0) * r * std::sin(t), tangent(0)});
        radius.push_back(r * std::cos(t));
    }
    for (int i = 0; i < n; ++i) {
        rings.push_back({line[i], tangent(i)});
        radius.push_back(r);
    }
    for (int k = 1; k <= cap_rings; ++k) {
        const double t = 0.5 * M_PI * k / cap_rings;
        rings.push_back({line[n - 1] + tangent(n - 1) * r * std::sin(t), tangent(n - 1)});
        radius.push_back(r * std::cos(t));
    }
    // The first and last cap rings have zero radius: poles.
    const int m = static_cast<int>(rings.size());
    Shape s;
    s.V.resize(2 + (m - 2) * segments, 3);
    s.V.row(0) = rings[0].first.transpose();
    for (int k = 1; k + 1 < m; ++k) {
        const Vec3 t = rings[k].second;
        const Vec3 nrm = Vec3::UnitZ().cross(t).normalized();
        for (int j = 0; j < segments; ++j) {
            const double phi = 2 * M_PI * j / segments;
            s.V.row(1 + (k - 1) * segments + j) =
                (rings[k].first + radius[k] * (std::cos(phi) * nrm + std::sin(phi) * Vec3::UnitZ())).transpose();
        }
    }
    const int last = 1 + (m - 2) * segments;
    s.V.row(last) = rings[m - 1].first.transpose();
    std::vector<std::array<int, 3>> tris;
    for (int j = 0; j < segments; ++j) {
        const int jn = (j + 1) % segments;
        tris.push_back({0, 1 + j, 1 + jn});
        for (int k = 0; k + 1 < m - 2; ++k) {
            const int a = 1 + k * segments + j, b = 1 + k * segments + jn, c = a + segments, d = b + segments;
            tris.push_back({a, c, d});
            tris.push_back({a, d, b});
        }
        tris.push_back({last, 1 + (m - 3) * segments + jn, 1 + (m - 3) * segments + j});
    }
    s.F.resize(static_cast<Eigen::Index>(tris.size()), 3);
    for (std::size_t t = 0; t < tris.size(); ++t)
        for (int c = 0; c < 3; ++c) s.F(static_cast<Eigen::Index>(t), c) = tris[t][c];
    test::orient_outward(s);
    return s;
}

/// An L: straight along +x from (-1, 0, 0), a quarter arc of radius 0.25, straight up to (0, 1, 0).
std::vector<Vec3> bent_line() {
    std::vector<Vec3> p;
    const double rho = 0.25;
    for (int i = 0; i <= 30; ++i) p.push_back(Vec3(-1.0 + (1.0 - rho) * i / 30.0, 0, 0));
    for (int i = 1; i < 12; ++i) {
        const double a = 0.5 * M_PI * i / 12.0;
        p.push_back(Vec3(-rho + rho * std::sin(a), rho - rho * std::cos(a), 0));
    }
    for (int i = 0; i <= 30; ++i) p.push_back(Vec3(0, rho + (1.0 - rho) * i / 30.0, 0));
    return p;
}

Mesh to_mesh(const Shape& s) {
    Mesh m;
    m.V = s.V;
    m.F = s.F;
    m.source = "shape";
    return m;
}

/// Automatic skeleton in the shape's own frame (+Y up, +Z forward as given).
Skeleton auto_skeleton(const Mesh& mesh, SkeletonizeReport* rep = nullptr, const SkeletonizeOptions& o = {}) {
    const RepairedMesh rm = repair(mesh);
    const Frame frame = normalize(rm.V);
    return skeletonize_mesh(rm, frame, o, 0, nullptr, nullptr, mesh.source, rep);
}

double segment_distance(const Vec3& p, const Vec3& a, const Vec3& b) {
    const Vec3 ab = b - a;
    const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    return (p - (a + t * ab)).norm();
}

void write_obj(const std::string& path, const Shape& s) {
    std::ofstream out(path);
    out.precision(17);
    for (Eigen::Index i = 0; i < s.V.rows(); ++i)
        out << "v " << s.V(i, 0) << ' ' << s.V(i, 1) << ' ' << s.V(i, 2) << '\n';
    for (Eigen::Index f = 0; f < s.F.rows(); ++f)
        out << "f " << s.F(f, 0) + 1 << ' ' << s.F(f, 1) + 1 << ' ' << s.F(f, 2) + 1 << '\n';
}

int count_children(const Skeleton& s, int j) { return static_cast<int>(s.children(j).size()); }

} // namespace

TEST_CASE("capsule: one chain along its axis") {
    // Axis from (-1, 0, 0) to (1, 0, 0), radius 0.25: ends of the body at x = +-1.25.
    const Shape cap = test::capsule(Vec3::Zero(), 1.0, 0.25);
    SkeletonizeReport rep;
    const Skeleton sk = auto_skeleton(to_mesh(cap), &rep);
    INFO(skeleton_to_json(sk));
    REQUIRE(sk.joints.size() >= 3);
    CHECK(sk.joints[0].name == "root");
    for (int j = 0; j < static_cast<int>(sk.joints.size()); ++j) {
        CHECK(count_children(sk, j) <= 1); // a chain
        const Vec3 p = sk.joints[j].position;
        CHECK(std::hypot(p.y(), p.z()) < 0.05); // on the axis
    }
    // It spans the capsule: one end near each cap, the tip near the surface.
    double lo = 1e9, hi = -1e9;
    for (const Joint& j : sk.joints) {
        lo = std::min(lo, j.position.x());
        hi = std::max(hi, j.position.x());
    }
    CHECK(lo < -0.8);
    CHECK(hi > 0.8);
    CHECK(hi - lo > 2.0);
    // Straight with a constant radius: no joint between the two ends, plus the tip.
    CHECK(sk.joints.size() == 3);
    CHECK(rep.tips == 1);
    CHECK(sk.joints.back().tip);
}

TEST_CASE("three-legged star: one junction and three tips") {
    const Shape s = star();
    SkeletonizeReport rep;
    const Skeleton sk = auto_skeleton(to_mesh(s), &rep);
    INFO(skeleton_to_json(sk));
    int junctions = 0, junction = -1;
    std::vector<int> tips;
    for (int j = 0; j < static_cast<int>(sk.joints.size()); ++j) {
        if (count_children(sk, j) >= 2) {
            ++junctions;
            junction = j;
        }
        if (count_children(sk, j) == 0) tips.push_back(j);
    }
    REQUIRE(junctions == 1);
    CHECK(count_children(sk, junction) == 3);
    CHECK(sk.joints[junction].position.norm() < 0.2);
    REQUIRE(tips.size() == 3);
    // One tip at the end of each leg (axis end 1.0 plus the cap, 1.18).
    std::vector<int> hit(3, 0);
    for (int t : tips) {
        CHECK(sk.joints[t].tip);
        const Vec3 p = sk.joints[t].position;
        CHECK(p.norm() > 0.95);
        CHECK(p.norm() < 1.2);
        for (int k = 0; k < 3; ++k)
            if ((rot_z(2 * M_PI * k / 3) * Vec3::UnitX() - p.normalized()).norm() < 0.1) ++hit[k];
    }
    CHECK(hit == std::vector<int>{1, 1, 1});
    CHECK(rep.junctions == 1);
    CHECK(rep.tips == 3);
}

TEST_CASE("bent tube: a joint at the bend, none on the straight parts") {
    const std::vector<Vec3> line = bent_line();
    const double r = 0.12;
    const Shape s = tube(line, r);
    write_obj(test::out("skel_bent_tube.obj"), s);
    const Skeleton sk = auto_skeleton(to_mesh(s));
    INFO(skeleton_to_json(sk));
    const Vec3 end_a(-1, 0, 0), end_b(0, 1, 0);
    // The bend: the quarter arc between (-0.25, 0, 0) and (0, 0.25, 0).
    auto to_arc = [&](const Vec3& p) {
        double d = 1e9;
        for (std::size_t i = 30; i < 42; ++i) d = std::min(d, segment_distance(p, line[i], line[i + 1]));
        return d;
    };
    int at_bend = 0;
    for (int j = 0; j < static_cast<int>(sk.joints.size()); ++j) {
        CHECK(count_children(sk, j) <= 1);
        const Joint& jt = sk.joints[j];
        const Vec3 p = jt.position;
        // Every joint lies on the centre line (tips: on its extension past an end).
        double on_line = 1e9;
        for (std::size_t i = 0; i + 1 < line.size(); ++i)
            on_line = std::min(on_line, segment_distance(p, line[i], line[i + 1]));
        if (!jt.tip) CHECK(on_line < 0.5 * r);
        if (jt.tip) continue;
        const bool near_end = (p - end_a).norm() < 2 * r || (p - end_b).norm() < 2 * r;
        const bool near_bend = to_arc(p) < r;
        CHECK((near_end || near_bend)); // nothing on the straight parts
        at_bend += near_bend ? 1 : 0;
    }
    // A 90-degree bend spread over more than three radii: one or two joints on it.
    CHECK(at_bend >= 1);
    CHECK(at_bend <= 2);
}

TEST_CASE("skeletonize is deterministic and honours max_joints and min_bone") {
    const Mesh m = to_mesh(star());
    const Skeleton a = auto_skeleton(m), b = auto_skeleton(m);
    CHECK(skeleton_to_json(a) == skeleton_to_json(b));
    SkeletonizeOptions few;
    few.max_joints = 4;
    const Skeleton c = auto_skeleton(m, nullptr, few);
    CHECK(c.joints.size() <= 4);
    CHECK(c.joints.size() >= 2);
    // A huge minimum bone leaves only the junction and the tips.
    SkeletonizeOptions coarse;
    coarse.min_bone = 0.5;
    coarse.tolerance = 0.1;
    const Skeleton d = auto_skeleton(m, nullptr, coarse);
    CHECK(d.joints.size() == 4);
    SkeletonizeOptions bad;
    bad.tolerance = 0;
    CHECK_THROWS_AS(auto_skeleton(m, nullptr, bad), InputError);
}

TEST_CASE("humanoids: automatic joints near the artist's head, hands and feet") {
    if (!autorig::test::require_shared("characters")) return;
    // Brainstem (391 plates) gives extra branches on its armour (docs/skeletonize.md), but
    // its extremities are found too.
    for (const std::string name : {"cesiumman", "riggedfigure", "brainstem"}) {
        DYNAMIC_SECTION(name) {
            const Reference ref = load_reference(test::shared_data("characters/" + name));
            Mesh mesh = ref.mesh;
            mesh.source = name;
            const Skeleton sk = auto_skeleton(mesh);
            const double height = mesh.V.col(1).maxCoeff() - mesh.V.col(1).minCoeff();
            for (const std::string role : {"head", "leftHand", "rightHand", "leftFoot", "rightFoot"}) {
                // Brainstem has no hand joints: its forearm joints carry the hands.
                int a = ref.artist_joint(role);
                if (a < 0 && role == "leftHand") a = ref.artist_joint("leftLowerArm");
                if (a < 0 && role == "rightHand") a = ref.artist_joint("rightLowerArm");
                REQUIRE(a >= 0);
                // The artist chain's end below that joint (its farthest descendant leaf).
                int end = a;
                double far = 0;
                for (int j = 0; j < static_cast<int>(ref.skeleton.joints.size()); ++j) {
                    int k = j;
                    while (k >= 0 && k != a) k = ref.skeleton.joints[k].parent;
                    const double d = (ref.skeleton.joints[j].position - ref.skeleton.joints[a].position).norm();
                    if (k == a && d > far) {
                        far = d;
                        end = j;
                    }
                }
                double best = 1e9, best_end = 1e9;
                for (const Joint& j : sk.joints) {
                    best = std::min(best, (j.position - ref.skeleton.joints[a].position).norm());
                    best_end = std::min(best_end, (j.position - ref.skeleton.joints[end].position).norm());
                }
                INFO(name << " " << role << ": " << best / height << " of the height from the joint, "
                          << best_end / height << " from the chain's end (" << sk.joints.size() << " joints)");
                CHECK(best <= 0.1 * height);
                CHECK(best_end <= 0.1 * height);
            }
        }
    }
}

TEST_CASE("reuse: unchanged mesh gives the old joints, a moved limb changes only its joints") {
    const Shape s = star();
    const Mesh old_mesh = to_mesh(s);
    Rig old_rig;
    old_rig.mesh = old_mesh;
    old_rig.skeleton = auto_skeleton(old_mesh);
    const Skeleton& old = old_rig.skeleton;

    SECTION("unchanged") {
        ReuseReport rep;
        const Skeleton again = reuse_skeleton(old_rig, s.V, s.F, auto_skeleton(old_mesh), {}, &rep);
        REQUIRE(again.joints.size() == old.joints.size());
        for (std::size_t j = 0; j < old.joints.size(); ++j) {
            CHECK(again.joints[j].name == old.joints[j].name);
            CHECK(again.joints[j].position == old.joints[j].position);
            CHECK(again.joints[j].parent == old.joints[j].parent);
        }
        CHECK(rep.kept == old.joints.size());
        CHECK(rep.recomputed == 0);
    }
    SECTION("one limb bent halfway") {
        // Leg 2 (direction 240 degrees): everything past 0.6 along it turns by 40 degrees.
        Shape e = s;
        const Vec3 dir = rot_z(4 * M_PI / 3) * Vec3::UnitX();
        const Vec3 pivot = 0.6 * dir;
        const Eigen::Matrix3d R = rot_z(40.0 * M_PI / 180.0);
        for (Eigen::Index i = 0; i < e.V.rows(); ++i) {
            const Vec3 p = e.V.row(i).transpose();
            if ((p - pivot).dot(dir) > 0 && segment_distance(p, Vec3::Zero(), 1.3 * dir) < 0.25)
                e.V.row(i) = (pivot + R * (p - pivot)).transpose();
        }
        const Mesh edited = to_mesh(e);
        ReuseReport rep;
        const Skeleton fresh = auto_skeleton(edited);
        const Skeleton out = reuse_skeleton(old_rig, e.V, e.F, fresh, {}, &rep);
        INFO(skeleton_to_json(old) << "\n" << skeleton_to_json(out));
        auto on_moved_leg = [&](const Vec3& p) { return (p - pivot).dot(dir) > -0.05; };
        std::map<std::string, Vec3> got;
        for (const Joint& j : out.joints) got[j.name] = j.position;
        int old_on_leg = 0;
        for (const Joint& j : old.joints) {
            if (on_moved_leg(j.position)) {
                ++old_on_leg;
                // Moved: not kept at its old place.
                auto it = got.find(j.name);
                CHECK((it == got.end() || it->second != j.position));
                continue;
            }
            REQUIRE(got.count(j.name) == 1);
            CHECK(got[j.name] == j.position); // exactly the old joint
        }
        CHECK(old_on_leg >= 2);
        // Every joint placed afresh lies on the moved leg, and the leg's tip followed it.
        int fresh_on_leg = 0;
        for (const Joint& j : out.joints) {
            bool is_old = false;
            for (const Joint& o : old.joints) is_old = is_old || (o.name == j.name && o.position == j.position);
            if (is_old) continue;
            const Vec3 bent_end = pivot + R * (0.6 * dir);
            CHECK((segment_distance(j.position, pivot, bent_end + 0.3 * (R * dir)) < 0.2));
            ++fresh_on_leg;
        }
        CHECK(fresh_on_leg >= 2);
        CHECK(rep.kept + rep.recomputed == out.joints.size());
    }
}

TEST_CASE("reuse: joints placed afresh for lost old joints keep the old rig's names") {
    // An old rig with names of its own (as a template's), then one limb bent.
    const Shape s = star();
    Rig old_rig;
    old_rig.mesh = to_mesh(s);
    old_rig.skeleton = auto_skeleton(old_rig.mesh);
    for (std::size_t j = 0; j < old_rig.skeleton.joints.size(); ++j)
        old_rig.skeleton.joints[j].name = "named" + std::to_string(j);
    const Skeleton& old = old_rig.skeleton;
    Shape e = s;
    const Vec3 dir = rot_z(4 * M_PI / 3) * Vec3::UnitX();
    const Vec3 pivot = 0.6 * dir;
    const Eigen::Matrix3d R = rot_z(40.0 * M_PI / 180.0);
    for (Eigen::Index i = 0; i < e.V.rows(); ++i) {
        const Vec3 p = e.V.row(i).transpose();
        if ((p - pivot).dot(dir) > 0 && segment_distance(p, Vec3::Zero(), 1.3 * dir) < 0.25)
            e.V.row(i) = (pivot + R * (p - pivot)).transpose();
    }
    ReuseReport rep;
    const Skeleton out = reuse_skeleton(old_rig, e.V, e.F, auto_skeleton(to_mesh(e)), {}, &rep);
    INFO(skeleton_to_json(old) << "\n" << skeleton_to_json(out));
    REQUIRE(rep.recomputed > 0);
    // The bent leg's tip is the old tip's name, at its new place.
    int old_tip = -1;
    for (int j = 0; j < static_cast<int>(old.joints.size()); ++j)
        if (old.joints[j].tip && (old.joints[j].position - 1.3 * dir).norm() < 0.3) old_tip = j;
    REQUIRE(old_tip >= 0);
    const int now = out.find(old.joints[old_tip].name);
    REQUIRE(now >= 0);
    CHECK((out.joints[now].position - (pivot + R * (0.7 * dir))).norm() < 0.3);
    // Names stay unique, and every old name that was lost went to a fresh joint when the
    // fresh skeleton had as many joints there.
    std::set<std::string> names;
    for (const Joint& j : out.joints) CHECK(names.insert(j.name).second);
    int fresh_named_old = 0;
    for (std::size_t j = rep.kept; j < out.joints.size(); ++j)
        fresh_named_old += out.joints[j].name.rfind("named", 0) == 0 ? 1 : 0;
    CHECK(fresh_named_old >=
          std::min<int>(static_cast<int>(rep.recomputed), static_cast<int>(old.joints.size() - rep.kept)));
}

TEST_CASE("cli: skeletonize writes a skeleton file, rig --skeleton auto and --reuse") {
    const std::string obj = test::out("skel_star.obj");
    write_obj(obj, star());
    const std::string sk = test::out("skel_star.json");
    std::remove(sk.c_str());
    auto r = test::run_cli("skeletonize " + test::quote(obj) + " -o " + test::quote(sk) + " --json");
    REQUIRE(r.exit_code == 0);
    const auto j = nlohmann::json::parse(r.out);
    CHECK(j["tips"] == 3);
    CHECK(j["junctions"] == 1);
    const Skeleton file = load_skeleton(sk);
    CHECK(file.space == SkeletonSpace::Mesh);
    CHECK(file.joints[0].name == "root");
    CHECK(file.joints.size() == j["joints"].get<std::size_t>());

    // Bad options: exit 2, nothing written.
    const std::string none = test::out("skel_none.json");
    std::remove(none.c_str());
    CHECK(test::run_cli("skeletonize " + test::quote(obj) + " -o " + test::quote(none) + " --max-joints 1").exit_code ==
          2);
    CHECK(test::run_cli("skeletonize " + test::quote(obj) + " -o " + test::quote(none) + " --up q").exit_code == 2);
    CHECK_FALSE(std::ifstream(none).good());

    // rig --skeleton auto: that skeleton, weights, glTF.
    const std::string glb = test::out("skel_star_auto.glb");
    r = test::run_cli("rig " + test::quote(obj) + " --skeleton auto --up y --forward z -q -o " + test::quote(glb));
    REQUIRE(r.exit_code == 0);
    const Rig rig = load_rigged_gltf(glb);
    CHECK(rig.skeleton.joints[0].name == "root");
    CHECK(rig.weights.rows() == rig.mesh.V.rows());
    for (Eigen::Index v = 0; v < rig.weights.rows(); v += 97)
        CHECK(rig.weights.row(v).sum() == Approx(1.0).margin(1e-4));

    // Same input, same names; --reuse on the unchanged mesh keeps every joint.
    const std::string again = test::out("skel_star_reuse.glb");
    r = test::run_cli("rig " + test::quote(obj) + " --reuse " + test::quote(glb) + " --up y --forward z -q -o " +
                      test::quote(again));
    REQUIRE(r.exit_code == 0);
    const Rig rig2 = load_rigged_gltf(again);
    REQUIRE(rig2.skeleton.joints.size() == rig.skeleton.joints.size());
    for (std::size_t k = 0; k < rig.skeleton.joints.size(); ++k) {
        CHECK(rig2.skeleton.joints[k].name == rig.skeleton.joints[k].name);
        CHECK((rig2.skeleton.joints[k].position - rig.skeleton.joints[k].position).norm() < 1e-6);
    }
    // --reuse with --joints or a template: exit 2.
    CHECK(test::run_cli("rig " + test::quote(obj) + " --reuse " + test::quote(glb) + " --skeleton quadruped -q -o " +
                        test::quote(test::out("skel_bad.glb")))
              .exit_code == 2);
    CHECK(test::run_cli("rig " + test::quote(obj) + " --reuse " + test::quote(test::out("missing.glb")) + " -q -o " +
                        test::quote(test::out("skel_bad.glb")))
              .exit_code == 2);
}
