// autorig eval RIG.glb --reference DIR/NAME: score a rig against an artist's (docs/eval.md).
#include "cli_common.h"

#include "autorig/core/errors.h"
#include "autorig/io/gltf_export.h"
#include "autorig/tools/eval.h"

#include <cmath>
#include <cstdio>

namespace autorig::cli {

namespace {

// "DIR/NAME" from "DIR/NAME", "DIR/NAME.obj" or "DIR/NAME.map.json".
std::string reference_base(std::string s) {
    for (const char* ext : {".obj", ".map.json", ".joints.json", ".weights.json"}) {
        const std::string e(ext);
        if (s.size() > e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0)
            return s.substr(0, s.size() - e.size());
    }
    return s;
}

nlohmann::json report_json(const EvalReport& r, const Reference& ref, const std::string& rig_path,
                           const EvalOptions& options) {
    nlohmann::json j = json_report(rig_path, {}, {});
    j["rig"] = rig_path;
    j["reference"] = r.reference;
    j["template"] = ref.template_name;
    j["height"] = r.height;
    j["vertices"] = r.vertices;
    j["rig_joints"] = r.rig_joints;
    j["artist_joints"] = r.artist_joints;
    nlohmann::json joints = nlohmann::json::array();
    for (const JointError& e : r.joints)
        joints.push_back({{"joint", e.joint}, {"artist_joint", e.artist_joint}, {"error", e.error}});
    j["joints"] = joints;
    j["missing_joints"] = r.missing;
    j["joint_error"] = {{"mean", r.mean_error},
                        {"median", r.median_error},
                        {"max", r.max_error},
                        {"max_joint", r.max_joint},
                        {"count", r.joints.size()}};
    j["embedded_ok"] = r.embedded_ok;
    j["tolerance"] = options.embedded_tolerance;
    nlohmann::json parts = nlohmann::json::array();
    const std::vector<std::string> names = reference_parts(ref);
    double total = 0.0;
    for (double a : r.parts.part_area) total += a;
    for (std::size_t p = 0; p < names.size() && p < r.parts.part_area.size(); ++p)
        parts.push_back({{"part", names[p]},
                         {"area_share", total > 0.0 ? r.parts.part_area[p] / total : 0.0},
                         {"agreement", r.parts.part_agreement[p]}});
    j["part_agreement"] = r.parts.agreement;
    j["part_l1"] = r.parts.l1;
    j["parts"] = parts;
    j["cd_j2j"] = r.cd_j2j;
    j["cd_j2b"] = r.cd_j2b;
    j["cd_b2b"] = r.cd_b2b;
    j["zero_weight_vertices"] = r.zero_weight_vertices;
    j["max_influences"] = r.max_influences;
    return j;
}

void print_text(const EvalReport& r, const Reference& ref, const std::string& rig_path, const EvalOptions& options) {
    std::printf("rig              %s\n", rig_path.c_str());
    std::printf("reference        %s (%s template, %lld vertices, height %g)\n", r.reference.c_str(),
                ref.template_name.c_str(), r.vertices, r.height);
    if (r.joints.empty())
        std::printf("joint error      no rig joint carries a mapped template name\n");
    else
        std::printf("joint error      mean %.4f  median %.4f  max %.4f (%s)  of height, %zu joints\n", r.mean_error,
                    r.median_error, r.max_error, r.max_joint.c_str(), r.joints.size());
    std::printf("embedded ok      %s (every mapped joint within %.2f of height%s)\n", r.embedded_ok ? "yes" : "no",
                options.embedded_tolerance, r.missing.empty() ? "" : ", some missing");
    std::printf("part agreement   %.3f   L1 %.3f (0..2), %d parts\n", r.parts.agreement, r.parts.l1, r.parts.parts);
    std::printf("RigNet metrics   CD-J2J %.4f  CD-J2B %.4f  CD-B2B %.4f  of height (%d rig, %d artist joints)\n",
                r.cd_j2j, r.cd_j2b, r.cd_b2b, r.rig_joints, r.artist_joints);
    std::printf("weights          %lld zero-weight vertices, at most %d influences\n", r.zero_weight_vertices,
                r.max_influences);
    std::printf("\n%-20s %-28s %8s\n", "joint", "artist joint", "error");
    for (const JointError& e : r.joints)
        std::printf("%-20s %-28s %8.4f%s\n", e.joint.c_str(), e.artist_joint.c_str(), e.error,
                    e.error > options.embedded_tolerance ? "  > tolerance" : "");
    for (const std::string& m : r.missing) std::printf("%-20s %-28s %8s\n", m.c_str(), "", "missing");
    const std::vector<std::string> names = reference_parts(ref);
    double total = 0.0;
    for (double a : r.parts.part_area) total += a;
    std::printf("\n%-20s %8s %10s\n", "part", "area %", "agreement");
    for (std::size_t p = 0; p < names.size() && p < r.parts.part_area.size(); ++p)
        std::printf("%-20s %8.1f %10.3f\n", names[p].c_str(), total > 0.0 ? 100.0 * r.parts.part_area[p] / total : 0.0,
                    r.parts.part_agreement[p]);
}

} // namespace

Command add_eval_command(CLI::App& app) {
    struct Opts {
        std::string rig, reference;
        double tolerance = EvalOptions{}.embedded_tolerance;
        CommonFlags common;
    };
    auto opts = std::make_shared<Opts>();
    CLI::App* sub = app.add_subcommand("eval", "Score a rig against an artist's rig of the same mesh (docs/eval.md)");
    sub->add_option("rig", opts->rig, "Rigged .glb or .gltf (autorig rig output)")->required();
    sub->add_option("--reference", opts->reference,
                    "DIR/NAME of NAME.obj, NAME.joints.json, NAME.weights.json and NAME.map.json")
        ->required();
    sub->add_option("--tolerance", opts->tolerance, "Joint error (fraction of height) for 'embedded ok'")
        ->capture_default_str();
    add_common_flags(sub, opts->common);

    Command cmd;
    cmd.app = sub;
    cmd.common = &opts->common;
    cmd.input = [opts] { return opts->rig; };
    cmd.run = [opts]() -> int {
        if (!(opts->tolerance > 0.0) || !std::isfinite(opts->tolerance))
            throw InputError("--tolerance must be a positive number");
        EvalOptions eo;
        eo.embedded_tolerance = opts->tolerance;
        const Reference ref = load_reference(reference_base(opts->reference));
        Rig rig = load_rigged_gltf(opts->rig);
        // A rig of an FBX or COLLADA original is in metres and +Y up, its reference in the file's own.
        apply_alignment(align_to_reference(rig.mesh.V, ref), rig.mesh.V, rig.skeleton);
        const std::vector<int> match = match_rig_vertices(rig.mesh.V, ref, opts->rig);
        const EvalReport r = evaluate_rig(rig.skeleton, weights_for_reference(rig.weights, match), ref, eo);
        if (opts->common.json)
            print_json(report_json(r, ref, opts->rig, eo));
        else if (!opts->common.quiet)
            print_text(r, ref, opts->rig, eo);
        return 0;
    };
    return cmd;
}

} // namespace autorig::cli
