// autorig rig MESH -o OUT.glb: the whole job for one file.
#include "cli_common.h"
#include "rig_flags.h"

#include "autorig/core/errors.h"
#include "autorig/core/file_util.h"
#include "autorig/io/gltf_export.h"
#include "autorig/tools/preview.h"

#include <cstdio>

namespace autorig::cli {

Command add_rig_command(CLI::App& app) {
    struct Opts {
        std::string mesh, output, preview;
        bool strict = false;
        RigFlags rig;
        CommonFlags common;
    };
    auto opts = std::make_shared<Opts>();
    CLI::App* sub = app.add_subcommand("rig", "Rig and skin a character: mesh + skeleton -> rigged glTF");
    sub->add_option("mesh", opts->mesh, kMeshFileHelp)->required();
    sub->add_option("-o,--output", opts->output, "Output .glb or .gltf (a folder for --format pinocchio)")->required();
    sub->add_option("--preview", opts->preview, "Also write a picture of the rig, .png or .jpg (docs/preview.md)");
    sub->add_flag("--strict", opts->strict,
                  "Exit 3 when the rig needs a person to look at it (the file is still written; docs/review.md)");
    add_rig_flags(sub, opts->rig, /*batch=*/false);
    add_common_flags(sub, opts->common);

    Command cmd;
    cmd.app = sub;
    cmd.common = &opts->common;
    cmd.input = [opts] { return opts->mesh; };
    cmd.run = [opts]() -> int {
        Console console(opts->common);
        console.cancel_on_interrupt();
        RigOptions o = rig_options_from_flags(opts->rig);
        o.threads = opts->common.threads;
        check_output_not_input(opts->mesh, opts->output);
        if (!opts->preview.empty() && o.format != OutputFormat::Gltf)
            throw InputError(std::string("--preview needs glTF output (not --format ") + to_string(o.format) + ")");
        if (!opts->preview.empty()) {
            (void)image_format_of(opts->preview); // refused before the rigging
            // Every destination is checked before the work, so none is written when another fails.
            check_output_not_input(opts->mesh, opts->preview);
            check_output_writable(opts->preview);
        }
        RigStats stats = rig_file(opts->mesh, opts->output, o, console.progress());
        if (!opts->preview.empty()) {
            ScopedTimer t(&stats.times, "preview");
            PreviewOptions po;
            po.threads = o.threads;
            write_preview(load_rigged_gltf(opts->output), opts->preview, po);
            stats.outputs.push_back(opts->preview);
        }
        console.finish_bar();
        if (opts->common.json) {
            nlohmann::json j = json_report(opts->mesh, stats.outputs, stats.warnings);
            j["counts"] = {{"vertices", stats.vertices},     {"triangles", stats.triangles},
                           {"components", stats.components}, {"joints", stats.joints},
                           {"spheres", stats.spheres},       {"frames", stats.frames}};
            nlohmann::json times = nlohmann::json::object();
            for (const auto& [name, s] : stats.times.entries) times[name] = s;
            j["times"] = times;
            j["total_seconds"] = stats.times.total();
            j["template"] = template_json(stats.templ);
            j["review"] = review_json(stats.review);
            j["orientation"] = {
                {"up", to_string(stats.orientation.up)},    {"forward", to_string(stats.orientation.forward)},
                {"detected", stats.orientation.detected},   {"confidence", stats.orientation.confidence},
                {"fell_back", stats.orientation.fell_back}, {"ground_pieces", stats.orientation.ground_pieces},
                {"notes", stats.orientation.notes}};
            j["options"] = nlohmann::json::parse(rig_options_to_json(o));
            // --reuse: the old joints kept where they were, and those placed afresh; null without it.
            j["reuse"] = stats.reuse ? nlohmann::json{{"kept", stats.reuse->kept}, {"placed", stats.reuse->recomputed}}
                                     : nlohmann::json(nullptr);
            // Under --strict a flagged rig is a failure, its file written all the same.
            if (opts->strict && stats.review.needed)
                j["errors"].push_back(json_error(review_line(opts->mesh, stats.review), kReviewExitCode));
            print_json(j);
        } else {
            for (const auto& f : stats.outputs) console.info("wrote " + f);
            if (stats.review.needed && !opts->strict) console.info(review_line(opts->mesh, stats.review));
        }
        // Under --strict a flagged rig is a failure: its line is printed even with -q or --json.
        if (opts->strict && stats.review.needed) {
            std::fprintf(stderr, "autorig: error: %s\n", review_line(opts->mesh, stats.review).c_str());
            return kReviewExitCode;
        }
        return 0;
    };
    return cmd;
}

} // namespace autorig::cli
