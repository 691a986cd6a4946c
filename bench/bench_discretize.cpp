// Discretization time and peak memory against triangle count.
//
//   bench_discretize [-j N] [TRIANGLES...]     (default 1000 10000 100000 400000)
//
// Each size runs in its own child process, so the peak resident memory is that
// size's alone. Meshes are shared characters made larger by subdivision: 1-to-4
// midpoint splits while they fit, then 1-to-3 centroid splits of the first faces
// up to the exact count (both keep a closed mesh closed).
#include "autorig/field/discretize.h"
#include "autorig/io/mesh_io.h"
#include "autorig/prep/normalize.h"
#include "autorig/prep/repair.h"
#include "subdivide.h"

#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <map>
#include <string>
#include <vector>

using namespace autorig;

namespace {

int run_one(long target, int threads) {
    const std::string base = target < 4672 ? "fox" : "cesiumman";
    const Mesh mesh = load_mesh(std::string(AUTORIG_SHARED_DATA_DIR) + "/characters/" + base + ".obj");
    const RepairedMesh r = repair(mesh);
    Points V = r.V;
    Triangles F = r.F;
    bench::subdivide_to(V, F, target);
    const Frame frame = normalize(V);
    const Points U = frame.to_unit(V);

    StageTimes times;
    DiscretizeOptions o;
    o.threads = threads;
    auto cpu_now = [] {
        timespec ts{};
        clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
        return ts.tv_sec + 1e-9 * ts.tv_nsec;
    };
    const double c0 = cpu_now();
    const auto t0 = std::chrono::steady_clock::now();
    const Discretization d = discretize(U, F, o, nullptr, &times);
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double cpu = cpu_now() - c0;
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    std::printf("%-10s %9ld %8.3f %8.3f", base.c_str(), static_cast<long>(F.rows()), total, cpu);
    for (const char* phase : {"bvh", "winding_number", "distance_field", "medial", "sphere_packing", "graph"}) {
        double s = 0;
        for (const auto& e : times.entries)
            if (e.first == phase) s = e.second;
        std::printf(" %8.3f", s);
    }
    std::printf(" %8.1f %8zu %8zu %6zu %6zu\n", ru.ru_maxrss / 1024.0, d.report.cells, d.report.evaluations,
                d.report.spheres, d.report.components);
    return 0;
}

} // namespace

int main(int argc, char** argv) {
    int threads = 0;
    std::vector<long> sizes;
    bool child = false;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "-j" && i + 1 < argc)
            threads = std::atoi(argv[++i]);
        else if (a == "--child")
            child = true;
        else
            sizes.push_back(std::atol(argv[i]));
    }
    if (sizes.empty()) sizes = {1000, 10000, 100000, 400000};
    if (child) return run_one(sizes.front(), threads);
    std::printf("# discretization (distance field + medial + packing + graph), threads=%d (0 = all cores)\n", threads);
    std::printf("# wall seconds per phase; cpu_s = CPU seconds of all threads for the whole stage\n");
    std::printf("%-10s %9s %8s %8s %8s %8s %8s %8s %8s %8s %8s %8s %8s %6s %6s\n", "mesh", "triangles", "total_s",
                "cpu_s", "bvh", "winding", "field", "medial", "packing", "graph", "peak_MB", "cells", "evals",
                "spheres", "comps");
    std::fflush(stdout);
    for (long n : sizes) {
        const std::string cmd =
            std::string("\"") + argv[0] + "\" --child -j " + std::to_string(threads) + " " + std::to_string(n);
        if (std::system(cmd.c_str()) != 0) return 1;
    }
    return 0;
}
