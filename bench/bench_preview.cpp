// Preview speed: a 512x512 front view (shaded mesh + skeleton, PNG encoded) of a
// character subdivided to 100k triangles. Prints JSON with medians of several runs.
#include "autorig/io/gltf_export.h"
#include "autorig/io/mesh_io.h"
#include "autorig/tools/preview.h"

#include "../tests/character_rig.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>

using namespace autorig;

namespace {

// 1-to-4 midpoint subdivision; new vertices take the mean of the edge's weights.
Rig subdivide(const Rig& in) {
    Rig out = in;
    std::map<std::pair<int, int>, int> mid;
    std::vector<Vec3> V;
    for (Eigen::Index v = 0; v < in.mesh.V.rows(); ++v) V.push_back(in.mesh.V.row(v).transpose());
    std::vector<Eigen::Triplet<double>> W;
    for (Eigen::Index v = 0; v < in.weights.rows(); ++v)
        for (Weights::InnerIterator it(in.weights, v); it; ++it) W.emplace_back(int(v), int(it.col()), it.value());
    auto edge = [&](int a, int b) {
        const auto key = std::minmax(a, b);
        auto it = mid.find(key);
        if (it != mid.end()) return it->second;
        const int id = int(V.size());
        V.push_back((V[std::size_t(a)] + V[std::size_t(b)]) / 2);
        for (int e : {a, b})
            for (Weights::InnerIterator w(in.weights, e); w; ++w) W.emplace_back(id, int(w.col()), w.value() / 2);
        mid.emplace(key, id);
        return id;
    };
    std::vector<Eigen::Vector3i> F;
    for (Eigen::Index f = 0; f < in.mesh.F.rows(); ++f) {
        const int a = in.mesh.F(f, 0), b = in.mesh.F(f, 1), c = in.mesh.F(f, 2);
        const int ab = edge(a, b), bc = edge(b, c), ca = edge(c, a);
        F.emplace_back(a, ab, ca);
        F.emplace_back(ab, b, bc);
        F.emplace_back(ca, bc, c);
        F.emplace_back(ab, bc, ca);
    }
    out.mesh.V.resize(Eigen::Index(V.size()), 3);
    for (std::size_t v = 0; v < V.size(); ++v) out.mesh.V.row(Eigen::Index(v)) = V[v].transpose();
    out.mesh.F.resize(Eigen::Index(F.size()), 3);
    for (std::size_t f = 0; f < F.size(); ++f) out.mesh.F.row(Eigen::Index(f)) = F[f].transpose();
    out.mesh.N.resize(0, 3);
    out.mesh.UV.resize(0, 2);
    out.mesh.face_material.resize(0);
    out.weights.resize(out.mesh.V.rows(), in.weights.cols());
    out.weights.setFromTriplets(W.begin(), W.end());
    return out;
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

} // namespace

int main(int argc, char** argv) {
    const int runs = argc > 1 ? std::atoi(argv[1]) : 7;
    Rig rig = autorig_test::character_rig(AUTORIG_SHARED_DATA_DIR, "cesiumman", true);
    rig = subdivide(subdivide(rig)); // 4672 -> 74752 triangles
    // Then split triangles at their centroid until exactly 100k.
    const Eigen::Index target = 100000;
    std::vector<Eigen::Vector3i> F;
    std::vector<Vec3> extra;
    std::vector<Eigen::Triplet<double>> W;
    for (Eigen::Index v = 0; v < rig.weights.rows(); ++v)
        for (Weights::InnerIterator it(rig.weights, v); it; ++it) W.emplace_back(int(v), int(it.col()), it.value());
    Eigen::Index nf = rig.mesh.F.rows();
    for (Eigen::Index f = 0; f < rig.mesh.F.rows(); ++f) {
        const int a = rig.mesh.F(f, 0), b = rig.mesh.F(f, 1), c = rig.mesh.F(f, 2);
        if (nf + 2 > target) {
            F.emplace_back(a, b, c);
            continue;
        }
        const int m = int(rig.mesh.V.rows() + Eigen::Index(extra.size()));
        extra.push_back((rig.mesh.V.row(a) + rig.mesh.V.row(b) + rig.mesh.V.row(c)).transpose() / 3);
        for (int e : {a, b, c})
            for (Weights::InnerIterator w(rig.weights, e); w; ++w) W.emplace_back(m, int(w.col()), w.value() / 3);
        F.emplace_back(a, b, m);
        F.emplace_back(b, c, m);
        F.emplace_back(c, a, m);
        nf += 2;
    }
    const Eigen::Index nv0 = rig.mesh.V.rows();
    rig.mesh.V.conservativeResize(nv0 + Eigen::Index(extra.size()), 3);
    for (std::size_t i = 0; i < extra.size(); ++i) rig.mesh.V.row(nv0 + Eigen::Index(i)) = extra[i].transpose();
    rig.mesh.F.resize(Eigen::Index(F.size()), 3);
    for (std::size_t f = 0; f < F.size(); ++f) rig.mesh.F.row(Eigen::Index(f)) = F[f].transpose();
    const Eigen::Index ncols = rig.weights.cols();
    rig.weights = Weights(rig.mesh.V.rows(), ncols);
    rig.weights.setFromTriplets(W.begin(), W.end());

    struct Case {
        const char* name;
        PreviewOptions o;
    };
    std::vector<Case> cases(3);
    cases[0].name = "front_rest";
    cases[1].name = "front_test_pose_weights_all";
    cases[1].o.pose = PreviewPose::Test;
    cases[1].o.weights = "all";
    cases[2].name = "front_side_top_rest";
    cases[2].o.views = {PreviewView::Front, PreviewView::Side, PreviewView::Top};
    std::printf("{\"triangles\": %lld, \"vertices\": %lld, \"size\": 512, \"runs\": %d, \"cases\": {",
                static_cast<long long>(rig.mesh.F.rows()), static_cast<long long>(rig.mesh.V.rows()), runs);
    for (std::size_t k = 0; k < cases.size(); ++k) {
        std::vector<double> render_s, total_s;
        for (int r = 0; r < runs; ++r) {
            const auto t0 = std::chrono::steady_clock::now();
            const Image img = render_preview(rig, cases[k].o);
            const auto t1 = std::chrono::steady_clock::now();
            const std::string png = encode_png(img);
            const auto t2 = std::chrono::steady_clock::now();
            render_s.push_back(std::chrono::duration<double>(t1 - t0).count());
            total_s.push_back(std::chrono::duration<double>(t2 - t0).count());
        }
        std::printf("%s\"%s\": {\"render_s\": %.4f, \"render_plus_png_s\": %.4f}", k ? ", " : "", cases[k].name,
                    median(render_s), median(total_s));
    }
    std::printf("}, \"target_front_s\": 0.3}\n");
    return 0;
}
