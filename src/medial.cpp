#include "autorig/medial.h"

#include "autorig/bvh.h"
#include "autorig/errors.h"
#include "autorig/parallel.h"

#include <algorithm>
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
    const int n = 1 << field.max_depth();
    const std::uint64_t stride = std::uint64_t(n) + 1;
    const Vec3 root_min = cells[0].box.min();
    const double root_side = cells[0].box.sizes().x();
    auto key_of = [&](const Vec3& p) {
        const Vec3 t = (p - root_min) * (n / root_side);
        const auto i = std::uint64_t(std::llround(t.x())), j = std::uint64_t(std::llround(t.y())),
                   k = std::uint64_t(std::llround(t.z()));
        return (i * stride + j) * stride + k;
    };
    auto corner_pos = [&](const DistanceField::Cell& cell, int k) {
        const Vec3& lo = cell.box.min();
        const Vec3& hi = cell.box.max();
        return Vec3((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(), (k & 4) ? hi.z() : lo.z());
    };

    // Corners shared by neighbouring cells get one closest-point query.
    std::vector<std::uint64_t> keys;
    keys.reserve(leaves.size() * 8);
    for (int c : leaves)
        for (int k = 0; k < 8; ++k) keys.push_back(key_of(corner_pos(cells[c], k)));
    std::vector<std::uint64_t> unique_keys = keys;
    std::sort(unique_keys.begin(), unique_keys.end());
    unique_keys.erase(std::unique(unique_keys.begin(), unique_keys.end()), unique_keys.end());
    std::vector<int> corner_id(keys.size());
    std::vector<Vec3> corner_point(unique_keys.size());
    std::vector<double> corner_value(unique_keys.size());
    for (std::size_t t = 0; t < keys.size(); ++t) {
        const int id = static_cast<int>(std::lower_bound(unique_keys.begin(), unique_keys.end(), keys[t]) -
                                        unique_keys.begin());
        corner_id[t] = id;
        const auto& cell = cells[leaves[t / 8]];
        corner_point[id] = corner_pos(cell, static_cast<int>(t % 8));
        corner_value[id] = cell.corner[t % 8];
    }
    report_progress(progress, "medial", 0.1);
    check_cancel(progress);

    // Gradient of the exact signed distance: away from the closest point outside, towards it inside.
    std::vector<Vec3> gradient(unique_keys.size());
    parallel_for(unique_keys.size(), options.threads, [&](std::size_t id) {
        const Vec3& p = corner_point[id];
        const double bound = std::abs(corner_value[id]);
        TriangleBVH::Closest cl = bvh.closest_point(p, bound * bound * (1.0 + 1e-9) + 1e-30);
        if (cl.face < 0) cl = bvh.closest_point(p);
        const Vec3 d = p - cl.point;
        const double len = d.norm();
        gradient[id] = len > 1e-12 ? Vec3(d / len * (corner_value[id] < 0 ? -1.0 : 1.0)) : Vec3::Zero();
    });
    report_progress(progress, "medial", 0.6);
    check_cancel(progress);

    const double cos_limit = std::cos(options.min_angle_degrees * M_PI / 180.0);
    std::vector<Vec3> sample(leaves.size());
    std::vector<double> radius(leaves.size(), 0.0);
    parallel_for(leaves.size(), options.threads, [&](std::size_t t) {
        const int* ids = &corner_id[t * 8];
        bool medial = false;
        for (int a = 0; a < 8 && !medial; ++a)
            for (int b = a + 1; b < 8; ++b)
                if (gradient[ids[a]].dot(gradient[ids[b]]) < cos_limit && !gradient[ids[a]].isZero() &&
                    !gradient[ids[b]].isZero()) {
                    medial = true;
                    break;
                }
        if (!medial) return;
        // The deepest inside corner (corner values are exact signed distances).
        double best = 0.0;
        Vec3 best_point = Vec3::Zero();
        for (int k = 0; k < 8; ++k) {
            const double v = corner_value[ids[k]];
            if (v < 0.0 && -v > best) {
                best = -v;
                best_point = corner_point[ids[k]];
            }
        }
        // The centre is nearer the medial surface; it is surely inside when it lies in the
        // surface-free ball of an inside corner.
        const auto& cell = cells[leaves[t]];
        const Vec3 centre = cell.box.center();
        const double half_diagonal = 0.5 * cell.box.diagonal().norm();
        bool centre_inside = false;
        for (int k = 0; k < 8; ++k)
            if (-corner_value[ids[k]] > half_diagonal * (1.0 + 1e-9)) centre_inside = true;
        if (centre_inside) {
            const double bound = best + half_diagonal;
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
