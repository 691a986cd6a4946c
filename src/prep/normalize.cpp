#include "autorig/prep/normalize.h"

namespace autorig {

Frame normalize(const Points& V, const NormalizeOptions& options) {
    Frame frame;
    frame.up = options.up;
    frame.forward = options.forward;
    frame.rotation = orientation_rotation(options.up, options.forward);
    const Points C = frame.to_canonical(V);
    const Vec3 lo = C.colwise().minCoeff().transpose(), hi = C.colwise().maxCoeff().transpose();
    frame.center = 0.5 * (lo + hi);
    const double side = (hi - lo).maxCoeff();
    frame.scale = side > 0 ? 1.0 / side : 1.0;
    return frame;
}

} // namespace autorig
