#pragma once
// Generalized winding number (Jacobson et al. 2013) with the hierarchical
// far-field approximation of Barill et al. 2018 ("fast winding numbers"):
// inside/outside that stays meaningful for open, multi-piece and
// self-intersecting meshes, in O(log #F) per query instead of a scan.
#include "autorig/core/types.h"
#include <vector>

namespace autorig {

class WindingNumber {
public:
    WindingNumber() = default;
    /// V  #V by 3 positions, F  #F by 3 indices (counter-clockwise seen from outside).
    /// Keeps copies. Degenerate faces contribute nothing.
    /// beta: a tree node is replaced by its dipole when the query is farther than
    /// beta times the node's radius from the node's centre (larger = more exact, slower).
    WindingNumber(const Points& V, const Triangles& F, double beta = 2.0);

    /// Winding number at p: about 1 inside a closed outward-oriented mesh, 0 outside,
    /// fractional near holes; the sum over overlapping pieces where they overlap.
    double operator()(const Vec3& p) const;
    /// Exact value by summing every triangle's solid angle (O(#F); for tests).
    double exact(const Vec3& p) const;
    bool empty() const { return nodes_.empty(); }

private:
    struct Node {
        Vec3 center{0, 0, 0};      ///< area-weighted centroid of the node's triangles
        Vec3 area_normal{0, 0, 0}; ///< sum of the triangles' area vectors (dipole moment)
        double area = 0.0;         ///< total triangle area
        double radius = 0.0;       ///< bound on the distance from center to the node's vertices
        int left = -1, right = -1; ///< children; -1 for a leaf
        int begin = 0, end = 0;    ///< leaf: range in order_
    };
    int build(int begin, int end, std::vector<Vec3>& centroids);
    double solid_angle(int face, const Vec3& p) const;

    Points V_;
    Triangles F_;
    double beta_ = 2.0;
    std::vector<int> order_;
    std::vector<Node> nodes_;
};

} // namespace autorig
