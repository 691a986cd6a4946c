// Template proportions from the shape (shape_proportions.h) on the project's own example
// character, whose joints are known: the measured crotch and neck sit at its hips and
// head, big-headed figures embed with them, and unsure shapes keep the template.
#include "autorig/embed/shape_proportions.h"

#include "autorig/embed/embedding.h"
#include "autorig/embed/refinement.h"
#include "autorig/embed/templates.h"
#include "autorig/field/discretize.h"
#include "autorig/pipeline/pipeline.h"
#include "autorig/pipeline/prepare_mesh.h"
#include "autorig/prep/normalize.h"
#include "autorig/prep/repair.h"
#include "autorig/tools/example_character.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

using namespace autorig;

namespace {

struct Figure {
    ExampleCharacter ch;
    RepairedMesh mesh;
    Frame frame;
    Points U;
    Discretization disc;
    Eigen::AlignedBox3d bounds;

    // Height of an input-frame point as a fraction of the figure's, from its lowest point.
    double level(const Vec3& input) const { return (frame.to_unit(input).y() - bounds.min().y()) / bounds.sizes().y(); }
    double level(const std::string& joint) const {
        return level(ch.skeleton.joints[static_cast<std::size_t>(ch.skeleton.find(joint))].position);
    }
};

Figure figure(const ExampleCharacterOptions& opt) {
    Figure f;
    f.ch = example_character(opt);
    f.mesh = repair(f.ch.mesh);
    NormalizeOptions no;
    no.up = Axis::PosY;
    no.forward = Axis::PosZ;
    f.frame = normalize(f.mesh.V, no);
    f.U = f.frame.to_unit(f.mesh.V);
    f.disc = discretize(f.U, f.mesh.F);
    f.bounds = Eigen::AlignedBox3d(f.U.colwise().minCoeff().transpose(), f.U.colwise().maxCoeff().transpose());
    return f;
}

ExampleCharacterOptions big_headed() {
    ExampleCharacterOptions o;
    o.head_scale = 2.5;
    return o;
}

// The largest distance of an embedded joint from the figure's true joint, over its height.
double worst_joint_error(const Figure& f, const Skeleton& templ, const ShapeProportions* shape) {
    Embedding e;
    const Points unit = embed_and_refine(f.U, f.mesh.F, f.disc, templ, f.bounds, EmbeddingOptions{},
                                         RefinementOptions{}, &e, nullptr, nullptr, shape);
    double worst = 0.0;
    for (std::size_t j = 0; j < templ.joints.size(); ++j) {
        const int t = f.ch.skeleton.find(templ.joints[j].name);
        if (t < 0 || templ.joints[j].tip) continue;
        const Vec3 truth = f.frame.to_unit(f.ch.skeleton.joints[static_cast<std::size_t>(t)].position);
        const double d = (unit.row(static_cast<Eigen::Index>(j)).transpose() - truth).norm() / f.bounds.sizes().y();
        worst = std::max(worst, d);
    }
    return worst;
}

} // namespace

TEST_CASE("shape proportions: crotch and neck at the hips and head of normal and big-headed figures") {
    for (const double head : {1.0, 1.8, 2.5}) {
        for (const double arms : {0.0, 30.0}) {
            ExampleCharacterOptions o;
            o.head_scale = head;
            o.arm_angle = arms;
            const Figure f = figure(o);
            ShapeProportions sp;
            const Skeleton fitted = fit_template_to_shape(template_skeleton("human"), f.disc.field, f.bounds, {}, &sp);
            INFO("head scale " << head << ", arms " << arms << " degrees down: " << sp.note);
            INFO("crotch " << sp.crotch << " hips " << f.level("hips") << " thighs " << f.level("leftUpperLeg")
                           << "; neck " << sp.neck << " head " << f.level("head"));
            REQUIRE(sp.crotch_found);
            REQUIRE(sp.neck_found);
            REQUIRE(sp.applied);
            // The legs join near the thighs' roots, below the hips joint; the neck is
            // narrowest just below the skull base.
            CHECK(sp.crotch == Approx(f.level("leftUpperLeg")).margin(0.05));
            CHECK(sp.crotch < f.level("hips"));
            CHECK(sp.neck == Approx(f.level("head")).margin(0.05));
            CHECK(sp.neck < f.level("head"));
            // The fitted template's hips and head near the figure's.
            const auto at = [&](const char* joint) {
                return fitted.joints[static_cast<std::size_t>(fitted.find(joint))].position.y();
            };
            CHECK(at("hips") == Approx(f.level("hips")).margin(0.05));
            CHECK(at("head") == Approx(f.level("head")).margin(0.05));
        }
    }
}

TEST_CASE("shape proportions: big-headed figures embed with them") {
    // The generator's big-headed figures also embed without the rule (the adult template's
    // limbs find their roots on these clean primitives), so this checks that the rule, and
    // the hips pinned at its height, keep every joint within a tenth of the height.
    ExampleCharacterOptions thin = big_headed();
    thin.limb_thickness = 0.6;
    thin.leg_spread = 15;
    for (const ExampleCharacterOptions& o : {big_headed(), thin}) {
        const Figure f = figure(o);
        ShapeProportions sp;
        const Skeleton fitted = fit_template_to_shape(template_skeleton("human"), f.disc.field, f.bounds, {}, &sp);
        REQUIRE(sp.applied);
        CHECK(worst_joint_error(f, fitted, &sp) < 0.10);
    }
}

TEST_CASE("shape proportions: templates other than a biped are left as they are") {
    const Figure f = figure(ExampleCharacterOptions{});
    for (const char* name : {"quadruped", "horse", "centaur"}) {
        const Skeleton templ = template_skeleton(name);
        ShapeProportions sp;
        const Skeleton out = fit_template_to_shape(templ, f.disc.field, f.bounds, {}, &sp);
        CHECK_FALSE(sp.applied);
        for (std::size_t j = 0; j < templ.joints.size(); ++j) CHECK(out.joints[j].position == templ.joints[j].position);
    }
}

TEST_CASE("shape proportions: a shape with no legs apart leaves the template unchanged") {
    // A closed box: a robe or legs that touch show no crotch.
    Mesh box;
    box.V.resize(8, 3);
    for (int k = 0; k < 8; ++k) box.V.row(k) = Vec3(0.3 * (k & 1), 1.0 * (k >> 1 & 1), 0.2 * (k >> 2 & 1)).transpose();
    box.F.resize(12, 3);
    box.F << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5;
    Frame frame;
    frame.center = Vec3(0.15, 0.5, 0.1);
    const Points U = frame.to_unit(box.V);
    const DistanceField field = build_distance_field(U, box.F);
    const Eigen::AlignedBox3d bounds(U.colwise().minCoeff().transpose(), U.colwise().maxCoeff().transpose());
    const Skeleton templ = template_skeleton("human");
    ShapeProportions sp;
    const Skeleton out = fit_template_to_shape(templ, field, bounds, {}, &sp);
    CHECK_FALSE(sp.crotch_found);
    CHECK_FALSE(sp.applied);
    CHECK_FALSE(sp.note.empty());
    for (std::size_t j = 0; j < templ.joints.size(); ++j) CHECK(out.joints[j].position == templ.joints[j].position);
}

namespace {

// A four-legged animal of overlapping boxes (+Y up, facing +Z, 1 tall with the default
// legs), its legs `legs` tall with centres at z = -half_spacing (hind) and +half_spacing
// (front), optionally with a tail hanging low behind.
Mesh box_animal(bool tail, double half_spacing = 0.475, double legs = 0.55) {
    Mesh m;
    const double d = half_spacing, b = legs - 0.05; // the body's underside
    std::vector<std::pair<Vec3, Vec3>> boxes{
        {{-0.15, b, -d - 0.125}, {0.15, b + 0.3, d + 0.125}},    // body
        {{-0.1, b + 0.2, d + 0.075}, {0.1, b + 0.5, d + 0.375}}, // head
    };
    for (const double x : {-1.0, 1.0})
        for (const double z : {-d, d}) boxes.push_back({{x * 0.13, 0.0, z - 0.075}, {x * 0.05, legs, z + 0.075}});
    if (tail) {
        boxes.push_back({{-0.03, 0.55, -d - 0.325}, {0.03, 0.65, -d - 0.075}});
        boxes.push_back({{-0.03, 0.15, -d - 0.325}, {0.03, 0.6, -d - 0.245}});
    }
    m.V.resize(static_cast<Eigen::Index>(8 * boxes.size()), 3);
    m.F.resize(static_cast<Eigen::Index>(12 * boxes.size()), 3);
    const int faces[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                              {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
    for (std::size_t b = 0; b < boxes.size(); ++b) {
        const Vec3 lo = boxes[b].first.cwiseMin(boxes[b].second), hi = boxes[b].first.cwiseMax(boxes[b].second);
        for (int k = 0; k < 8; ++k)
            m.V.row(static_cast<Eigen::Index>(8 * b + k)) =
                Vec3(k & 1 ? hi.x() : lo.x(), k >> 1 & 1 ? hi.y() : lo.y(), k >> 2 & 1 ? hi.z() : lo.z()).transpose();
        for (int f = 0; f < 12; ++f)
            for (int c = 0; c < 3; ++c)
                m.F(static_cast<Eigen::Index>(12 * b + f), c) = static_cast<int>(8 * b) + faces[f][c];
    }
    return m;
}

} // namespace

namespace {

struct BoxAnimal {
    Frame frame;
    Points U;
    Mesh mesh;
    Eigen::AlignedBox3d bounds;
};

BoxAnimal unit_box_animal(bool tail, double half_spacing, double legs = 0.55) {
    BoxAnimal a;
    a.mesh = box_animal(tail, half_spacing, legs);
    const Vec3 lo = a.mesh.V.colwise().minCoeff().transpose(), hi = a.mesh.V.colwise().maxCoeff().transpose();
    a.frame.center = 0.5 * (lo + hi);
    a.frame.scale = 1.0 / (hi - lo).maxCoeff();
    a.U = a.frame.to_unit(a.mesh.V);
    a.bounds = Eigen::AlignedBox3d(a.U.colwise().minCoeff().transpose(), a.U.colwise().maxCoeff().transpose());
    return a;
}

// Mean z of a leg's lowest two joints (hock or wrist, foot tip), as legs_along_z reads them.
double leg_z(const Skeleton& s, const char* leg) {
    const std::string l(leg);
    return 0.5 * (s.joints[static_cast<std::size_t>(s.find(l + "Foot"))].position.z() +
                  s.joints[static_cast<std::size_t>(s.find(l + "FootTip"))].position.z());
}

double template_height(const Skeleton& s) {
    double lo = 1e300, hi = -1e300;
    for (const Joint& j : s.joints) lo = std::min(lo, j.position.y()), hi = std::max(hi, j.position.y());
    return hi - lo;
}

} // namespace

TEST_CASE("shape proportions: a four-legged shape's legs are measured and the template spaced to them") {
    // A compact body and one twice as long (a dachshund's or a sauropod's build), with or
    // without a low tail that must not be read as a leg.
    for (const double d : {0.475, 1.0})
        for (const bool tail : {false, true}) {
            const BoxAnimal a = unit_box_animal(tail, d);
            const DistanceField field = build_distance_field(a.U, a.mesh.F);
            for (const char* name : {"quadruped", "horse"}) {
                const Skeleton templ = template_skeleton(name);
                ShapeProportions sp;
                const Skeleton out = fit_template_to_shape(templ, field, a.bounds, {}, &sp);
                INFO(name << " half spacing " << d << (tail ? " with a tail: " : ": ") << sp.note);
                REQUIRE(sp.legs_found);
                const double h = a.bounds.sizes().y();
                CHECK(std::abs(sp.hind_z - a.frame.to_unit(Vec3(0, 0, -d)).z()) < 0.02 * h);
                CHECK(std::abs(sp.front_z - a.frame.to_unit(Vec3(0, 0, d)).z()) < 0.02 * h);
                // Drawn at the embedding's scale, the spaced template's legs stand as far apart
                // as the shape's (or as far as the factor may go, or as the template's when it
                // would lengthen by less than a stride explains); the head no farther ahead of
                // the front legs than the mesh reaches; heights and widths are the template's.
                REQUIRE(sp.applied);
                const ShapeProportionsOptions o;
                const double scale = o.template_scale * h / template_height(templ);
                const double spacing = (leg_z(out, "leftFront") - leg_z(out, "leftHind")) * scale;
                const double wanted =
                    (sp.front_z - sp.hind_z) / ((leg_z(templ, "leftFront") - leg_z(templ, "leftHind")) * scale);
                if (wanted > 1.0 && wanted < o.min_lengthening) {
                    CHECK(sp.stretch == 1.0);
                } else if (wanted < o.max_stretch) {
                    CHECK(sp.stretch == Approx(wanted).epsilon(1e-9));
                    CHECK(spacing == Approx(sp.front_z - sp.hind_z).epsilon(1e-9));
                } else {
                    CHECK(spacing < sp.front_z - sp.hind_z);
                }
                const double head = out.joints[static_cast<std::size_t>(out.find("head"))].position.z();
                CHECK((head - leg_z(out, "leftFront")) * scale <= a.bounds.max().z() - (sp.hind_z + spacing) + 1e-9);
                for (std::size_t j = 0; j < templ.joints.size(); ++j) {
                    CHECK(out.joints[j].position.x() == templ.joints[j].position.x());
                    CHECK(out.joints[j].position.y() == templ.joints[j].position.y());
                }
            }
        }
}

TEST_CASE("shape proportions: the spacing along the legs is bounded, and only four-legged templates get it") {
    const BoxAnimal a = unit_box_animal(false, 1.0);
    const DistanceField field = build_distance_field(a.U, a.mesh.F);
    const Skeleton templ = template_skeleton("quadruped");
    const double template_spacing = leg_z(templ, "leftFront") - leg_z(templ, "leftHind");
    ShapeProportionsOptions o;
    o.max_stretch = 1.5;
    ShapeProportions sp;
    const Skeleton out = fit_template_to_shape(templ, field, a.bounds, o, &sp);
    REQUIRE(sp.legs_found);
    CHECK(sp.stretch == Approx(1.5));
    CHECK(leg_z(out, "leftFront") - leg_z(out, "leftHind") == Approx(1.5 * template_spacing));
    for (std::size_t j = 0; j < templ.joints.size(); ++j) {
        CHECK(out.joints[j].position.x() == templ.joints[j].position.x());
        CHECK(out.joints[j].position.y() == templ.joints[j].position.y());
    }
    // A lengthening within what a stride makes of the legs' centres keeps the spacing.
    o.max_stretch = 3.0;
    o.min_lengthening = 10.0;
    ShapeProportions kept;
    const Skeleton same = fit_template_to_shape(templ, field, a.bounds, o, &kept);
    CHECK(kept.stretch == 1.0);
    CHECK(leg_z(same, "leftFront") - leg_z(same, "leftHind") == Approx(template_spacing));
    // A biped template is no four-legged one: no legs are measured along z.
    const Skeleton human = template_skeleton("human");
    ShapeProportions hp;
    (void)fit_template_to_shape(human, field, a.bounds, {}, &hp);
    CHECK_FALSE(hp.legs_found);
}

TEST_CASE("shape proportions: the pipeline puts a four-legged shape's hips and front legs over its legs") {
    for (const double d : {0.475, 1.0}) {
        PrepareOptions po;
        po.up = Axis::PosY;
        po.forward = Axis::PosZ;
        const PreparedMesh prepared = prepare_mesh(box_animal(true, d), po);
        const RepairedMesh& rm = prepared.repaired;
        const Points U = prepared.frame.to_unit(rm.V);
        const Discretization disc = discretize(U, rm.F);
        const Eigen::AlignedBox3d bounds(U.colwise().minCoeff().transpose(), U.colwise().maxCoeff().transpose());
        const Skeleton templ = template_skeleton("quadruped");
        ShapeProportions sp;
        const Skeleton fitted = fit_template_to_shape(templ, disc.field, bounds, {}, &sp);
        REQUIRE(sp.legs_found);
        Embedding e;
        const Points joints = embed_and_refine(U, rm.F, disc, fitted, bounds, EmbeddingOptions{}, RefinementOptions{},
                                               &e, nullptr, nullptr, &sp);
        // Over the legs to within a tenth of the height (the template's own offsets are
        // smaller); the front feet in the front legs, not rooted mid-body.
        INFO("half spacing " << d);
        const double h = bounds.sizes().y();
        CHECK(std::abs(joints(templ.find("hips"), 2) - sp.hind_z) < 0.1 * h);
        for (const char* foot : {"leftFrontFoot", "rightFrontFoot"})
            CHECK(std::abs(joints(templ.find(foot), 2) - sp.front_z) < 0.1 * h);
    }
}

TEST_CASE("shape proportions: short legs under a low body are measured") {
    // Legs a quarter of the height (a dachshund's, a lizard's): above them the body fills
    // most of the knee and hock levels, but the gap runs up from the lowest of them.
    for (const double d : {0.475, 0.8}) {
        const BoxAnimal a = unit_box_animal(false, d, 0.15);
        const DistanceField field = build_distance_field(a.U, a.mesh.F);
        ShapeProportions sp;
        (void)fit_template_to_shape(template_skeleton("quadruped"), field, a.bounds, {}, &sp);
        INFO("half spacing " << d << ": " << sp.note);
        REQUIRE(sp.legs_found);
        const double h = a.bounds.sizes().y();
        CHECK(std::abs(sp.hind_z - a.frame.to_unit(Vec3(0, 0, -d)).z()) < 0.02 * h);
        CHECK(std::abs(sp.front_z - a.frame.to_unit(Vec3(0, 0, d)).z()) < 0.02 * h);
        CHECK(sp.applied);
    }
    // Legs that leave the ground for less than a quarter of those levels are not taken: a
    // body on short stubs (a sled's runners) keeps the template.
    const BoxAnimal stubs = unit_box_animal(false, 0.475, 0.1);
    ShapeProportions none;
    (void)fit_template_to_shape(template_skeleton("quadruped"), build_distance_field(stubs.U, stubs.mesh.F),
                                stubs.bounds, {}, &none);
    CHECK_FALSE(none.legs_found);
    CHECK_FALSE(none.applied);
}
