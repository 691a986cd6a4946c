// autorig info MESH: what the file holds and what repair would do.
#include "cli_common.h"
#include "rig_flags.h"

#include "autorig/pipeline/prepare_mesh.h"

#include <cstdio>

namespace autorig::cli {

namespace {

nlohmann::json vec_json(const Vec3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

} // namespace

Command add_info_command(CLI::App& app) {
    struct Opts {
        std::string mesh;
        RigFlags rig;
        CommonFlags common;
    };
    auto opts = std::make_shared<Opts>();
    CLI::App* sub = app.add_subcommand("info", "Print vertices, triangles, bounding box, topology and planned repairs");
    sub->add_option("mesh", opts->mesh, kMeshFileHelp)->required();
    add_rig_flags(sub, opts->rig, {"up", "forward", "allow_external_uris"});
    add_common_flags(sub, opts->common);

    Command cmd;
    cmd.app = sub;
    cmd.common = &opts->common;
    cmd.input = [opts] { return opts->mesh; };
    cmd.run = [opts]() -> int {
        Console console(opts->common);
        const PreparedMesh prep =
            prepare_mesh(opts->mesh, rig_options_from_flags(opts->rig).prepare, console.threads(), console.progress());
        const Mesh& mesh = prep.mesh;
        const RepairedMesh& rm = prep.repaired;
        const OrientationReport& orient = prep.orientation;
        const RepairReport& r = rm.report;
        const Frame& frame = prep.frame;
        const Vec3 lo_c = frame.to_canonical(rm.V).colwise().minCoeff().transpose();
        const Vec3 hi_c = frame.to_canonical(rm.V).colwise().maxCoeff().transpose();
        const double height = hi_c.y() - lo_c.y();
        nlohmann::json j = json_report(opts->mesh, {}, console.warnings());
        j["format"] = mesh.info.format;
        // metres per unit of the coordinates below; null when the file states no unit
        j["units"] = mesh.info.to_metres > 0.0 ? nlohmann::json(mesh.info.to_metres) : nlohmann::json();
        j["file_up"] = mesh.info.up.empty() ? nlohmann::json() : nlohmann::json(mesh.info.up);
        j["read_notes"] = mesh.info.notes;
        j["file_skeleton_joints"] = mesh.info.skeleton.joints.size();
        j["vertices"] = mesh.V.rows();
        j["triangles"] = mesh.F.rows();
        j["has_normals"] = mesh.N.rows() > 0;
        j["has_uvs"] = mesh.UV.rows() > 0;
        j["materials"] = mesh.materials.size();
        j["bbox"] = {{"min", vec_json(mesh.V.colwise().minCoeff().transpose())},
                     {"max", vec_json(mesh.V.colwise().maxCoeff().transpose())}};
        j["up"] = to_string(frame.up);
        j["forward"] = to_string(frame.forward);
        j["orientation"] = {{"detected", orient.detected},
                            {"confidence", orient.confidence},
                            {"fell_back", orient.fell_back},
                            {"ground_pieces", orient.ground_pieces},
                            {"notes", orient.notes}};
        j["height"] = height;
        j["components"] = r.components;
        j["boundary_edges"] = r.boundary_edges;
        j["nonmanifold_edges"] = r.nonmanifold_edges;
        j["closed"] = r.closed;
        j["area"] = r.area;
        j["volume"] = r.volume;
        j["repair"] = {{"welded_vertices", r.welded_vertices}, {"degenerate_faces", r.degenerate_faces},
                       {"duplicate_faces", r.duplicate_faces}, {"unreferenced_vertices", r.unreferenced_vertices},
                       {"vertices_after", r.vertices},         {"faces_after", r.faces}};
        if (opts->common.json) {
            print_json(j);
        } else if (!opts->common.quiet) {
            const Vec3 bmin = mesh.V.colwise().minCoeff().transpose(), bmax = mesh.V.colwise().maxCoeff().transpose();
            std::printf("file           %s\n", opts->mesh.c_str());
            std::printf("format         %s\n", mesh.info.format.c_str());
            if (mesh.info.to_metres > 0.0)
                std::printf("units          metres%s\n",
                            mesh.info.to_metres == 1.0 ? "" : " (converted from the file's unit)");
            else
                std::printf("units          not stated by the file (coordinates as they are)\n");
            for (const std::string& n : mesh.info.notes) std::printf("read           %s\n", n.c_str());
            if (!mesh.info.skeleton.joints.empty())
                std::printf("own skeleton   %zu joints (rig --joints input skins to them)\n",
                            mesh.info.skeleton.joints.size());
            std::printf("vertices       %lld\n", static_cast<long long>(mesh.V.rows()));
            std::printf("triangles      %lld\n", static_cast<long long>(mesh.F.rows()));
            std::printf("normals/uvs    %s / %s, %zu material(s)\n", mesh.N.rows() ? "yes" : "no",
                        mesh.UV.rows() ? "yes" : "no", mesh.materials.size());
            std::printf("bounding box   [%g %g %g] .. [%g %g %g]\n", bmin.x(), bmin.y(), bmin.z(), bmax.x(), bmax.y(),
                        bmax.z());
            std::printf("height         %g (up %s)\n", height, to_string(frame.up).c_str());
            const std::string how =
                !orient.detected   ? " (given)"
                : orient.fell_back ? " (unsure: default used)"
                                   : " (detected, confidence " + std::to_string(orient.confidence).substr(0, 4) + ")";
            std::printf("orientation    up %s, forward %s%s\n", to_string(frame.up).c_str(),
                        to_string(frame.forward).c_str(), how.c_str());
            std::printf("components     %zu\n", r.components);
            if (orient.ground_pieces)
                std::printf("ground         %zu flat piece(s) under the feet: set aside, rigid with the root\n",
                            orient.ground_pieces);
            std::printf("boundary edges %zu\n", r.boundary_edges);
            std::printf("non-manifold   %zu edges\n", r.nonmanifold_edges);
            std::printf("closed         %s\n", r.closed ? "yes" : "no");
            std::printf("volume         %g (approximate%s)\n", r.volume, r.closed ? "" : ", mesh is open");
            std::printf(
                "repairs        weld %zu vertices, drop %zu degenerate and %zu duplicate faces, %zu unused vertices\n",
                r.welded_vertices, r.degenerate_faces, r.duplicate_faces, r.unreferenced_vertices);
        }
        return 0;
    };
    return cmd;
}

} // namespace autorig::cli
