// Heat-equation bone weights: properties on procedural meshes and agreement with the
// artists' weights on the shared characters (artist joints at the template positions).
#include <catch2/catch.hpp>

#include "autorig/core/errors.h"
#include "autorig/core/skeleton.h"
#include "autorig/embed/templates.h"
#include "autorig/io/mesh_io.h"
#include "autorig/prep/repair.h"
#include "autorig/skin/heat_weights.h"
#include "autorig/tools/eval.h"
#include "test_util.h"

#include <cmath>
#include <string>

using namespace autorig;

namespace {

struct TestMesh {
    Points V;
    Triangles F;
};

// Closed capsule along +Y: cylinder of `radius` from y0 to y1 with hemispherical caps.
TestMesh capsule(double y0, double y1, double radius, int around = 32, int along = 64, int cap_rings = 8) {
    std::vector<Vec3> pts;
    std::vector<Eigen::Vector3i> tris;
    // Rings from the bottom pole to the top pole.
    std::vector<std::pair<double, double>> rings; // (y, r)
    for (int k = 1; k < cap_rings; ++k) {
        const double a = -M_PI / 2 + M_PI / 2 * k / cap_rings;
        rings.push_back({y0 + radius * std::sin(a), radius * std::cos(a)});
    }
    for (int k = 0; k <= along; ++k) rings.push_back({along == 0 ? y0 : y0 + (y1 - y0) * k / along, radius});
    for (int k = 1; k < cap_rings; ++k) {
        const double a = M_PI / 2 * k / cap_rings;
        rings.push_back({y1 + radius * std::sin(a), radius * std::cos(a)});
    }
    pts.push_back({0, y0 - radius, 0});
    for (const auto& [y, r] : rings)
        for (int i = 0; i < around; ++i) {
            const double t = 2 * M_PI * i / around;
            pts.push_back({r * std::cos(t), y, r * std::sin(t)});
        }
    pts.push_back({0, y1 + radius, 0});
    const int nr = static_cast<int>(rings.size());
    const int top = static_cast<int>(pts.size()) - 1;
    auto at = [&](int ring, int i) { return 1 + ring * around + (i % around); };
    for (int i = 0; i < around; ++i) tris.push_back({0, at(0, i + 1), at(0, i)});
    for (int r = 0; r + 1 < nr; ++r)
        for (int i = 0; i < around; ++i) {
            tris.push_back({at(r, i), at(r, i + 1), at(r + 1, i + 1)});
            tris.push_back({at(r, i), at(r + 1, i + 1), at(r + 1, i)});
        }
    for (int i = 0; i < around; ++i) tris.push_back({at(nr - 1, i), at(nr - 1, i + 1), top});
    TestMesh m;
    m.V.resize(static_cast<Eigen::Index>(pts.size()), 3);
    for (std::size_t i = 0; i < pts.size(); ++i) m.V.row(static_cast<Eigen::Index>(i)) = pts[i].transpose();
    m.F.resize(static_cast<Eigen::Index>(tris.size()), 3);
    for (std::size_t i = 0; i < tris.size(); ++i) m.F.row(static_cast<Eigen::Index>(i)) = tris[i].transpose();
    return m;
}

// Appends mesh b (moved by `offset`, scaled by `scale`) to a as a separate piece.
void append(TestMesh& a, const TestMesh& b, const Vec3& offset, double scale = 1.0) {
    const Eigen::Index nv = a.V.rows(), nf = a.F.rows();
    a.V.conservativeResize(nv + b.V.rows(), 3);
    a.F.conservativeResize(nf + b.F.rows(), 3);
    for (Eigen::Index i = 0; i < b.V.rows(); ++i) a.V.row(nv + i) = b.V.row(i) * scale + offset.transpose();
    for (Eigen::Index f = 0; f < b.F.rows(); ++f) a.F.row(nf + f) = b.F.row(f).array() + static_cast<int>(nv);
}

// Two bones along +Y: root at y=0, knee at y=1, tip at y=2.
Skeleton two_bones() {
    Skeleton s;
    s.name = "two bones";
    s.space = SkeletonSpace::Mesh;
    s.joints.resize(3);
    s.joints[0].name = "root";
    s.joints[1].name = "knee";
    s.joints[1].parent = 0;
    s.joints[1].position = {0, 1, 0};
    s.joints[2].name = "end";
    s.joints[2].parent = 1;
    s.joints[2].position = {0, 2, 0};
    s.joints[2].tip = true;
    return s;
}

// Rows non-negative, summing to 1, at most k entries, and no empty row.
void check_rows(const Weights& W, int k) {
    for (Eigen::Index i = 0; i < W.rows(); ++i) {
        double sum = 0.0;
        int count = 0;
        for (Weights::InnerIterator it(W, i); it; ++it) {
            REQUIRE(it.value() >= 0.0);
            REQUIRE(std::isfinite(it.value()));
            sum += it.value();
            ++count;
        }
        INFO("row " << i);
        REQUIRE(count >= 1);
        REQUIRE(count <= k);
        REQUIRE(sum == Approx(1.0).epsilon(1e-9));
    }
}

double weight(const Weights& W, Eigen::Index row, int col) { return W.coeff(row, col); }

struct CharacterRun {
    Reference ref;
    Skeleton rig;
    Weights W; // in OBJ vertex order
};

CharacterRun run_character(const std::string& name, const HeatWeightsOptions& options = {}) {
    CharacterRun run{load_reference(autorig::test::shared_data("characters/" + name)), {}, {}};
    run.rig = template_on_reference(run.ref, template_skeleton(run.ref.template_name));
    const RepairedMesh rm = repair(run.ref.mesh);
    const Weights Wr = heat_weights(rm.V, rm.F, run.rig, options);
    run.W = weights_to_input(Wr, rm, run.ref.mesh.V, run.rig);
    return run;
}

} // namespace

TEST_CASE("two-bone capsule: each bone owns its middle, the blend is centred at the joint") {
    // Radius 0.15 for bones of length 1: the proportions of a limb.
    const TestMesh m = capsule(0.0, 2.0, 0.15);
    const Skeleton s = two_bones();
    const Weights W = heat_weights(m.V, m.F, s);
    REQUIRE(W.rows() == m.V.rows());
    REQUIRE(W.cols() == 3);
    check_rows(W, 4);
    REQUIRE(Eigen::MatrixXd(W).col(2).cwiseAbs().maxCoeff() == 0.0); // the tip owns nothing

    // Per height band: mean weight of the root bone.
    double below_sum = 0, above_sum = 0;
    int below_n = 0, above_n = 0;
    double lo_w = 0, hi_w = 0;
    int lo_n = 0, hi_n = 0;
    for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
        const double y = m.V(i, 1);
        if (std::abs(y - 0.5) < 0.02) {
            REQUIRE(weight(W, i, 0) >= 0.95);
        }
        if (std::abs(y - 1.5) < 0.02) {
            REQUIRE(weight(W, i, 1) >= 0.95);
        }
        // Symmetry of the blend about the joint at y = 1.
        if (std::abs(y - 0.9) < 0.02) below_sum += weight(W, i, 0), ++below_n;
        if (std::abs(y - 1.1) < 0.02) above_sum += weight(W, i, 1), ++above_n;
        if (std::abs(y - 0.97) < 0.02) lo_w += weight(W, i, 0), ++lo_n;
        if (std::abs(y - 1.03) < 0.02) hi_w += weight(W, i, 0), ++hi_n;
        if (std::abs(y - 1.0) < 1e-9) {
            CHECK(weight(W, i, 0) == Approx(0.5).margin(0.05));
        }
    }
    REQUIRE(below_n > 0);
    REQUIRE(above_n > 0);
    CHECK(below_sum / below_n == Approx(above_sum / above_n).margin(0.03));
    CHECK(below_sum / below_n > 0.5);
    // Monotone across the joint.
    CHECK(lo_w / lo_n > hi_w / hi_n);
}

TEST_CASE("separate pieces (eyes, a prop) all get weights") {
    TestMesh m = capsule(0.0, 2.0, 0.25);
    const TestMesh ball = capsule(0.0, 0.0, 1.0, 12, 0, 6); // a sphere of radius 1
    append(m, ball, {0.12, 1.8, 0.1}, 0.05);                // an eye inside the head end
    append(m, ball, {-0.12, 1.8, 0.1}, 0.05);               // the other eye
    append(m, ball, {1.5, 0.3, 0.0}, 0.2);                  // a prop outside
    // The eyes' and the prop's far sides see no bone through their own surface.
    const Skeleton s = two_bones();
    const Weights W = heat_weights(m.V, m.F, s);
    check_rows(W, 4);
    for (Eigen::Index i = 0; i < W.rows(); ++i) REQUIRE(W.row(i).sum() > 0.99);
}

TEST_CASE("a vertex that sees no bone takes the nearest bone") {
    // A closed box around the whole capsule: the bones are hidden behind the capsule's
    // surface from every box vertex, so no box vertex sees a bone.
    TestMesh m = capsule(0.0, 2.0, 0.25, 16, 16, 4);
    const TestMesh ball = capsule(0.0, 0.0, 1.0, 8, 0, 4);
    const Eigen::Index first_shell = m.V.rows();
    append(m, ball, {0.0, 1.0, 0.0}, 1.6);
    const Skeleton s = two_bones();
    const Weights W = heat_weights(m.V, m.F, s);
    check_rows(W, 4);
    // Shell vertices near the top are nearest to the upper bone.
    for (Eigen::Index i = first_shell; i < m.V.rows(); ++i) {
        if (m.V(i, 1) > 2.3) CHECK(weight(W, i, 1) > 0.5);
        if (m.V(i, 1) < -0.3) CHECK(weight(W, i, 0) > 0.5);
    }
}

TEST_CASE("degenerate triangles, duplicate and unused vertices do not poison the solve") {
    TestMesh m = capsule(0.0, 2.0, 0.25, 16, 32, 4);
    const Eigen::Index nv = m.V.rows(), nf = m.F.rows();
    m.V.conservativeResize(nv + 3, 3);
    m.V.row(nv) = m.V.row(5);                          // duplicate of a used vertex
    m.V.row(nv + 1) = Eigen::RowVector3d(0.1, 1.2, 0); // unused vertex inside
    m.V.row(nv + 2) = 0.5 * (m.V.row(7) + m.V.row(8)); // on an edge: a zero-area sliver
    m.F.conservativeResize(nf + 3, 3);
    m.F.row(nf) << 7, 8, static_cast<int>(nv + 2); // collinear
    m.F.row(nf + 1) << 5, static_cast<int>(nv), 6; // two coincident corners
    m.F.row(nf + 2) << 9, 9, 10;                   // repeated index
    const Skeleton s = two_bones();
    const Weights W = heat_weights(m.V, m.F, s);
    check_rows(W, 4);
    // The mesh away from the bad faces keeps the clean result.
    const TestMesh clean = capsule(0.0, 2.0, 0.25, 16, 32, 4);
    const Weights Wc = heat_weights(clean.V, clean.F, s);
    double max_diff = 0.0;
    for (Eigen::Index i = 0; i < clean.V.rows(); ++i)
        if (clean.V(i, 1) > 0.5) max_diff = std::max(max_diff, (W.row(i) - Wc.row(i)).cwiseAbs().sum());
    CHECK(max_diff < 0.05);
}

TEST_CASE("weights do not depend on the mesh's scale or on the thread count") {
    const TestMesh m = capsule(0.0, 2.0, 0.25, 24, 40, 6);
    Skeleton s = two_bones();
    HeatWeightsOptions one;
    one.threads = 1;
    const Weights W1 = heat_weights(m.V, m.F, s, one);
    HeatWeightsOptions two;
    two.threads = 2;
    const Weights W2 = heat_weights(m.V, m.F, s, two);
    REQUIRE((W1 - W2).norm() == 0.0);
    for (double scale : {0.01, 100.0}) {
        Skeleton ss = s;
        for (Joint& j : ss.joints) j.position = j.position * scale + Vec3(3, -2, 1) * scale;
        Points Vs = m.V * scale;
        Vs.rowwise() += Eigen::RowVector3d(3, -2, 1) * scale;
        const Weights Ws = heat_weights(Vs, m.F, ss);
        INFO("scale " << scale);
        CHECK((Eigen::MatrixXd(Ws) - Eigen::MatrixXd(W1)).cwiseAbs().maxCoeff() < 1e-6);
    }
}

TEST_CASE("options are validated and influences limited") {
    const TestMesh m = capsule(0.0, 2.0, 0.25, 16, 16, 4);
    const Skeleton s = two_bones();
    HeatWeightsOptions bad;
    bad.max_influences = 9;
    CHECK_THROWS_AS(heat_weights(m.V, m.F, s, bad), InputError);
    bad.max_influences = 0;
    CHECK_THROWS_AS(heat_weights(m.V, m.F, s, bad), InputError);
    bad = {};
    bad.heat_constant = 0.0;
    CHECK_THROWS_AS(heat_weights(m.V, m.F, s, bad), InputError);
    CHECK_THROWS_AS(heat_weights(m.V, m.F, Skeleton{}), InputError);

    // limit_influences keeps the largest and renormalizes.
    Weights W(1, 6);
    W.insert(0, 0) = 0.05;
    W.insert(0, 1) = 0.4;
    W.insert(0, 2) = 0.3;
    W.insert(0, 3) = 0.2;
    W.insert(0, 5) = 0.05;
    const Weights L = limit_influences(W, 2);
    CHECK(L.nonZeros() == 2);
    CHECK(L.coeff(0, 1) == Approx(0.4 / 0.7));
    CHECK(L.coeff(0, 2) == Approx(0.3 / 0.7));
}

TEST_CASE("CesiumMan: dominant body part agrees with the artist on >= 91% of the area") {
    if (!autorig::test::require_shared("characters")) return;
    const CharacterRun run = run_character("cesiumman");
    check_rows(run.W, 4);
    const PartMetrics pm = part_metrics(run.rig, run.W, run.ref);
    INFO("agreement " << pm.agreement << " l1 " << pm.l1);
    CHECK(pm.agreement >= 0.91);
    // The artist's weights on the artist's joints, renamed to the template joints they
    // map to, agree with themselves; with two parts swapped they do not.
    Skeleton artist = run.ref.skeleton;
    for (const auto& [tmpl, name] : run.ref.joint_map)
        if (!name.empty()) artist.joints[static_cast<std::size_t>(artist.find(name))].name = tmpl;
    CHECK(part_agreement(artist, run.ref.weights, run.ref) == Approx(1.0));
    std::swap(artist.joints[static_cast<std::size_t>(artist.find("leftUpperLeg"))].name,
              artist.joints[static_cast<std::size_t>(artist.find("rightUpperLeg"))].name);
    CHECK(part_agreement(artist, run.ref.weights, run.ref) < 0.95);
}

TEST_CASE("RiggedFigure: dominant body part agrees with the artist on >= 64% of the area") {
    if (!autorig::test::require_shared("characters")) return;
    const CharacterRun run = run_character("riggedfigure");
    check_rows(run.W, 4);
    const PartMetrics pm = part_metrics(run.rig, run.W, run.ref);
    INFO("agreement " << pm.agreement << " l1 " << pm.l1);
    CHECK(pm.agreement >= 0.64);
}

TEST_CASE("Fox: dominant body part agrees with the artist on >= 75% of the area") {
    if (!autorig::test::require_shared("characters")) return;
    const CharacterRun run = run_character("fox");
    check_rows(run.W, 4);
    const PartMetrics pm = part_metrics(run.rig, run.W, run.ref);
    INFO("agreement " << pm.agreement << " l1 " << pm.l1);
    CHECK(pm.agreement >= 0.75);
}

TEST_CASE("BrainStem (391 pieces, open, non-manifold): every vertex weighted, pieces follow their body part") {
    if (!autorig::test::require_shared("characters")) return;
    HeatWeightsOptions options;
    options.max_influences = 8;
    const CharacterRun run = run_character("brainstem", options);
    check_rows(run.W, 8);
    const PartMetrics pm = part_metrics(run.rig, run.W, run.ref);
    INFO("agreement " << pm.agreement << " l1 " << pm.l1);
    // The mesh is all pieces (the largest holds 3% of the area): each piece takes the
    // weights of the bone it sits on or around, as the artist bound it, on >= 85% of the
    // area. What disagrees is mostly balls around the hip and shoulder joints, which the
    // artist binds to the child bone and heat gives to the parent.
    CHECK(pm.agreement >= 0.85);
}
