#pragma once
// The similarity transform between the user's frame and the unit box that the
// discretization works in, kept so that every output is in the input's units.
#include "autorig/core/types.h"

namespace autorig {

/// Three spaces:
///  - input:     the file's own units and axes;
///  - canonical: input units, rotated so up is +Y, forward +Z, character's left +X
///               (glTF's convention; rig outputs are written here);
///  - unit:      canonical, translated and scaled so the bounding box is centred at
///               (0.5, 0.5, 0.5) and its largest side is 1.
struct Frame {
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity(); ///< input -> canonical, det +1
    Vec3 center{0, 0, 0};                                   ///< canonical bounding-box centre
    double scale = 1.0;                                     ///< 1 / largest canonical bounding-box side
    Axis up = Axis::PosY;
    Axis forward = Axis::PosZ;

    Vec3 to_canonical(const Vec3& input) const { return rotation * input; }
    Vec3 canonical_to_input(const Vec3& c) const { return rotation.transpose() * c; }
    Vec3 canonical_to_unit(const Vec3& c) const { return (c - center) * scale + Vec3::Constant(0.5); }
    Vec3 unit_to_canonical(const Vec3& u) const { return (u - Vec3::Constant(0.5)) / scale + center; }
    Vec3 to_unit(const Vec3& input) const { return canonical_to_unit(to_canonical(input)); }
    Vec3 to_input(const Vec3& unit) const { return canonical_to_input(unit_to_canonical(unit)); }

    Points to_canonical(const Points& input) const;
    Points to_unit(const Points& input) const;
};

/// Rotation taking `up` to +Y and `forward` to +Z. Throws InputError when the two
/// axes are parallel.
Eigen::Matrix3d orientation_rotation(Axis up, Axis forward);

} // namespace autorig
