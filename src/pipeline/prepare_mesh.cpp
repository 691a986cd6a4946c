#include "autorig/pipeline/prepare_mesh.h"

#include "autorig/core/errors.h"
#include "autorig/io/mesh_io.h"
#include "autorig/prep/normalize.h"

#include <algorithm>

namespace autorig {

Mesh load_input_mesh(const std::string& path, const PrepareOptions& options, StageTimes* times) {
    LoadOptions lo;
    lo.allow_external_uris = options.allow_external_uris;
    ScopedTimer t(times, "load");
    return load_mesh(path, lo);
}

PreparedMesh prepare_mesh(Mesh mesh, const PrepareOptions& options, int threads, const Progress* caller,
                          StageTimes* times) {
    PreparedMesh p;
    p.mesh = std::move(mesh);
    Progress progress;
    if (caller) progress = *caller;
    progress.on_log = [caller, &p](LogLevel level, const std::string& message) {
        if (level == LogLevel::Warning) p.warnings.push_back(message);
        log_message(caller, level, message);
    };
    // What the reader converted or left out: a texture it could not take is a warning (the
    // rig looks different from the file), the rest is information.
    for (const std::string& note : p.mesh.info.notes)
        log_message(&progress, note.rfind("texture ", 0) == 0 ? LogLevel::Warning : LogLevel::Info,
                    p.mesh.source + ": " + note);
    {
        ScopedTimer t(times, "repair");
        p.repaired = repair(p.mesh, {}, &progress);
    }
    check_cancel(caller);
    if (p.repaired.F.rows() == 0) {
        // Far from the origin, positions stored as 32-bit floats (OBJ, PLY, STL, glTF) keep
        // about seven digits: a small mesh there collapses onto a coarse grid.
        const Vec3 lo = p.mesh.V.colwise().minCoeff().transpose(), hi = p.mesh.V.colwise().maxCoeff().transpose();
        const double far = std::max(lo.cwiseAbs().maxCoeff(), hi.cwiseAbs().maxCoeff());
        const double size = (hi - lo).maxCoeff();
        throw InputError(p.mesh.source + ": no usable faces after repair (all degenerate)" +
                         (far > 1e5 * size ? std::string("; its coordinates lie far from the origin for its size, "
                                                         "where 32-bit positions lose its detail: move it near the "
                                                         "origin")
                                           : std::string()));
    }
    {
        ScopedTimer t(times, "orientation");
        p.orientation = orient_mesh(p.repaired, options.up, options.forward, &progress, threads, p.mesh.source);
    }
    NormalizeOptions no;
    no.up = p.orientation.up;
    no.forward = p.orientation.forward;
    p.frame = normalize(p.repaired.V, no);
    return p;
}

PreparedMesh prepare_mesh(const std::string& path, const PrepareOptions& options, int threads, const Progress* progress,
                          StageTimes* times) {
    return prepare_mesh(load_input_mesh(path, options, times), options, threads, progress, times);
}

} // namespace autorig
