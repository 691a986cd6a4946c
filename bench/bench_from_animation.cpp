// Benchmark of autorig::decompose_animation on synthetic linear-blend animations
// (bench_from_animation.sh runs one case per process so peak memory is per case).
//   bench_from_animation tube            6-bone tube, 4.5k vertices, 60 frames
//   bench_from_animation cesium [raw]    CesiumMan by its artist weights, 60 frames (raw = no welding)
//   bench_from_animation cesium41k       the same, subdivided twice
//   bench_from_animation grid V F        20-bone tube with ~V vertices and F frames
// Prints one JSON line per case.
#include "../tests/character_rig.h"
#include "../tests/synthetic_rig.h"
#include "autorig/skin/skinning_decomposition.h"

#include <nlohmann/json.hpp>
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <string>

using namespace autorig;

namespace {

double cpu_seconds() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return u.ru_utime.tv_sec + 1e-6 * u.ru_utime.tv_usec + u.ru_stime.tv_sec + 1e-6 * u.ru_stime.tv_usec;
}

double peak_mb() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return u.ru_maxrss / 1024.0;
}

/// Midpoint subdivision keeping the raw vertex indexing (seams stay split); new vertex
/// weights average their edge's end points, then keep the 4 largest.
void subdivide(Points& V, Triangles& F, Weights& W) {
    std::map<std::pair<int, int>, int> mid;
    std::vector<Vec3> pts;
    std::vector<std::vector<std::pair<int, double>>> rows;
    for (int i = 0; i < V.rows(); ++i) {
        pts.push_back(V.row(i).transpose());
        std::vector<std::pair<int, double>> r;
        for (Weights::InnerIterator it(W, i); it; ++it) r.emplace_back(int(it.col()), it.value());
        rows.push_back(r);
    }
    auto midpoint = [&](int a, int b) {
        const auto key = std::minmax(a, b);
        auto it = mid.find(key);
        if (it != mid.end()) return it->second;
        const int id = int(pts.size());
        pts.push_back(0.5 * (pts[a] + pts[b]));
        std::map<int, double> acc;
        for (auto [j, w] : rows[a]) acc[j] += 0.5 * w;
        for (auto [j, w] : rows[b]) acc[j] += 0.5 * w;
        std::vector<std::pair<int, double>> r(acc.begin(), acc.end());
        std::sort(r.begin(), r.end(), [](auto x, auto y) { return x.second > y.second; });
        if (r.size() > 4) r.resize(4);
        double s = 0;
        for (auto& e : r) s += e.second;
        for (auto& e : r) e.second /= s;
        rows.push_back(r);
        mid[key] = id;
        return id;
    };
    Triangles F2(F.rows() * 4, 3);
    for (int f = 0; f < F.rows(); ++f) {
        const int a = F(f, 0), b = F(f, 1), c = F(f, 2);
        const int ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
        F2.row(4 * f) << a, ab, ca;
        F2.row(4 * f + 1) << ab, b, bc;
        F2.row(4 * f + 2) << ca, bc, c;
        F2.row(4 * f + 3) << ab, bc, ca;
    }
    V.resize(int(pts.size()), 3);
    for (int i = 0; i < V.rows(); ++i) V.row(i) = pts[i].transpose();
    std::vector<Eigen::Triplet<double>> trip;
    for (int i = 0; i < int(rows.size()); ++i)
        for (auto [j, w] : rows[i]) trip.emplace_back(i, j, w);
    W.resize(V.rows(), W.cols());
    W.setFromTriplets(trip.begin(), trip.end());
    F = F2;
}

synthetic::Animation cesium(int subdivisions) {
    const Rig rig = autorig_test::character_rig(AUTORIG_SHARED_DATA_DIR, "cesiumman");
    synthetic::Animation a;
    a.rest = rig.mesh.V;
    a.F = rig.mesh.F;
    a.weights = rig.weights;
    for (int k = 0; k < subdivisions; ++k) subdivide(a.rest, a.F, a.weights);
    std::vector<Vec3> joints;
    std::vector<int> parents;
    for (const auto& j : rig.skeleton.joints) {
        joints.push_back(j.position);
        parents.push_back(j.parent);
    }
    a.bones = int(joints.size());
    synthetic::animate(a.rest, a.weights, joints, parents, 60, 0.5, 11, a.frames);
    return a;
}

} // namespace

int main(int argc, char** argv) {
    const std::string what = argc > 1 ? argv[1] : "tube";
    synthetic::Animation a;
    SkinningDecompositionOptions o;
    std::string name = what;
    if (what == "tube") {
        a = synthetic::tube(60, 75, 6, 60);
        o.bones = 6;
    } else if (what == "cesium") {
        a = cesium(0);
        o.bones = a.bones;
        if (argc > 2 && std::string(argv[2]) == "raw") {
            o.weld = false;
            name = "cesium-raw";
        }
    } else if (what == "cesium41k") {
        a = cesium(2);
        o.bones = a.bones;
    } else if (what == "grid") {
        const int nv = argc > 2 ? std::stoi(argv[2]) : 5000;
        const int nf = argc > 3 ? std::stoi(argv[3]) : 60;
        const int segments = 50;
        a = synthetic::tube(std::max(2, nv / segments), segments, 20, nf, 5, 0.15, 0.5);
        o.bones = 20;
        name = "grid-" + std::to_string(nv) + "x" + std::to_string(nf);
    } else {
        std::fprintf(stderr, "unknown case %s\n", what.c_str());
        return 1;
    }
    if (const char* it = std::getenv("ITERS")) o.iterations = std::stoi(it);
    Progress progress;
    if (std::getenv("VERBOSE"))
        progress.on_log = [](LogLevel, const std::string& m) { std::fprintf(stderr, "%s\n", m.c_str()); };
    const double cpu0 = cpu_seconds();
    const SkinningDecomposition d = decompose_animation(a.rest, a.F, a.frames, o, &progress);
    const double cpu = cpu_seconds() - cpu0;
    const auto& m = d.metrics;
    nlohmann::json j{{"case", name},
                     {"vertices", a.rest.rows()},
                     {"frames", a.frames.size()},
                     {"bones_true", a.bones},
                     {"bones", m.bones},
                     {"welded_vertices", m.welded_vertices},
                     {"e_rms", m.e_rms},
                     {"distortion_percent", m.distortion_percent},
                     {"rmse", m.rmse},
                     {"iterations", m.iterations},
                     {"init_seconds", m.init_seconds},
                     {"seconds", m.seconds},
                     {"cpu_seconds", cpu},
                     {"seconds_per_iteration", m.iterations ? (m.seconds - m.init_seconds) / m.iterations : 0.0},
                     {"peak_mb", peak_mb()}};
    std::printf("%s\n", j.dump().c_str());
    return 0;
}
