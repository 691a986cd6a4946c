#include "autorig/core/frame.h"

#include "autorig/core/errors.h"

namespace autorig {

Eigen::Matrix3d orientation_rotation(Axis up, Axis forward) {
    const Vec3 u = axis_vector(up), f = axis_vector(forward);
    if (std::abs(u.dot(f)) > 0.5)
        throw InputError("up (" + to_string(up) + ") and forward (" + to_string(forward) + ") must be different axes");
    const Vec3 left = u.cross(f); // +Y up, +Z forward => left is +X
    Eigen::Matrix3d R;
    R.row(0) = left.transpose();
    R.row(1) = u.transpose();
    R.row(2) = f.transpose();
    return R;
}

Points Frame::to_canonical(const Points& input) const { return input * rotation.transpose(); }

Points Frame::to_unit(const Points& input) const {
    Points out = to_canonical(input);
    for (Eigen::Index i = 0; i < out.rows(); ++i) out.row(i) = canonical_to_unit(out.row(i).transpose()).transpose();
    return out;
}

} // namespace autorig
