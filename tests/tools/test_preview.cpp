// Preview renderer: silhouette against the projected geometry, joints inside the
// silhouette, heat-map colouring exactly on the weighted vertices, test pose, PNG
// round trip, determinism and the CLI command.
#include "character_rig.h"
#include "test_util.h"

#include "autorig/core/errors.h"
#include "autorig/embed/templates.h"
#include "autorig/io/gltf_export.h"
#include "autorig/tools/preview.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wsign-compare"
#endif
#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#include <stb/stb_image.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

using namespace autorig;
using autorig_test::character_rig;

namespace {

Rig rig_of(const std::string& name) {
    return character_rig(autorig::test::shared_data_dir(), name, /*template_names=*/true);
}

bool grey(const Image& img, std::size_t pixel) {
    const std::uint8_t* p = &img.rgba[pixel * 4];
    return p[0] == p[1] && p[1] == p[2];
}

// Signed doubled area of the 2D triangle (a, b, p).
double edge(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& p) {
    return (b.x() - a.x()) * (p.y() - a.y()) - (b.y() - a.y()) * (p.x() - a.x());
}

} // namespace

TEST_CASE("front silhouette fills the projected bounding box and nothing outside it", "[preview]") {
    if (!autorig::test::require_shared("characters")) return;
    for (const std::string name : {"riggedfigure", "cesiumman", "fox", "brainstem"}) {
        INFO(name);
        const Rig rig = rig_of(name);
        PreviewOptions po;
        po.size = 256;
        po.views = {PreviewView::Front, PreviewView::Side, PreviewView::Top};
        const Image img = render_preview(rig, po);
        REQUIRE(img.width == 3 * 256);
        REQUIRE(img.height == 256);
        REQUIRE(img.viewports.size() == 3);
        const Points P = preview_positions(rig, PreviewPose::Rest);
        for (const PreviewViewport& vp : img.viewports) {
            INFO(to_string(vp.view));
            double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
            for (Eigen::Index v = 0; v < P.rows(); ++v) {
                const Vec3 q = vp.project(P.row(v).transpose());
                x0 = std::min(x0, q.x()), x1 = std::max(x1, q.x());
                y0 = std::min(y0, q.y()), y1 = std::max(y1, q.y());
            }
            // The bounding box lies inside the tile.
            CHECK(x0 >= vp.x0);
            CHECK(x1 <= vp.x0 + vp.size);
            CHECK(y0 >= 0);
            CHECK(y1 <= vp.size);
            int mx0 = 1 << 30, mx1 = -1, my0 = 1 << 30, my1 = -1;
            std::size_t outside = 0;
            for (int y = 0; y < img.height; ++y)
                for (int x = vp.x0; x < vp.x0 + vp.size; ++x) {
                    if (!img.mask[std::size_t(y) * std::size_t(img.width) + std::size_t(x)]) continue;
                    mx0 = std::min(mx0, x), mx1 = std::max(mx1, x), my0 = std::min(my0, y), my1 = std::max(my1, y);
                    const double cx = x + 0.5, cy = y + 0.5;
                    if (cx < x0 - 1e-6 || cx > x1 + 1e-6 || cy < y0 - 1e-6 || cy > y1 + 1e-6) ++outside;
                }
            CHECK(outside == 0);
            REQUIRE(mx1 >= 0);
            // Covers it: the silhouette reaches every side of the box (thin tips can
            // miss a pixel centre, so within 2 pixels).
            CHECK(mx0 + 0.5 - x0 <= 2.0);
            CHECK(x1 - (mx1 + 0.5) <= 2.0);
            CHECK(my0 + 0.5 - y0 <= 2.0);
            CHECK(y1 - (my1 + 0.5) <= 2.0);
        }
    }
}

TEST_CASE("the mask matches an independent point-in-triangle test", "[preview]") {
    if (!autorig::test::require_shared("characters")) return;
    const Rig rig = rig_of("cesiumman");
    PreviewOptions po;
    po.size = 200;
    po.skeleton = false;
    const Image img = render_preview(rig, po);
    const PreviewViewport& vp = img.viewports[0];
    const Points P = preview_positions(rig, PreviewPose::Rest);
    std::vector<Eigen::Vector2d> q(std::size_t(P.rows()));
    for (Eigen::Index v = 0; v < P.rows(); ++v) q[std::size_t(v)] = vp.project(P.row(v).transpose()).head<2>();
    std::mt19937 rng(7);
    std::uniform_int_distribution<int> px(0, img.width - 1), py(0, img.height - 1);
    int checked = 0, covered = 0;
    for (int s = 0; s < 3000; ++s) {
        const int x = px(rng), y = py(rng);
        const Eigen::Vector2d c(x + 0.5, y + 0.5);
        bool inside = false, near_edge = false;
        for (Eigen::Index f = 0; f < rig.mesh.F.rows() && !inside; ++f) {
            const auto &a = q[std::size_t(rig.mesh.F(f, 0))], &b = q[std::size_t(rig.mesh.F(f, 1))],
                       &d = q[std::size_t(rig.mesh.F(f, 2))];
            const double e0 = edge(a, b, c), e1 = edge(b, d, c), e2 = edge(d, a, c);
            const double ar = std::fabs(edge(a, b, d));
            if (ar <= 0) continue;
            // A centre within 1e-4 pixel of an edge can go either way.
            auto close = [&](double e, const Eigen::Vector2d& u, const Eigen::Vector2d& w) {
                return std::fabs(e) / std::max(1e-12, (w - u).norm()) < 1e-4;
            };
            if ((e0 >= 0 && e1 >= 0 && e2 >= 0) || (e0 <= 0 && e1 <= 0 && e2 <= 0)) inside = true;
            if (close(e0, a, b) || close(e1, b, d) || close(e2, d, a)) near_edge = true;
        }
        if (near_edge && !inside) continue;
        ++checked;
        covered += inside;
        CHECK(bool(img.mask[std::size_t(y) * std::size_t(img.width) + std::size_t(x)]) == inside);
    }
    CHECK(checked > 2900);
    CHECK(covered > 50); // the sample hit the character
}

TEST_CASE("every joint of a rigged character is drawn inside its silhouette", "[preview]") {
    if (!autorig::test::require_shared("characters")) return;
    for (const std::string name : {"cesiumman", "riggedfigure", "brainstem"}) {
        const std::string glb = autorig::test::out("preview_" + name + ".glb");
        save_gltf(glb, rig_of(name));
        const Rig rig = load_rigged_gltf(glb); // through the file, as `autorig preview` reads it
        for (const PreviewPose pose : {PreviewPose::Rest, PreviewPose::Test}) {
            PreviewOptions po;
            po.size = 256;
            po.views = {PreviewView::Front, PreviewView::Side};
            po.pose = pose;
            const Image img = render_preview(rig, po);
            for (const PreviewViewport& vp : img.viewports) {
                REQUIRE(vp.joints.size() == rig.skeleton.joints.size());
                for (std::size_t j = 0; j < vp.joints.size(); ++j) {
                    INFO(name << " " << (pose == PreviewPose::Test ? "test" : "rest") << " pose, " << to_string(vp.view)
                              << " view, joint " << rig.skeleton.joints[j].name);
                    // Inside: the joint's pixel or one of its 8 neighbours is covered
                    // (a joint on a one-pixel-thin finger still counts).
                    const int x = int(std::floor(vp.joints[j].x())), y = int(std::floor(vp.joints[j].y()));
                    bool in = false;
                    for (int dy = -1; dy <= 1; ++dy)
                        for (int dx = -1; dx <= 1; ++dx) {
                            const int xx = x + dx, yy = y + dy;
                            if (xx >= vp.x0 && xx < vp.x0 + vp.size && yy >= 0 && yy < img.height)
                                in = in || img.mask[std::size_t(yy) * std::size_t(img.width) + std::size_t(xx)];
                        }
                    CHECK(in);
                }
            }
        }
    }
}

TEST_CASE("weights=JOINT colours exactly the vertices weighted to that joint", "[preview]") {
    if (!autorig::test::require_shared("characters")) return;
    const Rig rig = rig_of("cesiumman");
    for (const std::string joint : {"leftLowerArm", "hips", "rightUpperLeg"}) {
        INFO(joint);
        const int j = rig.skeleton.find(joint);
        REQUIRE(j >= 0);
        PreviewOptions po;
        po.size = 320;
        po.skeleton = false;
        po.weights = joint;
        po.views = {PreviewView::Front, PreviewView::Side};
        // Per vertex: grey exactly when the weight is zero.
        const Eigen::MatrixXf C = preview_vertex_colors(rig, po);
        std::size_t weighted = 0;
        for (Eigen::Index v = 0; v < C.rows(); ++v) {
            const bool is_grey = C(v, 0) == C(v, 1) && C(v, 1) == C(v, 2);
            const bool w = rig.weights.coeff(v, j) > 0;
            weighted += w;
            if (is_grey == w) FAIL_CHECK("vertex " << v << " weight " << rig.weights.coeff(v, j));
        }
        REQUIRE(weighted > 0);
        // Per pixel: a triangle none of whose vertices is weighted is grey; one whose
        // three vertices are all weighted is coloured.
        const Image img = render_preview(rig, po);
        std::size_t tinted = 0, grey_px = 0, bad = 0;
        for (std::size_t i = 0; i < img.mask.size(); ++i) {
            if (!img.mask[i]) continue;
            const int f = img.face[i];
            REQUIRE(f >= 0);
            int nw = 0;
            for (int k = 0; k < 3; ++k) nw += rig.weights.coeff(rig.mesh.F(f, k), j) > 0;
            if (nw == 0 && !grey(img, i)) ++bad;
            if (nw == 3 && grey(img, i)) ++bad;
            tinted += !grey(img, i);
            grey_px += grey(img, i);
        }
        CHECK(bad == 0);
        CHECK(tinted > 0);
        CHECK(grey_px > 0);
    }
    PreviewOptions po;
    po.weights = "noSuchJoint";
    CHECK_THROWS_AS(render_preview(rig, po), InputError);
}

TEST_CASE("the test pose moves limbs, keeps the root and mirrors left and right", "[preview]") {
    if (!autorig::test::require_shared("characters")) return;
    const Rig rig = rig_of("cesiumman");
    const Points rest = preview_positions(rig, PreviewPose::Rest);
    const Points bent = preview_positions(rig, PreviewPose::Test);
    const Points Jr = preview_joint_positions(rig, PreviewPose::Rest);
    const Points Jt = preview_joint_positions(rig, PreviewPose::Test);
    const double height = rest.col(1).maxCoeff() - rest.col(1).minCoeff();
    const int hips = rig.skeleton.find("hips");
    const int lh = rig.skeleton.find("leftHand"), rh = rig.skeleton.find("rightHand");
    const int lf = rig.skeleton.find("leftFoot"), rf = rig.skeleton.find("rightFoot");
    REQUIRE(hips >= 0);
    REQUIRE(lh >= 0);
    REQUIRE(rh >= 0);
    CHECK((Jt.row(hips) - Jr.row(hips)).norm() < 1e-9 * height);
    CHECK((Jt.row(lh) - Jr.row(lh)).norm() > 0.05 * height);
    CHECK((Jt.row(lf) - Jr.row(lf)).norm() > 0.02 * height);
    // Hands go down.
    CHECK(Jt(lh, 1) < Jr(lh, 1));
    CHECK(Jt(rh, 1) < Jr(rh, 1));
    // Knees bend by the fixed 60 degrees, the same on both sides.
    auto knee_angle = [&](const Points& J, const std::string& side) {
        const int u = rig.skeleton.find(side + "UpperLeg"), l = rig.skeleton.find(side + "LowerLeg"),
                  f = rig.skeleton.find(side + "Foot");
        const Vec3 a = (J.row(l) - J.row(u)).transpose(), b = (J.row(f) - J.row(l)).transpose();
        return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180 / 3.14159265358979;
    };
    for (const std::string side : {"left", "right"}) {
        INFO(side);
        CHECK(std::fabs(knee_angle(Jt, side) - knee_angle(Jr, side) - 60) < 8);
    }
    // The feet offsets mirror each other through x = 0 (legs hang off the unposed hips).
    const Vec3 fl = (Jt.row(lf) - Jr.row(lf)).transpose(), fr = (Jt.row(rf) - Jr.row(rf)).transpose();
    CHECK(fl.norm() > 0.02 * height);
    CHECK((fl - Vec3(-fr.x(), fr.y(), fr.z())).norm() < 0.1 * fl.norm());
    // Hand vertices move with the hand.
    std::size_t hand_moved = 0, hand_only = 0;
    for (Eigen::Index v = 0; v < rest.rows(); ++v) {
        if (rig.weights.coeff(v, lh) > 0.999) {
            ++hand_only;
            hand_moved += (bent.row(v) - rest.row(v)).norm() > 0.05 * height;
        }
    }
    CHECK(hand_only > 0);
    CHECK(hand_moved == hand_only);
}

TEST_CASE("PNG round trip, determinism across threads", "[preview]") {
    if (!autorig::test::require_shared("characters")) return;
    const Rig rig = rig_of("fox");
    PreviewOptions po;
    po.size = 96;
    po.views = {PreviewView::Front, PreviewView::Side, PreviewView::Top};
    po.weights = "all";
    po.pose = PreviewPose::Test;
    po.threads = 1;
    const Image a = render_preview(rig, po);
    po.threads = 3;
    const Image b = render_preview(rig, po);
    CHECK(a.rgba == b.rgba);
    CHECK(a.face == b.face);
    const std::string path = autorig::test::out("preview_fox.png");
    save_png(path, a);
    int w = 0, h = 0, n = 0;
    unsigned char* px = stbi_load(path.c_str(), &w, &h, &n, 4);
    REQUIRE(px != nullptr);
    CHECK(w == a.width);
    CHECK(h == a.height);
    CHECK(std::equal(a.rgba.begin(), a.rgba.end(), px));
    stbi_image_free(px);
    CHECK_THROWS_AS(save_png(autorig::test::out("no_such_dir/x.png"), a), OutputError);
}

TEST_CASE("autorig preview writes the PNG and rejects bad options", "[preview][cli]") {
    if (!autorig::test::require_shared("characters")) return;
    using namespace autorig::test;
    const std::string glb = out("preview_cli_cesiumman.glb");
    save_gltf(glb, rig_of("cesiumman"));
    const std::string png = out("preview_cli_cesiumman.png");
    std::filesystem::remove(png);
    auto r = run_cli("preview " + quote(glb) + " -o " + quote(png) +
                     " --views front,side,top --size 128 --weights all --pose test --json");
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    const auto j = nlohmann::json::parse(r.out);
    CHECK(j["width"].get<int>() == 3 * 128);
    int w = 0, h = 0, n = 0;
    unsigned char* px = stbi_load(png.c_str(), &w, &h, &n, 4);
    REQUIRE(px != nullptr);
    CHECK(w == 384);
    CHECK(h == 128);
    stbi_image_free(px);
    CHECK(run_cli("preview " + quote(glb) + " -o " + quote(png) + " --weights nope").exit_code == 2);
    CHECK(run_cli("preview " + quote(glb) + " -o " + quote(png) + " --views back").exit_code == 2);
    CHECK(run_cli("preview " + quote(shared_data("characters/cesiumman.obj")) + " -o " + quote(png)).exit_code == 2);
}
