// prepare_mesh (prepare_mesh.h): the one preparation every command runs. A character on a
// floor, authored Z-up, comes back without the floor and in a frame that maps its up to +Y,
// exactly as `rig` prepares it.
#include "autorig/core/errors.h"
#include "autorig/pipeline/pipeline.h"
#include "autorig/pipeline/prepare_mesh.h"
#include "autorig/prep/repair.h"

#include <catch2/catch.hpp>

#include <algorithm>

using namespace autorig;

namespace {

// A closed box from lo to hi, outward-wound.
Mesh box(const Vec3& lo, const Vec3& hi) {
    Mesh m;
    m.V.resize(8, 3);
    for (int k = 0; k < 8; ++k) m.V.row(k) << (k & 1 ? hi : lo).x(), (k & 2 ? hi : lo).y(), (k & 4 ? hi : lo).z();
    m.F.resize(12, 3);
    m.F << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5;
    return m;
}

// Two meshes as one, b's vertices after a's.
Mesh joined(const Mesh& a, const Mesh& b) {
    Mesh m;
    m.V.resize(a.V.rows() + b.V.rows(), 3);
    m.V << a.V, b.V;
    m.F.resize(a.F.rows() + b.F.rows(), 3);
    m.F << a.F, (b.F.array() + int(a.V.rows())).matrix();
    return m;
}

} // namespace

TEST_CASE("prepare_mesh sets a floor aside and frames a Z-up character as rig does") {
    const Mesh body = box(Vec3(-0.2, 0, -0.1), Vec3(0.2, 1.6, 0.1));
    Mesh authored = joined(body, box(Vec3(-0.5, -0.021, -0.4), Vec3(0.5, -0.001, 0.4))); // a slab it stands on
    authored.V = authored.V * orientation_rotation(Axis::PosZ, Axis::NegY); // row-wise: Y-up -> Z-up, facing -Y
    authored.source = "floored.obj";

    PrepareOptions po;
    po.up = Axis::PosZ;
    po.forward = Axis::NegY;
    const PreparedMesh p = prepare_mesh(authored, po);

    // The slab's faces and vertices are set aside, the body's kept.
    CHECK(p.orientation.ground_pieces == 1);
    CHECK(p.repaired.F.rows() == body.F.rows());
    REQUIRE(p.repaired.grounded.size() == std::size_t(authored.V.rows()));
    for (Eigen::Index i = 0; i < authored.V.rows(); ++i)
        CHECK(bool(p.repaired.grounded[std::size_t(i)]) == (i >= body.V.rows()));
    CHECK(std::any_of(p.warnings.begin(), p.warnings.end(),
                      [](const std::string& w) { return w.find("floored.obj") != std::string::npos; }));
    // The given axes, not detected ones, and a rotation taking them to +Y and +Z.
    CHECK_FALSE(p.orientation.detected);
    CHECK(p.frame.up == Axis::PosZ);
    CHECK((p.frame.rotation * Vec3(0, 0, 1) - Vec3(0, 1, 0)).norm() < 1e-12);
    CHECK((p.frame.rotation * Vec3(0, -1, 0) - Vec3(0, 0, 1)).norm() < 1e-12);
    // The frame is the body's box, the floor below it.
    const Points U = p.frame.to_unit(p.repaired.V);
    const Vec3 lo = U.colwise().minCoeff().transpose(), hi = U.colwise().maxCoeff().transpose();
    CHECK((0.5 * (lo + hi) - Vec3::Constant(0.5)).norm() < 1e-9);
    CHECK((hi - lo).maxCoeff() == Approx(1.0));
    CHECK(p.frame.to_unit(Vec3(authored.V.row(body.V.rows()).transpose())).y() < lo.y());

    // rig_mesh prepares it the same way: same frame, same ground.
    RigOptions ro;
    ro.skeleton = "auto";
    ro.prepare = po;
    RigStats st;
    const Rig rig = rig_mesh(authored, ro, nullptr, &st);
    CHECK(rig.frame.rotation == p.frame.rotation);
    CHECK(rig.frame.center == p.frame.center);
    CHECK(rig.frame.scale == p.frame.scale);
    CHECK(rig.ground == p.repaired.grounded);
    CHECK(st.orientation.ground_pieces == p.orientation.ground_pieces);
    CHECK(st.components == p.repaired.report.components);
}

TEST_CASE("prepare_mesh refuses a mesh with no usable face, naming it") {
    Mesh m;
    m.V.resize(3, 3);
    m.V << 0, 0, 0, 1, 0, 0, 2, 0, 0; // collinear: the one face is degenerate
    m.F.resize(1, 3);
    m.F << 0, 1, 2;
    m.source = "flat.obj";
    try {
        (void)prepare_mesh(m, {});
        FAIL("no InputError");
    } catch (const InputError& e) {
        CHECK(std::string(e.what()).find("flat.obj") != std::string::npos);
    }
}
