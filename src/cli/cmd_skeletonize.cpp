// autorig skeletonize MESH -o skeleton.json: an automatic curve skeleton (no template),
// written as a skeleton file in the mesh's frame (docs/skeletonize.md).
#include "cli_common.h"
#include "rig_flags.h"

#include "autorig/core/errors.h"
#include "autorig/pipeline/pipeline.h"

#include <cstdio>

namespace autorig::cli {

Command add_skeletonize_command(CLI::App& app) {
    struct Opts {
        std::string mesh, output;
        SkeletonizeOptions sk;
        RigFlags rig;
        CommonFlags common;
    };
    auto opts = std::make_shared<Opts>();
    CLI::App* sub = app.add_subcommand("skeletonize", "Build a skeleton from the shape itself (no template)");
    sub->add_option("mesh", opts->mesh, kMeshFileHelp)->required();
    sub->add_option("-o,--output", opts->output, "Skeleton file to write (JSON, space \"mesh\")")->required();
    sub->add_option("--tolerance", opts->sk.tolerance,
                    "Keep a curve point as a joint when its sphere strays from the cone between kept joints by more "
                    "than this times its radius")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    sub->add_option("--min-bone", opts->sk.min_bone,
                    "Merge bones shorter than this fraction of the mesh's largest bounding-box side")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    sub->add_option("--max-joints", opts->sk.max_joints, "At most this many joints, tips included (0: no limit)")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    add_rig_flags(sub, opts->rig, {"up", "forward", "allow_external_uris"});
    add_common_flags(sub, opts->common);

    Command cmd;
    cmd.app = sub;
    cmd.common = &opts->common;
    cmd.input = [opts] { return opts->mesh; };
    cmd.run = [opts]() -> int {
        Console console(opts->common);
        console.cancel_on_interrupt();
        const PrepareOptions prepare = rig_options_from_flags(opts->rig).prepare;
        if (opts->sk.max_joints == 1) throw InputError("--max-joints must be 0 (no limit) or at least 2");
        const SkeletonizeStats st =
            skeletonize_file(opts->mesh, opts->output, prepare, opts->sk, opts->common.threads, console.progress());
        console.finish_bar();
        const Skeleton& sk = st.skeleton;
        const SkeletonizeReport& rep = st.report;
        if (opts->common.json) {
            nlohmann::json j = json_report(opts->mesh, {opts->output}, console.warnings());
            j["up"] = to_string(st.orientation.up);
            j["forward"] = to_string(st.orientation.forward);
            j["joints"] = sk.joints.size();
            j["junctions"] = rep.junctions;
            j["tips"] = rep.tips;
            j["spheres"] = rep.spheres;
            j["spurs"] = rep.spurs;
            j["merged"] = rep.merged;
            j["dropped"] = rep.dropped;
            j["positions"] = positions_json(sk);
            add_report_tail(j, st.times, console);
            print_json(j);
        } else if (!opts->common.quiet) {
            std::printf("%s: %zu joints (%zu junctions, %zu tips) -> %s (%.2f s)\n", opts->mesh.c_str(),
                        sk.joints.size(), rep.junctions, rep.tips, opts->output.c_str(), st.times.total());
        }
        return 0;
    };
    return cmd;
}

} // namespace autorig::cli
