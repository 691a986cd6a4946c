// Writes a shared character subdivided to exact triangle counts as OBJ files, for the
// whole-rig benchmark (bench/bench_rig.sh).
//
//   make_subdivided OUTDIR TRIANGLES...   -> OUTDIR/cesiumman_<TRIANGLES>.obj
#include "autorig/io/mesh_io.h"
#include "autorig/prep/repair.h"
#include "subdivide.h"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

using namespace autorig;

int main(int argc, char** argv) {
    if (argc < 3) {
        std::fprintf(stderr, "usage: make_subdivided OUTDIR TRIANGLES...\n");
        return 1;
    }
    const RepairedMesh r = repair(load_mesh(std::string(AUTORIG_SHARED_DATA_DIR) + "/characters/cesiumman.obj"));
    for (int k = 2; k < argc; ++k) {
        const long target = std::atol(argv[k]);
        Points V = r.V;
        Triangles F = r.F;
        if (target < F.rows() || (target - F.rows()) % 2 != 0) {
            std::fprintf(stderr, "make_subdivided: %ld triangles: need >= %ld with the same parity\n", target,
                         static_cast<long>(F.rows()));
            return 1;
        }
        bench::subdivide_to(V, F, target);
        const std::string path = std::string(argv[1]) + "/cesiumman_" + argv[k] + ".obj";
        std::ofstream out(path);
        out.precision(9);
        for (Eigen::Index i = 0; i < V.rows(); ++i) out << "v " << V(i, 0) << ' ' << V(i, 1) << ' ' << V(i, 2) << '\n';
        for (Eigen::Index i = 0; i < F.rows(); ++i)
            out << "f " << F(i, 0) + 1 << ' ' << F(i, 1) + 1 << ' ' << F(i, 2) + 1 << '\n';
        std::printf("%s %ld vertices %ld triangles\n", path.c_str(), static_cast<long>(V.rows()),
                    static_cast<long>(F.rows()));
    }
    return 0;
}
