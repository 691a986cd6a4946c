// autorig from-animation: animated mesh (frames or glTF) -> skinned glTF with bones,
// weights and one clip (docs/from-animation.md).
#include "cli_common.h"

#include "autorig/core/errors.h"
#include "autorig/core/file_util.h"
#include "autorig/tools/from_animation.h"

#include <chrono>
#include <cstdio>

namespace autorig::cli {

Command add_from_animation_command(CLI::App& app) {
    struct Opts {
        std::string frames, rest, gltf, output, report;
        int bones = 0;
        int max_influences = 4;
        int iters = 30;
        double fps = 30.0;
        bool no_weld = false;
        bool flat = false;
        CommonFlags common;
    };
    auto opts = std::make_shared<Opts>();
    CLI::App* sub = app.add_subcommand(
        "from-animation", "Recover bones, skin weights and bone motion from an animated mesh (skinning decomposition)");
    auto* fr =
        sub->add_option("--frames", opts->frames, "Frame meshes, a quoted pattern such as 'DIR/*.obj' (natural order)");
    sub->add_option("--rest", opts->rest, "Rest pose mesh (default: the first frame)")->needs(fr);
    auto* gl = sub->add_option("--gltf", opts->gltf, "glTF/GLB with morph-target or per-mesh animation")->excludes(fr);
    fr->excludes(gl);
    sub->add_option("-o,--output", opts->output, "Output .glb or .gltf")->required();
    sub->add_option("--bones", opts->bones, "Number of bones (0 = add bones until E_RMS <= 0.5)")
        ->capture_default_str()
        ->check(CLI::NonNegativeNumber);
    sub->add_option("--max-influences", opts->max_influences, "Bones per vertex, 1..8")
        ->capture_default_str()
        ->check(CLI::Range(1, 8));
    sub->add_option("--iters", opts->iters, "Maximum alternations of weight and transform solves")
        ->capture_default_str()
        ->check(CLI::NonNegativeNumber);
    sub->add_option("--fps", opts->fps, "Frames per second of the output clip (frame-file input)")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    sub->add_option("--report", opts->report, "Write the metrics as JSON to this file");
    sub->add_flag("--no-weld", opts->no_weld, "Do not merge coincident vertices that move together (UV seams)");
    sub->add_flag("--flat", opts->flat, "No bone hierarchy: every bone is a root");
    add_common_flags(sub, opts->common);

    Command cmd;
    cmd.app = sub;
    cmd.common = &opts->common;
    cmd.input = [opts] { return opts->gltf.empty() ? opts->frames : opts->gltf; };
    cmd.run = [opts]() -> int {
        const auto t0 = std::chrono::steady_clock::now();
        Console console(opts->common);
        if (opts->frames.empty() && opts->gltf.empty()) { // a usage error: exit 1 like CLI11's
            std::fprintf(stderr, "from-animation: give --frames or --gltf\nRun with --help for more information.\n");
            return 1;
        }
        AnimationInput in;
        in.gltf = opts->gltf;
        in.frames = opts->frames;
        in.rest = opts->rest;
        FromAnimationOptions fo;
        SkinningDecompositionOptions& so = fo.decomposition;
        so.bones = opts->bones;
        so.max_influences = opts->max_influences;
        so.iterations = opts->iters;
        so.threads = opts->common.threads;
        so.weld = !opts->no_weld;
        so.hierarchy = !opts->flat;
        fo.fps = opts->fps;
        fo.generator = std::string("autorig ") + AUTORIG_VERSION + " from-animation";
        const FromAnimationResult r = rig_from_animation(in, opts->output, fo, console.progress());
        const std::string& input = r.input;
        console.finish_bar();

        const SkinningMetrics& m = r.metrics;
        std::vector<std::string> outputs{opts->output};
        if (!opts->report.empty()) outputs.push_back(opts->report);
        nlohmann::json j = json_report(input, outputs, console.warnings());
        j["vertices"] = r.vertices;
        j["frames"] = r.frames;
        j["bones"] = m.bones;
        j["max_influences"] = m.max_influences;
        j["mean_influences"] = m.mean_influences;
        j["rmse"] = m.rmse;
        j["e_rms"] = m.e_rms;
        j["distortion_percent"] = m.distortion_percent;
        j["compression_ratio"] = m.compression_ratio;
        j["iterations"] = m.iterations;
        j["welded_vertices"] = m.welded_vertices;
        j["decomposition_seconds"] = m.seconds;
        j["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (!opts->report.empty())
            write_file_atomically(opts->report, j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
        if (opts->common.json) {
            print_json(j);
        } else if (!opts->common.quiet) {
            std::printf("%s: %d bones, E_RMS %.4g, distortion %.4g%%, RMSE %.4g, %d iterations, %.2f s -> %s\n",
                        input.c_str(), m.bones, m.e_rms, m.distortion_percent, m.rmse, m.iterations,
                        j["seconds"].get<double>(), opts->output.c_str());
        }
        return 0;
    };
    return cmd;
}

} // namespace autorig::cli
