#include "autorig/field/sphere_packing.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace autorig {

namespace {

/// Uniform grid over the sample's bounding box; each kept sphere is listed in every
/// grid cell its bounding cube touches, so a containment test looks at one grid cell.
class SphereGrid {
public:
    SphereGrid(const Eigen::AlignedBox3d& box, int resolution) : lo_(box.min()), res_(resolution) {
        const double side = std::max(box.sizes().maxCoeff(), 1e-12);
        cell_ = side / resolution;
        lists_.resize(std::size_t(res_) * res_ * res_);
    }
    void insert(int id, const Vec3& c, double r) {
        const auto a = index3(c - Vec3::Constant(r)), b = index3(c + Vec3::Constant(r));
        for (int z = a[2]; z <= b[2]; ++z)
            for (int y = a[1]; y <= b[1]; ++y)
                for (int x = a[0]; x <= b[0]; ++x) lists_[(std::size_t(z) * res_ + y) * res_ + x].push_back(id);
    }
    const std::vector<int>& at(const Vec3& p) const {
        const auto i = index3(p);
        return lists_[(std::size_t(i[2]) * res_ + i[1]) * res_ + i[0]];
    }

private:
    std::array<int, 3> index3(const Vec3& p) const {
        std::array<int, 3> i{};
        for (int k = 0; k < 3; ++k)
            i[k] = std::clamp(static_cast<int>(std::floor((p[k] - lo_[k]) / cell_)), 0, res_ - 1);
        return i;
    }
    Vec3 lo_;
    int res_;
    double cell_ = 1.0;
    std::vector<std::vector<int>> lists_;
};

} // namespace

MedialSamples pack_spheres(const MedialSamples& samples, const SpherePackingOptions& options) {
    const int n = static_cast<int>(samples.points.rows());
    std::vector<int> order;
    order.reserve(n);
    for (int i = 0; i < n; ++i)
        if (samples.radii[i] > 0.0) order.push_back(i);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return samples.radii[a] > samples.radii[b]; });
    // Thin meshes: keep the largest sample so that there is something to embed into.
    std::size_t usable = 0;
    while (usable < order.size() && samples.radii[order[usable]] >= options.min_radius) ++usable;
    order.resize(std::max<std::size_t>(usable, std::min<std::size_t>(1, order.size())));

    MedialSamples out;
    if (order.empty()) {
        out.points.resize(0, 3);
        out.radii.resize(0);
        return out;
    }
    Eigen::AlignedBox3d box;
    for (int i : order) box.extend(Vec3(samples.points.row(i).transpose()));
    SphereGrid grid(box, 48);
    std::vector<int> kept;
    for (int i : order) {
        const Vec3 p = samples.points.row(i).transpose();
        bool covered = false;
        for (int k : grid.at(p)) {
            const double r = samples.radii[k];
            if ((Vec3(samples.points.row(k).transpose()) - p).squaredNorm() < r * r) {
                covered = true;
                break;
            }
        }
        if (covered) continue;
        kept.push_back(i);
        if (static_cast<int>(kept.size()) >= options.max_spheres) break;
        grid.insert(i, p, samples.radii[i]);
    }
    out.points.resize(static_cast<Eigen::Index>(kept.size()), 3);
    out.radii.resize(static_cast<Eigen::Index>(kept.size()));
    for (std::size_t t = 0; t < kept.size(); ++t) {
        out.points.row(static_cast<Eigen::Index>(t)) = samples.points.row(kept[t]);
        out.radii[static_cast<Eigen::Index>(t)] = samples.radii[kept[t]];
    }
    return out;
}

} // namespace autorig
