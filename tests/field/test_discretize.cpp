// Discretization (stage 1): distance field, medial samples, sphere packing, graph.
#include "autorig/core/bvh.h"
#include "autorig/core/errors.h"
#include "autorig/core/winding_number.h"
#include "autorig/field/discretize.h"
#include "discretize_test_util.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

using namespace autorig;
using autorig::test::Shape;

namespace {

struct FieldCheck {
    double max_error = 0;        // over the inside points
    double max_error_coarse = 0; // over the inside points in leaves above the finest level
    double within_tolerance = 0; // fraction of inside points with error <= tolerance
    double finest = 0;           // finest cell size
    int inside_points = 0;
    int sign_checked = 0, sign_wrong = 0;
};

// Compares the field at random points with a brute-force distance and an independent
// inside test. Accuracy is a promise inside the mesh (outside, cells entirely outside are
// not refined); the sign is a promise everywhere.
FieldCheck check_field(const Shape& s, const DistanceField& field, const std::vector<Vec3>& points, double tolerance,
                       const std::function<bool(const Vec3&)>& inside) {
    FieldCheck out;
    int ok = 0;
    out.finest = field.cells()[0].box.sizes().x() / (1 << field.max_depth());
    for (const Vec3& p : points) {
        const double ud = test::brute_distance(s, p);
        const double d = field.distance(p);
        const bool in = inside(p);
        if (ud > tolerance) {
            ++out.sign_checked;
            if ((d < 0) != in) ++out.sign_wrong;
        }
        if (!in) continue;
        ++out.inside_points;
        const double err = std::abs(std::abs(d) - ud);
        out.max_error = std::max(out.max_error, err);
        int c = 0; // the leaf holding p
        while (field.cells()[c].first_child >= 0) {
            const Vec3 m = field.cells()[c].box.center();
            c = field.cells()[c].first_child + (p.x() >= m.x()) + 2 * (p.y() >= m.y()) + 4 * (p.z() >= m.z());
        }
        if (field.cells()[c].box.sizes().x() > 1.5 * out.finest)
            out.max_error_coarse = std::max(out.max_error_coarse, err);
        ok += err <= tolerance;
    }
    out.within_tolerance = out.inside_points ? double(ok) / out.inside_points : 0.0;
    return out;
}

void require_good_field(const FieldCheck& c, double tolerance) {
    INFO("inside points " << c.inside_points << ": max error " << c.max_error << ", coarse-leaf max error "
                          << c.max_error_coarse << ", within tolerance " << c.within_tolerance << "; wrong signs "
                          << c.sign_wrong << " of " << c.sign_checked);
    CHECK(c.inside_points >= 50);
    // Where the octree stopped refining, trilinear interpolation met the tolerance at
    // 19 points per cell; between them it may miss by a little more.
    CHECK(c.max_error_coarse <= 2.0 * tolerance);
    // Finest cells near creases of the distance (the medial surface) cannot refine further.
    CHECK(c.max_error <= c.finest);
    CHECK(c.within_tolerance >= 0.98);
    CHECK(c.sign_checked > 0);
    CHECK(c.sign_wrong == 0);
}

double distance_to_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
    const Vec3 d = b - a;
    const double t = std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
    return (p - (a + t * d)).norm();
}

} // namespace

TEST_CASE("fast winding number matches the exact sum", "[discretize]") {
    if (!autorig::test::require_shared("characters")) return;
    const Shape s = test::character("cesiumman");
    const WindingNumber w(s.V, s.F);
    double max_diff = 0;
    int disagree = 0;
    for (const Vec3& p : test::random_points(500, 7)) {
        const double fast = w(p), exact = w.exact(p);
        max_diff = std::max(max_diff, std::abs(fast - exact));
        disagree += (fast > 0.5) != (exact > 0.5);
    }
    // The far-field dipoles are an approximation; inside/outside must not change.
    CHECK(max_diff < 0.1);
    CHECK(disagree == 0);
    // Inside the torso and far outside.
    CHECK(w.exact(Vec3(0.5, 0.55, s.V.col(2).mean())) == Approx(1.0).margin(1e-6));
    CHECK(std::abs(w.exact(Vec3(2, 2, 2))) < 1e-6);
}

TEST_CASE("distance field matches brute force on a sphere", "[discretize]") {
    const Vec3 c(0.5, 0.5, 0.5);
    const double r = 0.4;
    const Shape s = test::sphere(c, r);
    DistanceFieldOptions o;
    const DistanceField field = build_distance_field(s.V, s.F, o);
    const auto points = test::random_points(3000, 1);
    require_good_field(
        check_field(s, field, points, o.tolerance, [&](const Vec3& p) { return test::brute_inside(s, p); }),
        o.tolerance);
    // The gradient points away from the centre.
    for (const Vec3& p : test::random_points(200, 2)) {
        if (std::abs((p - c).norm() - r) < 0.05 || (p - c).norm() < 0.05) continue;
        CHECK(field.gradient(p).normalized().dot((p - c).normalized()) > 0.95);
    }
}

TEST_CASE("distance field matches brute force on a torus", "[discretize]") {
    const Shape s = test::torus(Vec3(0.5, 0.5, 0.5), 0.3, 0.12);
    DistanceFieldOptions o;
    const DistanceField field = build_distance_field(s.V, s.F, o);
    require_good_field(check_field(s, field, test::random_points(3000, 3), o.tolerance,
                                   [&](const Vec3& p) { return test::brute_inside(s, p); }),
                       o.tolerance);
}

TEST_CASE("distance field matches brute force on a shared character", "[discretize]") {
    if (!autorig::test::require_shared("characters")) return;
    const Shape s = test::character("cesiumman");
    DistanceFieldOptions o;
    const DistanceField field = build_distance_field(s.V, s.F, o);
    // Uniform points, and points near the surface (the body fills little of its box).
    std::vector<Vec3> points = test::random_points(2000, 4);
    std::mt19937 rng(5);
    std::uniform_int_distribution<int> vertex(0, static_cast<int>(s.V.rows()) - 1);
    for (const Vec3& offset : test::random_points(2000, 6, -0.02, 0.02))
        points.push_back(s.V.row(vertex(rng)).transpose() + offset);
    require_good_field(
        check_field(s, field, points, o.tolerance, [&](const Vec3& p) { return test::brute_inside(s, p); }),
        o.tolerance);
}

TEST_CASE("the field keeps each corner's closest surface point, at the corner's exact distance", "[discretize]") {
    // The medial stage takes its gradients from these points instead of new queries.
    const Shape s = test::torus(Vec3(0.5, 0.5, 0.5), 0.3, 0.12, 48, 24);
    const DistanceField field = build_distance_field(s.V, s.F, {});
    const auto& closest = field.closest_points();
    REQUIRE(closest.size() == field.evaluations_);
    int checked = 0, off_surface = 0, wrong_distance = 0, wrong_value = 0;
    for (const auto& cell : field.cells()) {
        if (cell.first_child >= 0 || cell.depth != field.max_depth()) continue;
        if (checked >= 4000) break;
        for (int k = 0; k < 8; ++k) {
            const Vec3 corner(k & 1 ? cell.box.max().x() : cell.box.min().x(),
                              k & 2 ? cell.box.max().y() : cell.box.min().y(),
                              k & 4 ? cell.box.max().z() : cell.box.min().z());
            REQUIRE(cell.point[k] >= 0);
            REQUIRE(static_cast<std::size_t>(cell.point[k]) < closest.size());
            const Vec3& q = closest[static_cast<std::size_t>(cell.point[k])];
            const double exact = test::brute_distance(s, corner);
            if (test::brute_distance(s, q) > 1e-9) ++off_surface;
            if (std::abs((q - corner).norm() - exact) > 1e-9) ++wrong_distance;
            if (std::abs(std::abs(cell.corner[k]) - exact) > 1e-9) ++wrong_value;
            ++checked;
        }
    }
    CHECK(checked >= 1000);
    CHECK(off_surface == 0);
    CHECK(wrong_distance == 0);
    CHECK(wrong_value == 0);
}

TEST_CASE("medial samples of a capsule lie near its axis, of a sphere near its centre", "[discretize]") {
    const Vec3 c(0.5, 0.5, 0.5);
    const double finest = 1.0539 / 128; // the root cube's side over 2^max_depth
    {
        const double half = 0.3, r = 0.12;
        const Shape s = test::capsule(c, half, r);
        const Discretization d = discretize(s.V, s.F);
        REQUIRE(d.samples.points.rows() > 20);
        const Vec3 a = c - Vec3(half, 0, 0), b = c + Vec3(half, 0, 0);
        double worst = 0;
        for (int i = 0; i < d.samples.points.rows(); ++i)
            worst = std::max(worst, distance_to_segment(d.samples.points.row(i).transpose(), a, b));
        INFO("farthest capsule sample from the axis: " << worst);
        CHECK(worst < 2.5 * finest);
        // Samples cover the axis from end to end.
        double lo = 1, hi = 0;
        for (int i = 0; i < d.samples.points.rows(); ++i) {
            lo = std::min(lo, d.samples.points(i, 0));
            hi = std::max(hi, d.samples.points(i, 0));
        }
        CHECK(lo < a.x() + 0.05);
        CHECK(hi > b.x() - 0.05);
        CHECK(d.report.components == 1);
    }
    {
        const double r = 0.35;
        const Shape s = test::sphere(c, r);
        const Discretization d = discretize(s.V, s.F);
        REQUIRE(d.samples.points.rows() > 0);
        double worst = 0;
        for (int i = 0; i < d.samples.points.rows(); ++i)
            worst = std::max(worst, (d.samples.points.row(i).transpose() - c).norm());
        INFO("farthest sphere sample from the centre: " << worst);
        CHECK(worst < 2.5 * finest);
        // The biggest packed sphere is (nearly) the sphere itself.
        CHECK(d.graph.radii[0] == Approx(r).margin(2 * finest));
    }
}

TEST_CASE("packed spheres lie inside the mesh and the graph of a connected solid is connected", "[discretize]") {
    if (!autorig::test::require_shared("characters")) return;
    const std::vector<std::pair<std::string, Shape>> shapes = {
        {"torus", test::torus(Vec3(0.5, 0.5, 0.5), 0.3, 0.12)},
        {"capsule", test::capsule(Vec3(0.5, 0.5, 0.5), 0.3, 0.1)},
        {"cesiumman", test::character("cesiumman")}};
    for (const auto& [name, s] : shapes) {
        INFO(name);
        const Discretization d = discretize(s.V, s.F);
        const SphereGraph& g = d.graph;
        REQUIRE(g.centers.rows() > 3);
        for (int i = 0; i < g.centers.rows(); ++i) {
            const Vec3 p = g.centers.row(i).transpose();
            CHECK(test::brute_inside(s, p));
            // The sphere does not cross the surface.
            CHECK(g.radii[i] <= test::brute_distance(s, p) + 1e-9);
            if (i > 0) CHECK(g.radii[i] <= g.radii[i - 1]);
            // Packing: no centre inside an earlier (larger) sphere.
            for (int j = 0; j < i; ++j) CHECK((g.centers.row(j) - g.centers.row(i)).norm() >= g.radii[j]);
        }
        CHECK(d.report.components == 1);
        CHECK(std::all_of(g.component.begin(), g.component.end(), [](int c) { return c == 0; }));
        // Paths: finite, symmetric, at least the straight distance, triangle inequality along edges.
        for (int i = 0; i < g.centers.rows(); ++i)
            for (int j = 0; j < g.centers.rows(); ++j) {
                REQUIRE(std::isfinite(g.path(i, j)));
                CHECK(g.path(i, j) == g.path(j, i));
                CHECK(g.path(i, j) >= (g.centers.row(i) - g.centers.row(j)).norm() - 1e-12);
            }
        for (int i = 0; i < g.centers.rows(); ++i)
            for (int j : g.adjacency[i]) CHECK(g.path(i, j) <= (g.centers.row(i) - g.centers.row(j)).norm() + 1e-12);
    }
}

TEST_CASE("a torus's graph goes around the hole", "[discretize]") {
    const Shape s = test::torus(Vec3(0.5, 0.5, 0.5), 0.3, 0.1);
    const Discretization d = discretize(s.V, s.F);
    const SphereGraph& g = d.graph;
    // Two spheres on opposite sides of the ring: the path goes along the ring (about pi R),
    // not across the hole (2 R).
    int a = 0, b = 0;
    for (int i = 0; i < g.centers.rows(); ++i) {
        if (g.centers(i, 0) < g.centers(a, 0)) a = i;
        if (g.centers(i, 0) > g.centers(b, 0)) b = i;
    }
    CHECK(g.path(a, b) > 0.85 * M_PI * 0.3);
    for (int i = 0; i < g.centers.rows(); ++i)
        CHECK(std::abs((g.centers.row(i).head<2>() - Eigen::RowVector2d(0.5, 0.5)).norm() - 0.3) < 0.03);
}

TEST_CASE("an open mesh gives nearly the same inside/outside as the closed one", "[discretize]") {
    if (!autorig::test::require_shared("characters")) return;
    const Shape closed = test::character("cesiumman");
    // Cut a hole: drop the faces near the top of the head.
    int top = 0;
    for (int i = 0; i < closed.V.rows(); ++i)
        if (closed.V(i, 1) > closed.V(top, 1)) top = i;
    const Vec3 centre = closed.V.row(top).transpose();
    std::vector<int> kept;
    for (int f = 0; f < closed.F.rows(); ++f) {
        const Vec3 m =
            (closed.V.row(closed.F(f, 0)) + closed.V.row(closed.F(f, 1)) + closed.V.row(closed.F(f, 2))) / 3.0;
        if ((m - centre).norm() > 0.03) kept.push_back(f);
    }
    REQUIRE(kept.size() < static_cast<std::size_t>(closed.F.rows()));
    Shape open{closed.V, Triangles(static_cast<int>(kept.size()), 3)};
    for (std::size_t k = 0; k < kept.size(); ++k) open.F.row(static_cast<int>(k)) = closed.F.row(kept[k]);

    const DistanceField fc = build_distance_field(closed.V, closed.F);
    const DistanceField fo = build_distance_field(open.V, open.F);
    int same = 0, total = 0, inside_closed = 0;
    for (const Vec3& p : test::random_points(20000, 11)) {
        const double dc = fc.distance(p);
        if (std::abs(dc) < 0.003) continue; // sign is ill-defined on the surface
        ++total;
        inside_closed += dc < 0;
        same += (dc < 0) == (fo.distance(p) < 0);
    }
    INFO("agreement " << same << " of " << total << ", inside " << inside_closed);
    CHECK(inside_closed > 100);
    CHECK(same >= 0.995 * total);
    // The skeleton's graph survives the hole.
    const Discretization d = discretize(open.V, open.F);
    CHECK(d.report.components == 1);
    CHECK(d.graph.centers.rows() > 20);
}

TEST_CASE("discretization does not depend on the thread count", "[discretize]") {
    if (!autorig::test::require_shared("characters")) return;
    const Shape s = test::character("cesiumman");
    DiscretizeOptions one, two;
    one.threads = 1;
    two.threads = 2;
    StageTimes times;
    const Discretization a = discretize(s.V, s.F, one);
    const Discretization b = discretize(s.V, s.F, two, nullptr, &times);
    REQUIRE(a.field.cells().size() == b.field.cells().size());
    for (std::size_t c = 0; c < a.field.cells().size(); ++c) {
        CHECK(a.field.cells()[c].corner == b.field.cells()[c].corner);
        CHECK(a.field.cells()[c].first_child == b.field.cells()[c].first_child);
    }
    CHECK(a.samples.points == b.samples.points);
    CHECK(a.graph.centers == b.graph.centers);
    CHECK(a.graph.adjacency == b.graph.adjacency);
    CHECK(a.graph.path == b.graph.path);
    // Every phase was timed.
    std::vector<std::string> names;
    for (const auto& e : times.entries) names.push_back(e.first);
    CHECK(names ==
          std::vector<std::string>{"winding_number", "bvh", "distance_field", "medial", "sphere_packing", "graph"});
}

TEST_CASE("small separate pieces are reported, not fatal, bad options are InputErrors", "[discretize]") {
    // A big capsule and a small far-away ball (an "eye").
    Shape body = test::capsule(Vec3(0.45, 0.5, 0.5), 0.3, 0.12);
    const Shape eye = test::sphere(Vec3(0.5, 0.85, 0.5), 0.04, 16, 32);
    const int nv = static_cast<int>(body.V.rows()), nf = static_cast<int>(body.F.rows());
    body.V.conservativeResize(nv + eye.V.rows(), 3);
    body.V.bottomRows(eye.V.rows()) = eye.V;
    body.F.conservativeResize(nf + eye.F.rows(), 3);
    body.F.bottomRows(eye.F.rows()) = eye.F.array() + nv;
    std::vector<std::string> warnings;
    Progress progress;
    progress.on_log = [&](LogLevel level, const std::string& msg) {
        if (level == LogLevel::Warning) warnings.push_back(msg);
    };
    DiscretizeOptions o;
    o.source = "body+eye";
    const Discretization d = discretize(body.V, body.F, o, &progress);
    CHECK(d.report.components >= 2);
    REQUIRE(!d.report.small_piece_spheres.empty());
    CHECK(d.report.main_spheres > d.report.small_piece_spheres[0]);
    REQUIRE(warnings.size() == 1);
    CHECK(warnings[0].find("body+eye") != std::string::npos);
    // The main body is component 0: its spheres are on the capsule's axis.
    for (int i = 0; i < d.graph.centers.rows(); ++i)
        if (d.graph.component[i] == 0) CHECK(std::abs(d.graph.centers(i, 1) - 0.5) < 0.03);

    DistanceFieldOptions bad;
    bad.max_depth = 0;
    CHECK_THROWS_AS(build_distance_field(body.V, body.F, bad), InputError);
    CHECK_THROWS_AS(discretize(body.V, Triangles(0, 3)), InputError);
}

TEST_CASE("a piece inside another one does not bound the body", "[discretize]") {
    // A capsule with a ball inside it, around its axis (an eye in a head, a plate in a robot).
    Shape body = test::capsule(Vec3(0.5, 0.5, 0.5), 0.3, 0.12);
    const Shape inner = test::sphere(Vec3(0.5, 0.5, 0.5), 0.05, 16, 32);
    const int nv = static_cast<int>(body.V.rows()), nf = static_cast<int>(body.F.rows());
    body.V.conservativeResize(nv + inner.V.rows(), 3);
    body.V.bottomRows(inner.V.rows()) = inner.V;
    body.F.conservativeResize(nf + inner.F.rows(), 3);
    body.F.bottomRows(inner.F.rows()) = inner.F.array() + nv;

    const Discretization d = discretize(body.V, body.F);
    CHECK(d.report.mesh_pieces == 2);
    CHECK(d.report.interior_faces == static_cast<std::size_t>(inner.F.rows()));
    CHECK(d.report.components == 1);
    // Largest sphere centred near the inner ball: with the ball's faces dropped it is as
    // thick as the capsule; with them kept, the ball's surface limits it.
    auto largest_near_centre = [](const SphereGraph& g) {
        double r = 0;
        for (int i = 0; i < g.centers.rows(); ++i)
            if ((g.centers.row(i).transpose() - Vec3(0.5, 0.5, 0.5)).norm() < 0.06) r = std::max(r, g.radii[i]);
        return r;
    };
    CHECK(largest_near_centre(d.graph) == Approx(0.12).margin(0.012));
    DiscretizeOptions keep;
    keep.drop_interior_faces = false;
    const Discretization k = discretize(body.V, body.F, keep);
    CHECK(k.report.interior_faces == 0);
    CHECK(largest_near_centre(k.graph) < 0.06);
}

namespace {
test::Shape join_shapes(test::Shape a, const test::Shape& b) {
    const int nv = static_cast<int>(a.V.rows()), nf = static_cast<int>(a.F.rows());
    a.V.conservativeResize(nv + b.V.rows(), 3);
    a.V.bottomRows(b.V.rows()) = b.V;
    a.F.conservativeResize(nf + b.F.rows(), 3);
    a.F.bottomRows(b.F.rows()) = b.F.array() + nv;
    return a;
}
} // namespace

TEST_CASE("pieces that nearly touch are bridged into one body, far pieces are not", "[discretize]") {
    // Two capsules end to end along x (an upper arm and a forearm modelled apart).
    const double r = 0.08, half = 0.15;
    auto pair_with_gap = [&](double gap) {
        const double reach = half + r; // centre to tip
        const Vec3 left(0.5 - 0.5 * gap - reach, 0.5, 0.5), right(0.5 + 0.5 * gap + reach, 0.5, 0.5);
        return join_shapes(test::capsule(left, half, r), test::capsule(right, half, r));
    };
    const test::Shape near = pair_with_gap(0.01);
    const Discretization dn = discretize(near.V, near.F);
    CHECK(dn.report.mesh_pieces == 2);
    CHECK(dn.report.components == 1);
    CHECK(dn.report.bridges >= 1);
    // Every bridge joins the two capsules and stays short: no shortcut within a piece.
    const auto& g = dn.graph;
    for (int i = 0; i < g.centers.rows(); ++i)
        for (int j : g.adjacency[i])
            CHECK((g.centers.row(i) - g.centers.row(j)).norm() < g.radii[i] + g.radii[j] + 0.08);
    // Path from one far tip to the other runs along the axis: about the distance between them.
    int a = 0, b = 0;
    for (int i = 0; i < g.centers.rows(); ++i) {
        if (g.centers(i, 0) < g.centers(a, 0)) a = i;
        if (g.centers(i, 0) > g.centers(b, 0)) b = i;
    }
    const double straight = (g.centers.row(a) - g.centers.row(b)).norm();
    CHECK(std::isfinite(g.path(a, b)));
    CHECK(g.path(a, b) < 1.2 * straight);

    const test::Shape far = pair_with_gap(0.1);
    const Discretization df = discretize(far.V, far.F);
    CHECK(df.report.components == 2);
    CHECK(df.report.bridges == 0);
    DiscretizeOptions off;
    off.graph.bridge_gap = 0.0;
    off.graph.detached_volume = 0.0; // else the two, equal in size, are linked by one edge
    CHECK(discretize(near.V, near.F, off).report.components == 2);
    off.graph.detached_volume = 0.01;
    const Discretization linked = discretize(near.V, near.F, off);
    CHECK(linked.report.components == 1);
    CHECK(linked.report.links == 1);
}

TEST_CASE("a large piece a little beyond a bridge is linked to the body and a small one is not", "[discretize]") {
    // Two capsules end to end (an upper arm and a forearm whose plates came apart in a
    // pose), 0.04 apart: more than bridge_gap outside, within bridge_reach. A small ball
    // as far from the body (an eye, under 1% of the body's volume) stays apart.
    const double r = 0.08, half = 0.15, gap = 0.04, reach = half + r;
    const Vec3 left(0.5 - 0.5 * gap - reach, 0.5, 0.5), right(0.5 + 0.5 * gap + reach, 0.5, 0.5);
    test::Shape s = join_shapes(test::capsule(left, half, r), test::capsule(right, half, r));
    s = join_shapes(s, test::sphere(Vec3(0.3, 0.5 + r + gap + 0.02, 0.5), 0.02, 16, 32));
    const Discretization d = discretize(s.V, s.F);
    CHECK(d.report.mesh_pieces == 3);
    CHECK(d.report.bridges == 0);
    CHECK(d.report.links == 1);
    CHECK(d.report.components == 2);
    const auto& g = d.graph;
    int a = 0, b = 0;
    for (int i = 0; i < g.centers.rows(); ++i) {
        if (g.component[i] == 0 && g.centers(i, 0) < g.centers(a, 0)) a = i;
        if (g.component[i] == 0 && g.centers(i, 0) > g.centers(b, 0)) b = i;
        // The ball's spheres are the small piece.
        if (g.centers(i, 1) > 0.5 + r) CHECK(g.component[i] == 1);
    }
    // Tip to tip along the axis, through the one link.
    CHECK(g.centers(a, 0) < 0.5 - reach);
    CHECK(g.centers(b, 0) > 0.5 + reach);
    CHECK(g.path(a, b) < 1.2 * (g.centers.row(a) - g.centers.row(b)).norm());
    // The link is one edge between the two capsules' facing ends.
    int crossing = 0;
    for (int i = 0; i < g.centers.rows(); ++i)
        for (int j : g.adjacency[i])
            if (j > i && (g.centers(i, 0) < 0.5) != (g.centers(j, 0) < 0.5)) ++crossing;
    CHECK(crossing == 1);

    DiscretizeOptions off;
    off.graph.detached_volume = 0.0;
    const Discretization o = discretize(s.V, s.F, off);
    CHECK(o.report.links == 0);
    CHECK(o.report.components == 3);
}

TEST_CASE("a robot of 391 open plates gives one main body", "[discretize]") {
    if (!autorig::test::require_shared("characters")) return;
    const test::Shape s = test::character("brainstem");
    const Discretization d = discretize(s.V, s.F);
    CHECK(d.report.mesh_pieces == 391);
    // Nearly every sphere in the main body (before bridging: 288 of 737).
    CHECK(d.report.main_spheres >= 0.95 * d.report.spheres);
    // The main body spans the character: from the feet to the head and hand to hand.
    Eigen::AlignedBox3d mesh_box(s.V.colwise().minCoeff().transpose(), s.V.colwise().maxCoeff().transpose());
    Eigen::AlignedBox3d main_box;
    for (int i = 0; i < d.graph.centers.rows(); ++i)
        if (d.graph.component[i] == 0) main_box.extend(Vec3(d.graph.centers.row(i).transpose()));
    CHECK(main_box.sizes().y() > 0.8 * mesh_box.sizes().y());
    CHECK(main_box.sizes().x() > 0.8 * mesh_box.sizes().x());
}

TEST_CASE("the inside of a lattice read leaf by leaf is inside() at every point", "[discretize]") {
    // A torus has leaves of every kind (all in, all out, crossing the surface), and the
    // lattice's points fall on leaf faces and on the root's upper faces as well as inside.
    const Shape s = test::torus(Vec3(0.5, 0.5, 0.5), 0.3, 0.12);
    const DistanceField field = build_distance_field(s.V, s.F, {});
    const Eigen::AlignedBox3d& root = field.cells()[0].box;
    const Vec3 step = root.sizes() / 64.0;  // points on the finest leaves' faces
    const Eigen::Vector3i dims(65, 61, 70); // past the root's upper faces in z
    const std::vector<char> in = inside_lattice(field, root.min(), step, dims);
    REQUIRE(in.size() == static_cast<std::size_t>(dims.prod()));
    std::size_t mismatched = 0, inside = 0;
    for (int i = 0; i < dims.x(); ++i)
        for (int j = 0; j < dims.y(); ++j)
            for (int k = 0; k < dims.z(); ++k) {
                const Vec3 p = root.min() + Vec3(i * step.x(), j * step.y(), k * step.z());
                const char got = in[(static_cast<std::size_t>(i) * dims.y() + j) * dims.z() + k];
                mismatched += got != (field.inside(p) ? 1 : 0);
                inside += got;
            }
    CHECK(mismatched == 0);
    CHECK(inside > 1000); // the tube is there
    // An odd step and origin, off the leaves' faces.
    const Vec3 o = root.min() + Vec3(0.013, 0.007, 0.021);
    const Vec3 st(0.0111, 0.0097, 0.0123);
    const Eigen::Vector3i d2(80, 90, 70);
    const std::vector<char> in2 = inside_lattice(field, o, st, d2);
    mismatched = 0;
    for (int i = 0; i < d2.x(); ++i)
        for (int j = 0; j < d2.y(); ++j)
            for (int k = 0; k < d2.z(); ++k)
                mismatched += in2[(static_cast<std::size_t>(i) * d2.y() + j) * d2.z() + k] !=
                              (field.inside(o + Vec3(i * st.x(), j * st.y(), k * st.z())) ? 1 : 0);
    CHECK(mismatched == 0);
}
