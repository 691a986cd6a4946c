#include "autorig/prep/orient_mesh.h"

#include "autorig/prep/ground.h"
#include "autorig/prep/orientation.h"

#include <cmath>

namespace autorig {

OrientationReport resolve_orientation(const Points& V, const Triangles& F, std::optional<Axis> up,
                                      std::optional<Axis> forward, const Progress* progress, int threads) {
    check_cancel(progress); // orient_mesh may run several detections, a tenth of a second each
    OrientationReport rep;
    if (up && forward) {
        rep.up = *up;
        rep.forward = *forward;
        return rep;
    }
    OrientationOptions oo;
    oo.threads = threads;
    if (up) {
        oo.fixed_up = true;
        oo.up = *up;
    }
    if (forward) {
        oo.fixed_forward = true;
        oo.forward = *forward;
    }
    const OrientationResult o = detect_orientation(V, F, oo);
    rep.detected = true;
    rep.confidence = o.confidence;
    rep.notes = o.notes;
    rep.up = o.up;
    rep.forward = o.forward;
    if (o.confidence < OrientationResult::kConfident) {
        // Unsure: the file's most likely convention is glTF's, unless the user fixed one axis.
        const Axis fallback_up = up.value_or(Axis::PosY);
        Axis fallback_fwd = forward.value_or(Axis::PosZ);
        if (std::abs(axis_vector(fallback_up).dot(axis_vector(fallback_fwd))) > 0.5)
            fallback_fwd = std::abs(axis_vector(fallback_up).z()) > 0.5 ? Axis::NegY : Axis::PosZ;
        log_warning(progress, "orientation unsure (confidence " + std::to_string(o.confidence).substr(0, 4) +
                                  "; best guess up " + to_string(rep.up) + ", forward " + to_string(rep.forward) +
                                  "): using up " + to_string(fallback_up) + ", forward " + to_string(fallback_fwd) +
                                  "; pass --up/--forward to choose");
        rep.up = fallback_up;
        rep.forward = fallback_fwd;
        rep.fell_back = true;
    }
    return rep;
}

OrientationReport orient_mesh(RepairedMesh& mesh, std::optional<Axis> up, std::optional<Axis> forward,
                              const Progress* progress, int threads, const std::string& source) {
    const std::vector<GroundPiece> ground = find_ground(mesh);
    if (ground.empty()) return resolve_orientation(mesh.V, mesh.F, up, forward, progress, threads);
    std::vector<int> pieces;
    for (const GroundPiece& g : ground) pieces.push_back(g.component);
    RepairedMesh body = without_pieces(mesh, pieces);
    if (body.F.rows() == 0) return resolve_orientation(mesh.V, mesh.F, up, forward, progress, threads);
    // The orientation of the rest decides whether a candidate is under it; when that is
    // unsure, a flat piece everything stands on is itself the best evidence of up.
    HeldLog log(progress);
    OrientationReport o = resolve_orientation(body.V, body.F, up, forward, &log.quiet, threads);
    std::string ground_note;
    if (o.fell_back && !up) {
        const Vec3 n = ground.front().normal;
        Eigen::Index k = 0;
        n.cwiseAbs().maxCoeff(&k);
        if (std::abs(n[k]) >= std::cos(10.0 * M_PI / 180.0)) {
            static const Axis pos[] = {Axis::PosX, Axis::PosY, Axis::PosZ},
                              neg[] = {Axis::NegX, Axis::NegY, Axis::NegZ};
            const Axis axis = n[k] > 0 ? pos[k] : neg[k];
            log.held.clear();
            o = resolve_orientation(body.V, body.F, axis, forward, &log.quiet, threads);
            o.detected = true;
            ground_note = "up " + to_string(axis) + ": the normal of the ground piece (the rest alone was unsure)";
        }
    }
    const Vec3 u = axis_vector(o.up);
    std::vector<int> accepted;
    std::size_t faces = 0;
    for (const GroundPiece& g : ground)
        if (g.normal.dot(u) >= std::cos(25.0 * M_PI / 180.0)) accepted.push_back(g.component), faces += g.faces;
    if (accepted.empty()) return resolve_orientation(mesh.V, mesh.F, up, forward, progress, threads);
    log.pass_on(progress);
    if (accepted.size() != pieces.size()) body = without_pieces(mesh, accepted);
    log_warning(progress, (source.empty() ? "" : source + ": ") + std::to_string(accepted.size()) +
                              " flat piece(s) under the character (" + std::to_string(faces) +
                              " faces) taken for the ground: left out of orientation, " +
                              "embedding and skinning, and written to its own unskinned node");
    if (!ground_note.empty()) o.notes.push_back(ground_note);
    o.notes.push_back("ground: " + std::to_string(accepted.size()) + " flat piece(s) under the feet set aside");
    o.ground_pieces = accepted.size();
    mesh = std::move(body);
    return o;
}

} // namespace autorig
