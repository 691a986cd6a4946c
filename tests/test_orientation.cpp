#include "test_util.h"

#include "autorig/mesh_io.h"
#include "autorig/normalize.h"
#include "autorig/orientation.h"
#include "autorig/repair.h"

#include <catch2/catch.hpp>

using namespace autorig;
using autorig::test::data;

namespace {
// The character as if authored with `up` and `forward` (the shared files are +Y up, facing +Z).
Points posed_as(const Points& V, Axis up, Axis forward) {
    const Eigen::Matrix3d R = orientation_rotation(up, forward); // input -> canonical
    return V * R;                                                // canonical -> input, row-wise
}
} // namespace

TEST_CASE("auto orientation finds up and forward of the shared characters in any axis convention") {
    const std::pair<Axis, Axis> frames[] = {{Axis::PosY, Axis::PosZ}, {Axis::PosZ, Axis::NegY}, {Axis::PosY, Axis::NegZ},
                                            {Axis::PosY, Axis::PosX}, {Axis::PosZ, Axis::PosX}, {Axis::PosZ, Axis::PosY},
                                            {Axis::NegY, Axis::PosZ}};
    for (const char* name : {"cesiumman", "brainstem", "riggedfigure", "fox"}) {
        const RepairedMesh r = repair(load_mesh(data(std::string("characters/") + name + ".obj")));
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
    const RepairedMesh r = repair(load_mesh(data("pinocchio/meshes/human_male.obj")));
    OrientationOptions o;
    o.fixed_up = true;
    o.up = Axis::PosY;
    const auto a = detect_orientation(r.V, r.F, o);
    CHECK(a.up == Axis::PosY);
    CHECK(a.forward == Axis::PosZ);
    const auto b = detect_orientation(r.V, r.F, o);
    CHECK(a.confidence == b.confidence);
}
