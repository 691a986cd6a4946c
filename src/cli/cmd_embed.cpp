// autorig embed MESH --skeleton T -o joints.json: stages 1-3 only, the joints as an
// editable skeleton file (space "mesh") that `autorig rig --joints` reads.
#include "cli_common.h"
#include "rig_flags.h"

#include "autorig/core/errors.h"
#include "autorig/pipeline/pipeline.h"

#include <algorithm>
#include <cstdio>

namespace autorig::cli {

Command add_embed_command(CLI::App& app) {
    struct Opts {
        std::string mesh, output;
        bool strict = false;
        RigFlags rig;
        CommonFlags common;
    };
    auto opts = std::make_shared<Opts>();
    CLI::App* sub = app.add_subcommand("embed", "Place a skeleton's joints inside the character (no weights)");
    sub->add_option("mesh", opts->mesh, kMeshFileHelp)->required();
    sub->add_option(
           "--skeleton,-s", opts->rig.options.skeleton,
           "detect (human or quadruped, chosen from the shape), human|quadruped|horse|centaur or a skeleton file")
        ->capture_default_str();
    sub->add_option("-o,--output", opts->output, "Joints file to write (JSON skeleton, space \"mesh\")")->required();
    sub->add_option("--pin", opts->rig.pins, "Fix a joint: JOINT=x,y,z in the mesh's units and frame (repeatable)");
    sub->add_flag("--strict", opts->strict,
                  "Exit 3 when the joints need a person to look at them (the file is still written; docs/review.md)");
    add_rig_flags(sub, opts->rig, {"up", "forward", "allow_external_uris", "penalty_weights"});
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
        const EmbedStats st = embed_file(opts->mesh, opts->output, o, console.progress());
        console.finish_bar();
        const Embedding& emb = st.result.embedding;
        const Skeleton& out = st.result.skeleton;
        if (opts->common.json) {
            nlohmann::json j = json_report(opts->mesh, {opts->output}, console.warnings());
            j["skeleton"] = out.name;
            j["template"] = template_json(st.templ);
            j["review"] = review_json(st.review);
            j["up"] = to_string(st.orientation.up);
            j["forward"] = to_string(st.orientation.forward);
            j["orientation_detected"] = st.orientation.detected;
            j["orientation_confidence"] = st.orientation.confidence;
            j["joints"] = out.joints.size();
            j["spheres"] = st.result.discretization.spheres;
            j["expansions"] = emb.expansions;
            j["exhaustive"] = emb.optimal();
            j["penalty"] = emb.penalty;
            // Joints the limb-root pass fixed from the shape (pinned, but not by the user).
            nlohmann::json from_shape = nlohmann::json::array();
            for (std::size_t k = 0; k < emb.pinned.size(); ++k) {
                const bool user = std::any_of(o.pins.begin(), o.pins.end(),
                                              [&](const Pin& p) { return p.joint == out.joints[k].name; });
                if (emb.pinned[k] && !user) from_shape.push_back(out.joints[k].name);
            }
            j["placed_from_shape"] = from_shape;
            nlohmann::json terms;
            for (int k = 0; k < kPenaltyTermCount; ++k) terms[penalty_term_names()[k]] = emb.terms[k];
            j["penalty_terms"] = terms;
            j["positions"] = positions_json(out);
            add_report_tail(j, st.times, console);
            if (opts->strict && st.review.needed)
                j["errors"].push_back(json_error(review_line(opts->mesh, st.review), kReviewExitCode));
            print_json(j);
        } else if (!opts->common.quiet) {
            std::printf("%s: %zu joints of '%s' -> %s (penalty %.3f, %.2f s)\n", opts->mesh.c_str(), out.joints.size(),
                        out.name.c_str(), opts->output.c_str(), emb.penalty, st.times.total());
            if (st.review.needed && !opts->strict) console.info(review_line(opts->mesh, st.review));
        }
        if (opts->strict && st.review.needed) {
            std::fprintf(stderr, "autorig: error: %s\n", review_line(opts->mesh, st.review).c_str());
            return kReviewExitCode;
        }
        return 0;
    };
    return cmd;
}

} // namespace autorig::cli
