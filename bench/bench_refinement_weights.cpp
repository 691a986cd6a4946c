// Do other refinement weights place joints better? A grid over the four refinement
// weights (each scaled from its default), scored on the shared characters by mean joint
// error / height against the artist's joints, then leave-one-out: for each character,
// the grid point best on the other three, scored on it (docs/learning.md).
//
//   bench_refinement_weights
#include "autorig/core/skeleton.h"
#include "autorig/embed/templates.h"
#include "autorig/pipeline/pipeline.h"
#include "autorig/prep/normalize.h"
#include "autorig/prep/repair.h"
#include "autorig/tools/eval.h"
#include "autorig/tools/learn.h"

#include <cstdio>
#include <string>
#include <vector>

using namespace autorig;

int main() {
    const std::vector<std::string> names = {"cesiumman", "brainstem", "riggedfigure", "fox"};
    std::vector<Reference> refs;
    std::vector<RepairedMesh> meshes;
    std::vector<Frame> frames;
    for (const auto& n : names) {
        refs.push_back(load_reference(std::string(AUTORIG_SHARED_DATA_DIR) + "/characters/" + n));
        meshes.push_back(repair(refs.back().mesh));
        frames.push_back(normalize(meshes.back().V)); // the references are +Y up, facing +Z
    }
    struct Scale {
        double surface, length, angle, symmetry;
    };
    std::vector<Scale> grid;
    for (double s : {0.1, 0.2, 0.3, 0.5, 1.0, 3.0})
        for (double a : {0.3, 1.0, 3.0})
            for (double l : {0.3, 1.0, 3.0}) grid.push_back({s, l, a, 1.0});
    for (double y : {0.3, 3.0}) grid.push_back({1.0, 1.0, 1.0, y});
    const RefinementOptions d;
    std::vector<std::vector<double>> err(grid.size(), std::vector<double>(names.size()));
    std::printf("%-8s %-8s %-8s %-8s", "surface", "length", "angle", "symmetry");
    for (const auto& n : names) std::printf(" %12s", n.c_str());
    std::printf(" %8s\n", "mean");
    int defaults = -1;
    for (std::size_t g = 0; g < grid.size(); ++g) {
        const Scale& c = grid[g];
        if (c.surface == 1 && c.length == 1 && c.angle == 1 && c.symmetry == 1) defaults = static_cast<int>(g);
        PenaltyWeights w;
        w.has_refinement = true;
        w.surface = d.surface_weight * c.surface;
        w.length = d.length_weight * c.length;
        w.angle = d.angle_weight * c.angle;
        w.symmetry = d.symmetry_weight * c.symmetry;
        double mean = 0;
        std::printf("x%-7.1f x%-7.1f x%-7.1f x%-7.1f", c.surface, c.length, c.angle, c.symmetry);
        for (std::size_t k = 0; k < refs.size(); ++k) {
            const EmbedResult er = embed_repaired(meshes[k], frames[k], template_skeleton(refs[k].template_name), {}, 0,
                                                  nullptr, nullptr, names[k], &w);
            const double h = reference_height(refs[k]);
            double sum = 0;
            int count = 0;
            for (const auto& [tj, aj] : refs[k].joint_map) {
                if (aj.empty()) continue;
                const Vec3 ours = er.skeleton.joints[er.skeleton.find(tj)].position;
                sum += (ours - refs[k].skeleton.joints[refs[k].artist_joint(tj)].position).norm() / h;
                ++count;
            }
            err[g][k] = sum / count;
            mean += err[g][k] / refs.size();
            std::printf(" %12.4f", err[g][k]);
        }
        std::printf(" %8.4f\n", mean);
    }
    std::printf("\nleave-one-out: grid point best on the other three, scored on the held-out character\n");
    std::printf("%-14s %10s %10s   %s\n", "held out", "defaults", "chosen",
                "chosen scales (surface length angle symmetry)");
    for (std::size_t k = 0; k < names.size(); ++k) {
        std::size_t best = 0;
        double best_mean = 1e9;
        for (std::size_t g = 0; g < grid.size(); ++g) {
            double m = 0;
            for (std::size_t o = 0; o < names.size(); ++o)
                if (o != k) m += err[g][o];
            if (m < best_mean) {
                best_mean = m;
                best = g;
            }
        }
        std::printf("%-14s %10.4f %10.4f   x%.1f x%.1f x%.1f x%.1f\n", names[k].c_str(), err[defaults][k], err[best][k],
                    grid[best].surface, grid[best].length, grid[best].angle, grid[best].symmetry);
    }
    return 0;
}
