#include "autorig/errors.h"
#include "autorig/skinning_decomposition.h"
#include "synthetic_rig.h"

#include <catch2/catch.hpp>

using namespace autorig;

namespace {

// Rows of W sum to one, are non-negative and have at most K entries.
void check_weights(const Weights& W, int K) {
    for (int i = 0; i < W.outerSize(); ++i) {
        double s = 0;
        int n = 0;
        for (Weights::InnerIterator it(W, i); it; ++it) {
            REQUIRE(it.value() >= 0.0);
            s += it.value();
            ++n;
        }
        REQUIRE(n <= K);
        REQUIRE(s == Approx(1.0).margin(1e-9));
    }
}

} // namespace

TEST_CASE("synthetic linear blend skinning rig is recovered", "[from_animation]") {
    const auto a = synthetic::tube(40, 30, 6, 40);
    SkinningDecompositionOptions o;
    o.bones = 6;
    const SkinningDecomposition d = decompose_animation(a.rest, a.F, a.frames, o);
    INFO("E_RMS " << d.metrics.e_rms << " iterations " << d.metrics.iterations);
    CHECK(d.metrics.bones == 6);
    CHECK(d.metrics.e_rms < 0.05);
    check_weights(d.weights, o.max_influences);
}
