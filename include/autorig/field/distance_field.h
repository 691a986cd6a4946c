#pragma once
// Stage 1a: an adaptive signed distance field on an octree over the unit box (the root
// cube is the unit box with a margin of about 2% of its side, unevenly placed).
#include "autorig/core/progress.h"
#include "autorig/core/types.h"
#include <array>
#include <memory>

namespace autorig {

struct DistanceFieldOptions {
    /// A cell splits while trilinear interpolation of its corner distances misses the
    /// true distance (checked at its centre, face and edge midpoints) by more than this.
    /// As in Pinocchio, a cell entirely outside the mesh (centre farther from the surface
    /// than the half-diagonal) is not refined: the field is accurate inside and near the
    /// surface, and only correctly signed (positive) farther out.
    double tolerance = 0.003;
    int max_depth = 7; ///< finest cells are 2^-max_depth of the root; 1..10
    int min_depth = 3; ///< cells always split down to this depth, so thin parts are not missed
    int threads = 0;   ///< 0 = all cores; the result does not depend on it
};

/// Octree of corner distances. Distances are signed: negative inside the mesh.
/// Inside/outside comes from the generalized winding number (robust for open,
/// multi-piece and self-intersecting meshes).
class DistanceField {
public:
    struct Cell {
        Eigen::AlignedBox3d box;
        int depth = 0;
        int first_child = -1;         ///< index of the first of 8 children, -1 for a leaf
        std::array<double, 8> corner; ///< signed distance at the 8 corners, corner k = (k&1, k>>1&1, k>>2&1)
        std::array<int, 8> point;     ///< lattice point of each corner (index into closest_points())
    };

    /// Signed distance at p (trilinear in the leaf holding p; outside the root box,
    /// the distance to the box plus the value at the nearest box point).
    double distance(const Vec3& p) const;
    /// Gradient of distance() at p (analytic derivative of the trilinear interpolant).
    Vec3 gradient(const Vec3& p) const;
    bool inside(const Vec3& p) const { return distance(p) < 0.0; }

    const std::vector<Cell>& cells() const { return cells_; }
    /// Indices of the leaves at the finest level (depth == max_depth).
    std::vector<int> finest_leaves() const;
    int max_depth() const { return max_depth_; }
    /// Closest surface point of each lattice point where the distance was evaluated
    /// (every cell corner, see Cell::point): the medial stage's gradients need no new
    /// queries.
    const std::vector<Vec3>& closest_points() const { return closest_; }

    // Built by build_distance_field.
    std::vector<Cell> cells_;
    int max_depth_ = 0;
    std::size_t evaluations_ = 0; ///< distinct points where the true distance was computed
    std::vector<Vec3> closest_;   ///< per lattice point: the closest surface point

private:
    int leaf_at(const Vec3& p) const;
};

/// V  #V by 3 positions in the unit box, F  #F by 3. Precondition: #F > 0.
/// Throws InputError for options out of range.
DistanceField build_distance_field(const Points& V, const Triangles& F, const DistanceFieldOptions& options = {},
                                   const Progress* progress = nullptr);

/// Steps p into the mesh along the field's gradient, p -= (d + margin) g/|g|, while
/// distance(p) >= depth, at most max_steps times (stops where the gradient vanishes). On thin
/// or hollow shells p may still be outside afterwards: check distance() of the result.
Vec3 step_inside(const DistanceField& field, Vec3 p, double depth, double margin, int max_steps);

/// Inside flags of the lattice points origin + (i, j, k) * step, 0 <= i < dims.x() and so on,
/// as inside() gives them, read leaf by leaf: a leaf whose corners share a sign is all inside
/// or all outside, so most points need no interpolation and none a descent of the tree.
/// Returns dims.x()*dims.y()*dims.z() flags, x slowest, z fastest. Points outside the root
/// box are outside. Precondition: step > 0 componentwise, dims >= 0.
std::vector<char> inside_lattice(const DistanceField& field, const Vec3& origin, const Vec3& step,
                                 const Eigen::Vector3i& dims);

class TriangleBVH;
class WindingNumber;
/// The same from acceleration structures built once over the same mesh (the rest of
/// the discretization reuses them). Precondition: !bvh.empty() and !winding.empty().
DistanceField build_distance_field(const TriangleBVH& bvh, const WindingNumber& winding,
                                   const DistanceFieldOptions& options = {}, const Progress* progress = nullptr);

} // namespace autorig
