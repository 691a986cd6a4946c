// autorig embed MESH --skeleton T -o joints.json: stages 1-3 only, the joints as an
// editable skeleton file (space "mesh") that `autorig rig --joints` reads.
#include "cli_common.h"

#include "autorig/field/discretize.h"
#include "autorig/embed/embedding.h"
#include "autorig/core/errors.h"
#include "autorig/core/file_util.h"
#include "autorig/embed/penalty_weights.h"
#include "autorig/io/mesh_io.h"
#include "autorig/prep/normalize.h"
#include "autorig/pipeline/pipeline.h"
#include "autorig/embed/refinement.h"
#include "autorig/prep/repair.h"
#include "autorig/core/skeleton.h"
#include "autorig/io/skeleton_io.h"
#include "autorig/embed/templates.h"

#include <algorithm>
#include <cstdio>
#include <sstream>

namespace autorig::cli {

namespace {

// "JOINT=x,y,z" -> pin in the input's frame.
Pin parse_pin(const std::string& text) {
    const auto eq = text.find('=');
    if (eq == std::string::npos || eq == 0)
        throw InputError("--pin '" + text + "': expected JOINT=x,y,z");
    Pin pin;
    pin.joint = text.substr(0, eq);
    std::string rest = text.substr(eq + 1);
    for (char& c : rest)
        if (c == ',') c = ' ';
    std::istringstream in(rest);
    double v[3];
    std::string extra;
    if (!(in >> v[0] >> v[1] >> v[2]) || (in >> extra))
        throw InputError("--pin '" + text + "': expected three numbers after '='");
    pin.position = Vec3(v[0], v[1], v[2]);
    if (!pin.position.allFinite()) throw InputError("--pin '" + text + "': non-finite position");
    return pin;
}

} // namespace

Command add_embed_command(CLI::App& app) {
    struct Opts {
        std::string mesh, skeleton = "human", output;
        std::string up = "auto", forward = "auto";
        std::vector<std::string> pins;
        std::string penalty_weights;
        bool allow_external = false;
        CommonFlags common;
    };
    auto opts = std::make_shared<Opts>();
    CLI::App* sub = app.add_subcommand("embed", "Place a skeleton's joints inside the character (no weights)");
    sub->add_option("mesh", opts->mesh, "Mesh file (.obj .off .ply .stl .gltf .glb)")->required();
    sub->add_option("--skeleton,-s", opts->skeleton, "human|quadruped|horse|centaur or a skeleton file")
        ->capture_default_str();
    sub->add_option("-o,--output", opts->output, "Joints file to write (JSON skeleton, space \"mesh\")")->required();
    sub->add_option("--pin", opts->pins, "Fix a joint: JOINT=x,y,z in the mesh's units and frame (repeatable)");
    add_orientation_flags(sub, opts->up, opts->forward);
    add_external_uris_flag(sub, opts->allow_external);
    sub->add_option("--penalty-weights", opts->penalty_weights, "Embedding penalty weights from `autorig learn` (docs/learning.md)");
    add_common_flags(sub, opts->common);

    Command cmd;
    cmd.app = sub;
    cmd.run = [opts]() -> int {
        Console console(opts->common);
        StageTimes times;
        std::vector<Pin> pins;
        for (const std::string& p : opts->pins) pins.push_back(parse_pin(p));
        check_output_not_input(opts->mesh, opts->output);
        Skeleton templ = skeleton_from_argument(opts->skeleton);
        PenaltyWeights weights;
        if (!opts->penalty_weights.empty()) weights = load_penalty_weights(opts->penalty_weights);
        if (templ.space == SkeletonSpace::Mesh)
            console.info("note: " + opts->skeleton + " is in mesh space; only its directions and proportions are used");

        // The same preparation and embedding code as `autorig rig`.
        const OrientedMesh om =
            load_oriented(opts->mesh, opts->allow_external, opts->up, opts->forward, console, times);
        const RepairedMesh& rm = om.repaired;
        const OrientationReport& orientation = om.orientation;
        const Frame& frame = om.frame;
        const EmbedResult er = embed_repaired(rm, frame, templ, pins, opts->common.threads, console.progress(), &times,
                                              opts->mesh, &weights);
        const Embedding& emb = er.embedding;
        const DiscretizeReport& disc_report = er.discretization;
        console.finish_bar();

        const Skeleton& out = er.skeleton;
        {
            ScopedTimer t(&times, "write");
            try {
                save_skeleton(opts->output, out);
            } catch (const OutputError&) {
                throw;
            } catch (const Error& e) {
                throw OutputError(opts->output + ": " + e.what());
            }
        }

        if (opts->common.json) {
            nlohmann::json j;
            j["version"] = AUTORIG_VERSION;
            j["file"] = opts->mesh;
            j["skeleton"] = out.name;
            j["output"] = opts->output;
            j["up"] = orientation.up;
            j["forward"] = orientation.forward;
            j["orientation_detected"] = orientation.detected;
            j["orientation_confidence"] = orientation.confidence;
            j["joints"] = out.joints.size();
            j["spheres"] = disc_report.spheres;
            j["expansions"] = emb.expansions;
            j["exhaustive"] = emb.optimal();
            j["penalty"] = emb.penalty;
            // Joints the limb-root pass fixed from the shape (pinned, but not by the user).
            nlohmann::json from_shape = nlohmann::json::array();
            for (std::size_t k = 0; k < emb.pinned.size(); ++k) {
                const bool user = std::any_of(pins.begin(), pins.end(),
                                              [&](const Pin& p) { return p.joint == out.joints[k].name; });
                if (emb.pinned[k] && !user) from_shape.push_back(out.joints[k].name);
            }
            j["placed_from_shape"] = from_shape;
            nlohmann::json terms;
            for (int k = 0; k < kPenaltyTermCount; ++k) terms[penalty_term_names()[k]] = emb.terms[k];
            j["penalty_terms"] = terms;
            j["positions"] = positions_json(out);
            add_report_tail(j, times, console);
            print_json(j);
        } else if (!opts->common.quiet) {
            std::printf("%s: %zu joints of '%s' -> %s (penalty %.3f, %.2f s)\n", opts->mesh.c_str(), out.joints.size(),
                        out.name.c_str(), opts->output.c_str(), emb.penalty, times.total());
        }
        return 0;
    };
    return cmd;
}

} // namespace autorig::cli
