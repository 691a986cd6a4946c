// autorig preview RIG.glb -o OUT.png: a CPU-rendered picture of a rigged file (docs/preview.md).
#include "cli_common.h"

#include "autorig/core/errors.h"
#include "autorig/core/file_util.h"
#include "autorig/io/gltf_export.h"
#include "autorig/tools/preview.h"

#include <chrono>
#include <cstdio>

namespace autorig::cli {

Command add_preview_command(CLI::App& app) {
    struct Opts {
        std::string rig, output;
        std::string views = "front";
        int size = 512;
        std::string weights;
        std::string pose = "rest";
        bool no_skeleton = false;
        CommonFlags common;
    };
    auto opts = std::make_shared<Opts>();
    CLI::App* sub = app.add_subcommand(
        "preview", "Render a rigged glTF/GLB to PNG or JPEG: shaded mesh, skeleton, weights, test pose");
    sub->add_option("rig", opts->rig, "Rigged file (.glb or .gltf, e.g. written by 'autorig rig')")->required();
    sub->add_option("-o,--output", opts->output, "Picture to write: .png, .jpg or .jpeg")->required();
    sub->add_option("--views", opts->views, "Comma-separated views, tiled left to right: front,side,top")
        ->capture_default_str();
    sub->add_option("--size", opts->size, "Side of each view in pixels (16..8192)")->capture_default_str();
    sub->add_option("--weights", opts->weights,
                    "Colour the surface: 'all' = dominant joint per vertex, or a joint name = heat map of its weight");
    sub->add_option("--pose", opts->pose, "rest, or test (arms, legs and spine bent to expose bad weights)")
        ->capture_default_str();
    sub->add_flag("--no-skeleton", opts->no_skeleton, "Do not draw bones and joints");
    add_common_flags(sub, opts->common);

    Command cmd;
    cmd.app = sub;
    cmd.common = &opts->common;
    cmd.input = [opts] { return opts->rig; };
    cmd.run = [opts]() -> int {
        Console console(opts->common);
        const auto t0 = std::chrono::steady_clock::now();
        PreviewOptions po;
        po.views = parse_preview_views(opts->views);
        po.size = opts->size;
        po.weights = opts->weights;
        po.skeleton = !opts->no_skeleton;
        po.threads = opts->common.threads;
        if (opts->pose == "rest")
            po.pose = PreviewPose::Rest;
        else if (opts->pose == "test")
            po.pose = PreviewPose::Test;
        else
            throw InputError("--pose: expected rest or test, got '" + opts->pose + "'");
        check_output_not_input(opts->rig, opts->output);
        (void)image_format_of(opts->output); // an extension it cannot write fails before the work
        const Rig rig = load_rigged_gltf(opts->rig);
        const Image img = render_preview(rig, po);
        save_image(opts->output, img);
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (opts->common.json) {
            nlohmann::json j = json_report(opts->rig, {opts->output}, console.warnings());
            j["width"] = img.width;
            j["height"] = img.height;
            j["vertices"] = rig.mesh.V.rows();
            j["triangles"] = rig.mesh.F.rows();
            j["joints"] = rig.skeleton.joints.size();
            j["seconds"] = seconds;
            print_json(j);
        } else {
            console.info("wrote " + opts->output + " (" + std::to_string(img.width) + "x" + std::to_string(img.height) +
                         ")");
        }
        return 0;
    };
    return cmd;
}

} // namespace autorig::cli
