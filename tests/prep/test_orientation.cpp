#include "test_util.h"

#include "autorig/io/mesh_io.h"
#include "autorig/prep/normalize.h"
#include "autorig/prep/orientation.h"
#include "autorig/prep/repair.h"

#include <catch2/catch.hpp>

using namespace autorig;
using autorig::test::require_shared;
using autorig::test::shared_data;

namespace {
// The character as if authored with `up` and `forward` (the shared files are +Y up, facing +Z).
Points posed_as(const Points& V, Axis up, Axis forward) {
    const Eigen::Matrix3d R = orientation_rotation(up, forward); // input -> canonical
    return V * R;                                                // canonical -> input, row-wise
}
} // namespace

TEST_CASE("auto orientation finds up and forward of the shared characters in any axis convention") {
    if (!require_shared("characters")) return;
    const std::pair<Axis, Axis> frames[] = {
        {Axis::PosY, Axis::PosZ}, {Axis::PosZ, Axis::NegY}, {Axis::PosY, Axis::NegZ}, {Axis::PosY, Axis::PosX},
        {Axis::PosZ, Axis::PosX}, {Axis::PosZ, Axis::PosY}, {Axis::NegY, Axis::PosZ}};
    for (const char* name : {"cesiumman", "brainstem", "riggedfigure", "fox"}) {
        const RepairedMesh r = repair(load_mesh(shared_data(std::string("characters/") + name + ".obj")));
        for (const auto& [up, forward] : frames) {
            INFO(name << " authored with up " << to_string(up) << ", facing " << to_string(forward));
            const OrientationResult o = detect_orientation(posed_as(r.V, up, forward), r.F);
            CHECK(o.up == up);
            CHECK(o.forward == forward);
            CHECK(o.confidence >= OrientationResult::kConfident);
        }
    }
}

TEST_CASE("auto orientation honours a fixed up axis and is deterministic") {
    if (!require_shared("pinocchio")) return;
    const RepairedMesh r = repair(load_mesh(shared_data("pinocchio/meshes/human_male.obj")));
    OrientationOptions o;
    o.fixed_up = true;
    o.up = Axis::PosY;
    const auto a = detect_orientation(r.V, r.F, o);
    CHECK(a.up == Axis::PosY);
    CHECK(a.forward == Axis::PosZ);
    const auto b = detect_orientation(r.V, r.F, o);
    CHECK(a.confidence == b.confidence);
}

namespace {
// V, F with a box of half-size h centred at c appended as a separate piece (outward faces).
void add_box(Points& V, Triangles& F, const Vec3& c, const Vec3& h) {
    const Eigen::Index n = V.rows();
    V.conservativeResize(n + 8, 3);
    for (int k = 0; k < 8; ++k)
        V.row(n + k) =
            (c + Vec3((k & 1) ? h.x() : -h.x(), (k & 2) ? h.y() : -h.y(), (k & 4) ? h.z() : -h.z())).transpose();
    const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    const Eigen::Index m = F.rows();
    F.conservativeResize(m + 12, 3);
    for (int q = 0; q < 6; ++q) {
        const auto& a = quads[q];
        F.row(m + 2 * q) << int(n) + a[0], int(n) + a[1], int(n) + a[2];
        F.row(m + 2 * q + 1) << int(n) + a[0], int(n) + a[2], int(n) + a[3];
    }
}
} // namespace

TEST_CASE("a crate standing apart from the character does not decide its orientation") {
    if (!require_shared("characters")) return;
    // A 0.24 m crate 6 cm beside CesiumMan's right hand, at knee height: 18% of the surface,
    // one-sided, so the mirror plane across x no longer fitted and front-back (z) did better:
    // the character was taken to stand on its side (up -x, forward -y) at confidence 0.51.
    // Pieces that stand apart are left out; the character then reads as its file alone.
    const RepairedMesh r = repair(load_mesh(shared_data("characters/cesiumman.obj")));
    Points V = r.V;
    Triangles F = r.F;
    const double side = V.col(0).minCoeff();
    add_box(V, F, Vec3(side - 0.06 - 0.12, 0.3, 0.0), Vec3(0.12, 0.12, 0.12));
    const OrientationResult alone = detect_orientation(r.V, r.F);
    const std::pair<Axis, Axis> frames[] = {
        {Axis::PosY, Axis::PosZ}, {Axis::PosZ, Axis::NegY}, {Axis::PosY, Axis::PosX}};
    for (const auto& [up, forward] : frames) {
        INFO("authored with up " << to_string(up) << ", facing " << to_string(forward));
        const Points P = posed_as(V, up, forward);
        const OrientationResult o = detect_orientation(P, F);
        CHECK(o.up == up);
        CHECK(o.forward == forward);
        CHECK(o.confidence == Approx(alone.confidence).epsilon(1e-6));
        REQUIRE(!o.notes.empty());
        CHECK(o.notes.front().find("1 piece(s) standing apart") != std::string::npos);
        // Read with every piece, the capped mirror distances (next test) find it too.
        OrientationOptions all;
        all.apart = 0.0;
        const OrientationResult w = detect_orientation(P, F, all);
        CHECK(w.up == up);
        CHECK(w.forward == forward);
    }
    // Touching the body, the crate is part of it (a prop held against the side).
    Points T = r.V;
    Triangles G = r.F;
    add_box(T, G, Vec3(side - 0.005 - 0.12, 0.85, 0.0), Vec3(0.12, 0.12, 0.12));
    const OrientationResult t = detect_orientation(T, G);
    CHECK(t.notes.front().find("standing apart") == std::string::npos);
}

TEST_CASE("a sword held forward or a shield at the side does not tip the character over") {
    if (!require_shared("characters")) return;
    // Held props are part of the body's piece cluster and one-sided. A 0.9 m sword held
    // forward from CesiumMan's right hand (10% of the surface) pulled the centroid's mirror
    // plane 4 cm aside and made the body look long and low; a 0.5 m shield against its
    // side (25%) made front-to-back the better mirror. Both fell back unsure (confidence
    // 0.10 and 0.00). Mirror distances now count up to a cap, the plane is sought near the
    // centroid, and the proportions come from the samples that mirror.
    const RepairedMesh r = repair(load_mesh(shared_data("characters/cesiumman.obj")));
    const double side = r.V.col(0).minCoeff();
    Eigen::Index hand = 0;
    r.V.col(0).minCoeff(&hand); // the right hand's outermost vertex
    const Vec3 h = r.V.row(hand).transpose();
    struct Prop {
        const char* name;
        Vec3 centre, half;
    };
    const Prop props[] = {{"sword", Vec3(h.x() + 0.02, h.y() - 0.02, h.z() + 0.45), Vec3(0.015, 0.03, 0.45)},
                          {"shield", Vec3(side - 0.03, 0.8, 0.05), Vec3(0.02, 0.25, 0.25)}};
    const std::pair<Axis, Axis> frames[] = {
        {Axis::PosY, Axis::PosZ}, {Axis::PosZ, Axis::NegY}, {Axis::PosY, Axis::PosX}};
    for (const Prop& prop : props) {
        Points V = r.V;
        Triangles F = r.F;
        add_box(V, F, prop.centre, prop.half);
        for (const auto& [up, forward] : frames) {
            INFO(prop.name << ", authored with up " << to_string(up) << ", facing " << to_string(forward));
            const OrientationResult o = detect_orientation(posed_as(V, up, forward), F);
            CHECK(o.up == up);
            CHECK(o.forward == forward);
            CHECK(o.confidence >= OrientationResult::kConfident);
        }
    }
}
