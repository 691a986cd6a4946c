#pragma once
// Axis-aligned bounding-box tree over triangles: closest points, ray and segment
// queries in O(log #F) instead of a scan of every triangle.
#include "autorig/core/types.h"
#include <vector>

namespace autorig {

class TriangleBVH {
public:
    struct Closest {
        double distance_sq = 0.0; ///< squared distance to the closest point
        int face = -1;            ///< triangle holding it
        Vec3 point{0, 0, 0};      ///< the closest point
    };

    TriangleBVH() = default;
    /// V  #V by 3 positions, F  #F by 3 indices. Keeps copies; degenerate faces are allowed.
    TriangleBVH(const Points& V, const Triangles& F);

    bool empty() const { return nodes_.empty(); }
    /// Closest point of the surface to p. Precondition: !empty().
    Closest closest_point(const Vec3& p) const;
    /// Closest point, looking only closer than sqrt(max_distance_sq); face -1 if none.
    Closest closest_point(const Vec3& p, double max_distance_sq) const;
    /// True when the open segment (a + t (b - a), t in (t_min, t_max)) crosses a triangle.
    /// Triangles listed in `ignore` (e.g. those around a start vertex) are skipped.
    bool segment_hits(const Vec3& a, const Vec3& b, double t_min = 1e-9, double t_max = 1.0 - 1e-9,
                      const std::vector<int>& ignore = {}) const;
    /// Parameter t >= t_min of the first hit of the ray o + t d, or -1 if none. face_out gets its triangle.
    double ray_first_hit(const Vec3& o, const Vec3& d, double t_min = 0.0, int* face_out = nullptr) const;
    /// Number of triangles the ray o + t d (t > 0) crosses (for parity votes).
    int ray_count_hits(const Vec3& o, const Vec3& d) const;

    const Points& vertices() const { return V_; }
    const Triangles& faces() const { return F_; }

private:
    struct Node {
        Eigen::AlignedBox3d box;
        int left = -1, right = -1; ///< children; both -1 for a leaf
        int begin = 0, end = 0;    ///< leaf: range in order_
    };
    int build(int begin, int end, int depth);
    void closest_search(const Vec3& p, Closest& best) const;

    Points V_;
    Triangles F_;
    std::vector<int> order_; ///< triangle indices, leaves reference ranges
    /// Corners of triangle order_[i] at 9 i .. 9 i + 8: queries read leaves contiguously
    /// instead of gathering rows of the column-major V_ through F_.
    std::vector<double> packed_;
    std::vector<double> box_lo_, box_hi_; ///< bounding box of triangle order_[i] at 3 i .. 3 i + 2
    std::vector<Eigen::AlignedBox3d> tri_box_;
    std::vector<Node> nodes_;
};

} // namespace autorig
