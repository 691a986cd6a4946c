// Discretization (stage 1): distance field, medial samples, sphere packing, graph.
#include "autorig/bvh.h"
#include "autorig/discretize.h"
#include "autorig/errors.h"
#include "autorig/winding_number.h"
#include "discretize_test_util.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

using namespace autorig;
using autorig::test::Shape;

namespace {

struct FieldCheck {
    double max_error = 0;        // over all points
    double max_error_coarse = 0; // over points in leaves above the finest level
    double within_tolerance = 0; // fraction of points with error <= tolerance
    int sign_checked = 0, sign_wrong = 0;
};

// Compares the field at random points with a brute-force distance and an independent inside test.
FieldCheck check_field(const Shape& s, const DistanceField& field, const std::vector<Vec3>& points, double tolerance,
                       const std::function<bool(const Vec3&)>& inside) {
    FieldCheck out;
    int ok = 0;
    const double finest = 1.0 / (1 << field.max_depth());
    for (const Vec3& p : points) {
        const double ud = test::brute_distance(s, p);
        const double d = field.distance(p);
        const double err = std::abs(std::abs(d) - ud);
        out.max_error = std::max(out.max_error, err);
        // Leaf size at p: find it by descending the cells.
        int c = 0;
        while (field.cells()[c].first_child >= 0) {
            const Vec3 m = field.cells()[c].box.center();
            c = field.cells()[c].first_child + (p.x() >= m.x()) + 2 * (p.y() >= m.y()) + 4 * (p.z() >= m.z());
        }
        if (field.cells()[c].box.sizes().x() > 1.5 * finest) out.max_error_coarse = std::max(out.max_error_coarse, err);
        ok += err <= tolerance;
        if (ud > tolerance) {
            ++out.sign_checked;
            if ((d < 0) != inside(p)) ++out.sign_wrong;
        }
    }
    out.within_tolerance = double(ok) / points.size();
    return out;
}

void require_good_field(const FieldCheck& c, double tolerance) {
    INFO("max error " << c.max_error << ", coarse-leaf max error " << c.max_error_coarse << ", within tolerance "
                      << c.within_tolerance << ", wrong signs " << c.sign_wrong << " of " << c.sign_checked);
    // Where the octree stopped refining, trilinear interpolation met the tolerance at
    // 19 points per cell; between them it may miss by a little more.
    CHECK(c.max_error_coarse <= 2.0 * tolerance);
    // Finest cells near creases of the distance (the medial surface) cannot refine further.
    CHECK(c.max_error <= 1.0 / 128.0);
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
    require_good_field(check_field(s, field, points, o.tolerance, [&](const Vec3& p) { return test::brute_inside(s, p); }),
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
    const Shape s = test::character("cesiumman");
    DistanceFieldOptions o;
    const DistanceField field = build_distance_field(s.V, s.F, o);
    require_good_field(check_field(s, field, test::random_points(3000, 4), o.tolerance,
                                   [&](const Vec3& p) { return test::brute_inside(s, p); }),
                       o.tolerance);
}
