#include "autorig/field/medial.h"

#include "autorig/core/bvh.h"
#include "autorig/core/errors.h"
#include "autorig/core/parallel.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

namespace autorig {

MedialSamples medial_samples(const DistanceField& field, const TriangleBVH& bvh, const MedialOptions& options,
                             const Progress* progress) {
    if (bvh.empty()) throw InputError("medial samples: the mesh has no triangles");
    const auto& cells = field.cells();
    // Only finest cells with an inside corner can hold an inside sample.
    std::vector<int> leaves;
    for (int c : field.finest_leaves()) {
        const auto& corner = cells[c].corner;
        if (*std::min_element(corner.begin(), corner.end()) < 0.0) leaves.push_back(c);
    }
    auto corner_pos = [&](const DistanceField::Cell& cell, int k) {
        const Vec3& lo = cell.box.min();
        const Vec3& hi = cell.box.max();
        return Vec3((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(), (k & 4) ? hi.z() : lo.z());
    };
    // The field kept every corner's closest surface point, so the gradients of the exact
    // signed distance (away from the closest point outside, towards it inside) cost no query.
    const std::vector<Vec3>& closest = field.closest_points();
    if (closest.empty()) throw InputError("medial samples: the distance field has no closest points");
    report_progress(progress, "medial", 0.1);
    check_cancel(progress);

    const double cos_limit = std::cos(options.min_angle_degrees * M_PI / 180.0);
    std::vector<Vec3> sample(leaves.size());
    std::vector<double> radius(leaves.size(), 0.0);
    parallel_for(leaves.size(), options.threads, [&](std::size_t t) {
        const auto& cell = cells[leaves[t]];
        std::array<Vec3, 8> gradient;
        for (int k = 0; k < 8; ++k) {
            const Vec3 d = corner_pos(cell, k) - closest[static_cast<std::size_t>(cell.point[k])];
            const double len = d.norm();
            gradient[k] = len > 1e-12 ? Vec3(d / len * (cell.corner[k] < 0 ? -1.0 : 1.0)) : Vec3::Zero();
        }
        bool medial = false;
        for (int a = 0; a < 8 && !medial; ++a)
            for (int b = a + 1; b < 8; ++b)
                if (gradient[a].dot(gradient[b]) < cos_limit && !gradient[a].isZero() && !gradient[b].isZero()) {
                    medial = true;
                    break;
                }
        if (!medial) return;
        // The deepest inside corner (corner values are exact signed distances).
        double best = 0.0;
        Vec3 best_point = Vec3::Zero();
        for (int k = 0; k < 8; ++k) {
            const double v = cell.corner[k];
            if (v < 0.0 && -v > best) {
                best = -v;
                best_point = corner_pos(cell, k);
            }
        }
        // The centre is nearer the medial surface; it is surely inside when it lies in the
        // surface-free ball of an inside corner.
        const Vec3 centre = cell.box.center();
        const double half_diagonal = 0.5 * cell.box.diagonal().norm();
        bool centre_inside = false;
        for (int k = 0; k < 8; ++k)
            if (-cell.corner[k] > half_diagonal * (1.0 + 1e-9)) centre_inside = true;
        if (centre_inside) {
            // The corners' closest points are surface points: the nearest bounds the search.
            double bound = std::numeric_limits<double>::infinity();
            for (int k = 0; k < 8; ++k)
                bound = std::min(bound, (closest[static_cast<std::size_t>(cell.point[k])] - centre).norm());
            TriangleBVH::Closest cl = bvh.closest_point(centre, bound * bound * (1.0 + 1e-9) + 1e-30);
            if (cl.face < 0) cl = bvh.closest_point(centre);
            const double r = std::sqrt(cl.distance_sq);
            if (r > best) {
                best = r;
                best_point = centre;
            }
        }
        if (best > 0.0) {
            sample[t] = best_point;
            radius[t] = best;
        }
    });

    MedialSamples out;
    std::size_t count = 0;
    for (double r : radius) count += r > 0.0 ? 1 : 0;
    out.points.resize(static_cast<Eigen::Index>(count), 3);
    out.radii.resize(static_cast<Eigen::Index>(count));
    Eigen::Index row = 0;
    for (std::size_t t = 0; t < leaves.size(); ++t) {
        if (!(radius[t] > 0.0)) continue;
        out.points.row(row) = sample[t].transpose();
        out.radii[row] = radius[t];
        ++row;
    }
    report_progress(progress, "medial", 1.0);
    return out;
}

} // namespace autorig
