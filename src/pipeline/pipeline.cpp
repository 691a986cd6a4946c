#include "autorig/pipeline/pipeline.h"

#include "autorig/core/errors.h"
#include "autorig/core/file_util.h"
#include "autorig/core/skeleton.h"
#include "autorig/embed/embedding.h"
#include "autorig/embed/joint_names.h"
#include "autorig/embed/limb_roots.h"
#include "autorig/embed/penalty_weights.h"
#include "autorig/embed/refinement.h"
#include "autorig/embed/shape_cues.h"
#include "autorig/embed/shape_proportions.h"
#include "autorig/embed/skeletonize.h"
#include "autorig/embed/templates.h"
#include "autorig/field/discretize.h"
#include "autorig/io/gltf_export.h"
#include "autorig/io/motion.h"
#include "autorig/io/pinocchio_export.h"
#include "autorig/io/skeleton_io.h"
#include "autorig/skin/heat_weights.h"
#include "autorig/skin/retarget.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>

namespace fs = std::filesystem;

namespace autorig {

namespace {

// A learned penalty-weights file, read before the expensive stages; none for the built-in weights.
std::optional<PenaltyWeights> read_penalty_weights(const RigOptions& options) {
    if (options.penalty_weights.empty()) return std::nullopt;
    return load_penalty_weights(options.penalty_weights);
}

// Every pinned joint is one of the skeleton's; the message lists them all, since a pin's
// name has to match the template's spelling exactly (leftHand, not lefthand).
void check_pins(const Skeleton& templ, const std::vector<Pin>& pins) {
    for (const Pin& p : pins) {
        if (templ.find(p.joint) >= 0) continue;
        std::string names;
        for (const Joint& j : templ.joints) names += (names.empty() ? "" : ", ") + j.name;
        throw InputError("--pin " + p.joint + ": no such joint in skeleton '" + templ.name + "' (joints: " + names +
                         ")");
    }
}

// Pins far outside the mesh cannot be honoured: the embedding would quietly place the joint
// elsewhere. The margin lets a pin sit on a surface point the repairs or a rounding moved,
// or a joint just beyond a thin tip, without admitting points off the character.
constexpr double kPinBoxMargin = 0.1; // fraction of the box diagonal

void check_pins_inside(const Points& V, const std::vector<Pin>& pins, const std::string& source) {
    if (pins.empty() || V.rows() == 0) return;
    const Vec3 lo = V.colwise().minCoeff().transpose(), hi = V.colwise().maxCoeff().transpose();
    const double margin = kPinBoxMargin * (hi - lo).norm();
    for (const Pin& p : pins) {
        if (((p.position - lo).array() >= -margin).all() && ((hi - p.position).array() >= -margin).all()) continue;
        char b[400];
        std::snprintf(b, sizeof b, "pin %s=%g,%g,%g is outside the mesh (box x %g..%g, y %g..%g, z %g..%g)",
                      p.joint.c_str(), p.position.x(), p.position.y(), p.position.z(), lo.x(), hi.x(), lo.y(), hi.y(),
                      lo.z(), hi.z());
        throw InputError((source.empty() ? "" : source + ": ") + b);
    }
}

// `--joint-map FILE`: {"motion joint": "rig joint", ...}, as RetargetOptions::joint_map has
// it the other way round. Both sides are checked here so that the message names the file.
std::map<std::string, std::string> read_joint_map(const std::string& path, const MotionClip& motion) {
    const std::string text = read_file(path, 1u << 20); // a regular file, bounded like a sidecar
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(text);
    } catch (const std::exception& e) {
        throw InputError(json_error_message(path, e.what()));
    }
    if (!j.is_object())
        throw InputError(path + ": a joint map is a JSON object {\"motion joint\": \"rig joint\", ...}");
    std::map<std::string, std::string> rig_to_motion;
    for (auto it = j.begin(); it != j.end(); ++it) {
        if (!it.value().is_string() || it.value().get<std::string>().empty())
            throw InputError(path + ": \"" + it.key() + "\" must map to a rig joint's name");
        if (motion.find(it.key()) < 0)
            throw InputError(path + ": no joint '" + it.key() + "' in the motion " + motion.source);
        const std::string rig = it.value().get<std::string>();
        if (rig_to_motion.count(rig)) throw InputError(path + ": rig joint '" + rig + "' is given two motion joints");
        rig_to_motion[rig] = it.key();
    }
    return rig_to_motion;
}

void check_joint_map_targets(const std::map<std::string, std::string>& rig_to_motion, const Skeleton& skeleton,
                             const std::string& path) {
    for (const auto& [rig, motion_joint] : rig_to_motion) {
        if (skeleton.find(rig) >= 0) continue;
        std::string names;
        for (const Joint& j : skeleton.joints) names += (names.empty() ? "" : ", ") + j.name;
        throw InputError(path + ": '" + rig + "' is not a joint of the rig (joints: " + names + ")");
    }
}

// `--names`: only the human template has counterparts in those conventions.
void check_names_option(const RigOptions& options) {
    if (options.names.empty()) return;
    (void)convention_name(options.names, "");
    const auto& t = template_names();
    if (options.skeleton != "human" && std::find(t.begin(), t.end(), options.skeleton) != t.end())
        throw InputError("--names " + options.names + " needs the human template, not --skeleton " + options.skeleton);
}

// The progress of one pass of embed_and_refine: its "embedding" fractions mapped into
// [lo, hi] and never going back (each pinned search starts from 0 again), its "refinement"
// shown or not, so that the two passes show one bar per stage.
Progress embedding_pass(const Progress* progress, double lo, double hi, bool refinement,
                        const std::shared_ptr<double>& shown) {
    Progress p;
    if (!progress) return p;
    p.on_log = progress->on_log;
    p.cancel = progress->cancel;
    if (progress->on_progress)
        p.on_progress = [=, report = progress->on_progress](const std::string& stage, double f) {
            if (stage == "embedding") {
                *shown = std::max(*shown, lo + f * (hi - lo));
                report(stage, *shown);
            } else if (stage != "refinement" || refinement) {
                report(stage, f);
            }
        };
    return p;
}

} // namespace

void check_penalty_weights(const RigOptions& options) { (void)read_penalty_weights(options); }

Points embed_and_refine(const Points& U, const Triangles& F, const Discretization& disc, const Skeleton& templ,
                        const Eigen::AlignedBox3d& bounds, const EmbeddingOptions& eopt, const RefinementOptions& ropt,
                        Embedding* embedding, const Progress* progress, StageTimes* times,
                        const ShapeProportions* shape) {
    // The first pass fills the first half of the embedding bar, its refinement unshown; the
    // second (pinned) pass the rest, and the refinement bar is the kept pass's.
    const auto shown = std::make_shared<double>(0.0);
    const Progress first = embedding_pass(progress, 0.0, 0.5, false, shown);
    auto finish_bars = [&] {
        report_progress(progress, "embedding", 1.0);
        report_progress(progress, "refinement", 1.0);
    };
    {
        ScopedTimer t(times, "embedding");
        *embedding = embed_skeleton(disc, templ, bounds, eopt, &first);
    }
    check_cancel(progress);
    Points joints;
    {
        ScopedTimer t(times, "refinement");
        joints = refine_embedding(disc, templ, *embedding, ropt, &first);
    }
    check_cancel(progress);
    // The second pass: what the shape shows of those joints pinned (shape_cues.h).
    const ShapeCues cues = find_shape_cues(U, F, disc.field, templ, joints, *embedding, bounds, eopt, shape, times);
    if (!cues.found) {
        finish_bars();
        return joints;
    }
    const Progress second = embedding_pass(progress, 0.5, 1.0, true, shown);
    if (std::optional<Points> again = pinned_search(disc, cues, bounds, eopt, ropt, embedding, &second, times))
        return *again;
    finish_bars();
    return joints;
}

EmbedResult embed_repaired(const RepairedMesh& rm, const Frame& frame, const Skeleton& templ,
                           const std::vector<Pin>& pins, int threads, const Progress* progress, StageTimes* times,
                           const std::string& source, const PenaltyWeights* weights) {
    check_pins(templ, pins);
    check_pins_inside(rm.V, pins, source);
    const Points U = frame.to_unit(rm.V);
    DiscretizeOptions dopt;
    dopt.threads = threads;
    dopt.source = source;
    const Discretization disc = discretize(U, rm.F, dopt, progress, times);
    check_cancel(progress);
    const Eigen::AlignedBox3d bounds(U.colwise().minCoeff().transpose(), U.colwise().maxCoeff().transpose());
    EmbeddingOptions eopt;
    eopt.threads = threads;
    RefinementOptions ropt;
    if (weights) {
        weights->apply(eopt);
        weights->apply(ropt);
    }
    for (const Pin& p : pins) eopt.pins.push_back({p.joint, frame.to_unit(p.position)});
    // The template's heights moved to where this shape's crotch and neck are (big-headed
    // figures otherwise squeeze an adult's proportions); unchanged when unsure.
    ShapeProportions sp;
    ShapeProportionsOptions spo;
    spo.template_scale = eopt.template_scale;
    const Skeleton fitted = fit_template_to_shape(templ, disc.field, bounds, spo, &sp);
    log_info(progress, describe(sp));
    EmbedResult res;
    res.discretization = disc.report;
    const Points joints =
        embed_and_refine(U, rm.F, disc, fitted, bounds, eopt, ropt, &res.embedding, progress, times, &sp);
    res.skeleton = templ;
    res.skeleton.space = SkeletonSpace::Mesh;
    for (std::size_t j = 0; j < res.skeleton.joints.size(); ++j)
        res.skeleton.joints[j].position = frame.to_input(joints.row(static_cast<Eigen::Index>(j)).transpose());
    return res;
}

EmbedResult embed_mesh(const PreparedMesh& mesh, const Skeleton& templ, const RigOptions& options,
                       const PenaltyWeights* weights, const Progress* progress, StageTimes* times) {
    return embed_repaired(mesh.repaired, mesh.frame, templ, options.pins, options.threads, progress, times,
                          mesh.mesh.source, weights);
}

namespace {

// `--skeleton detect`: embeds the built-in template choose_template picks for the prepared
// mesh; when that one fits nowhere in the shape (an eight-legged spider for the quadruped),
// the next candidate, with a warning. Throws the first candidate's RigError when none fits.
EmbedResult embed_detected(const PreparedMesh& prep, const RigOptions& options, const PenaltyWeights* weights,
                           TemplateReport* report, const Progress* progress, StageTimes* times) {
    TemplateChoice c;
    {
        ScopedTimer t(times, "template");
        c = choose_template(prep.frame.to_canonical(prep.repaired.V), prep.repaired.F);
    }
    report->detected = true;
    report->confidence = c.confidence;
    report->candidates = c.candidates;
    char b[160];
    std::snprintf(b, sizeof b, "template: %s, chosen from the shape (%d ground contact%s, confidence %.2f)",
                  c.name.c_str(), c.contacts, c.contacts == 1 ? "" : "s", c.confidence);
    log_info(progress, b);
    std::optional<RigError> first;
    for (const TemplateCandidate& k : c.candidates) {
        try {
            EmbedResult r = embed_mesh(prep, template_skeleton(k.name), options, weights, progress, times);
            report->name = k.name;
            if (first) {
                report->confidence = 0.0;
                log_warning(progress, "the " + c.name + " template does not fit this character (" + first->what() +
                                          "); the " + k.name +
                                          " template is used: check the rig, or choose one with -s");
            }
            return r;
        } catch (const RigError& e) {
            if (!first) first = e;
        }
    }
    throw *first;
}

ReviewInput review_input(const Embedding* embedding, const OrientationReport& orientation,
                         const TemplateReport& templ) {
    ReviewInput in;
    in.embedding = embedding;
    in.orientation = orientation;
    in.template_detected = templ.detected;
    in.template_confidence = templ.confidence;
    return in;
}

} // namespace

Rig rig_mesh(const Mesh& mesh, const RigOptions& options, const Progress* caller, RigStats* stats) {
    RigStats local;
    RigStats& st = stats ? *stats : local;
    // Forward everything to the caller, and keep warnings for the report.
    Progress forward;
    if (caller) forward = *caller;
    forward.on_log = [caller, &st](LogLevel level, const std::string& msg) {
        if (level == LogLevel::Warning) st.warnings.push_back(msg);
        if (caller && caller->on_log) caller->on_log(level, msg);
    };
    const Progress* progress = &forward;
    st.vertices = static_cast<std::size_t>(mesh.V.rows());
    st.triangles = static_cast<std::size_t>(mesh.F.rows());
    validate_rig_options(options, mesh.source);
    // Bad skeleton or motion files are input errors: read them before the expensive stages.
    Skeleton given_joints, templ;
    const bool automatic = options.skeleton == "auto" || !options.reuse.empty();
    Rig old_rig;
    if (!options.reuse.empty()) {
        if (options.skeleton != "auto" && options.skeleton != "human" && options.skeleton != "detect")
            throw InputError("--reuse works with the automatic skeleton, not --skeleton " + options.skeleton);
        old_rig = load_rigged_gltf(options.reuse);
    }
    if (automatic && !options.joints.empty())
        throw InputError("--joints and --skeleton auto/--reuse exclude each other");
    if (automatic && !options.pins.empty()) throw InputError("--pin needs a template skeleton (not --skeleton auto)");
    if (options.joints == "input") {
        // The input file's own skeleton (a rigged FBX, glTF, ...), for the weights only.
        given_joints = mesh.info.skeleton;
        if (given_joints.joints.empty())
            throw InputError(mesh.source + ": --joints input: the file has no skeleton of its own");
    } else if (!options.joints.empty()) {
        given_joints = load_skeleton(options.joints);
        if (given_joints.space != SkeletonSpace::Mesh)
            throw InputError(options.joints + ": --joints needs positions in the mesh's frame (\"space\": \"mesh\")");
    } else if (!automatic && options.skeleton != "detect") {
        templ = skeleton_from_argument(options.skeleton);
        st.templ.name = options.skeleton;
        check_pins(templ, options.pins);
    }
    const std::optional<PenaltyWeights> weights = read_penalty_weights(options);
    check_names_option(options);
    MotionClip motion;
    RetargetOptions retarget_options;
    if (!options.motion.empty()) {
        ScopedTimer t(&st.times, "motion");
        motion = load_motion(options.motion);
    }
    if (!options.joint_map.empty()) {
        if (options.motion.empty()) throw InputError("--joint-map " + options.joint_map + " needs --motion");
        retarget_options.joint_map = read_joint_map(options.joint_map, motion);
        if (!templ.joints.empty()) check_joint_map_targets(retarget_options.joint_map, templ, options.joint_map);
    }
    PreparedMesh prep = prepare_mesh(mesh, options.prepare, options.threads, progress, &st.times);
    const RepairedMesh& rm = prep.repaired;
    st.components = rm.report.components;
    st.orientation = prep.orientation;
    check_cancel(progress);

    Rig rig;
    rig.frame = prep.frame;
    std::optional<Embedding> embedding; // the template's search record, for the review
    if (!options.joints.empty()) {
        // Weights only: the joints are given in the mesh's own units and frame.
        rig.skeleton = std::move(given_joints);
    } else if (automatic) {
        // The automatic skeleton's joints are already in the mesh: no embedding.
        SkeletonizeReport sr;
        rig.skeleton = skeletonize_mesh(rm, prep.frame, {}, options.threads, progress, &st.times, mesh.source, &sr);
        st.spheres = sr.spheres;
        if (!options.reuse.empty()) {
            ReuseReport rr;
            rig.skeleton = reuse_skeleton(old_rig, rm.V, rm.F, rig.skeleton, {}, &rr);
            log_info(progress, "--reuse " + options.reuse + ": kept " + std::to_string(rr.kept) + " joints, placed " +
                                   std::to_string(rr.recomputed) + " afresh");
            st.reuse = rr;
        }
    } else {
        EmbedResult er =
            options.skeleton == "detect"
                ? embed_detected(prep, options, weights ? &*weights : nullptr, &st.templ, progress, &st.times)
                : embed_mesh(prep, templ, options, weights ? &*weights : nullptr, progress, &st.times);
        st.spheres = er.discretization.spheres;
        rig.skeleton = std::move(er.skeleton);
        embedding = std::move(er.embedding);
    }
    st.joints = rig.skeleton.joints.size();
    st.review = review_rig(review_input(embedding ? &*embedding : nullptr, st.orientation, st.templ));
    check_cancel(progress);

    HeatWeightsOptions ho;
    ho.max_influences = options.max_influences;
    ho.threads = options.threads;
    Weights W;
    {
        ScopedTimer t(&st.times, "heat_weights");
        W = heat_weights(rm.V, rm.F, rig.skeleton, ho, progress);
    }
    rig.weights = weights_to_input(W, rm, prep.mesh.V, rig.skeleton);
    if (std::find(rm.grounded.begin(), rm.grounded.end(), char(1)) != rm.grounded.end()) rig.ground = rm.grounded;
    rig.mesh = std::move(prep.mesh);
    if (!motion.joints.empty()) {
        ScopedTimer t(&st.times, "motion");
        check_joint_map_targets(retarget_options.joint_map, rig.skeleton, options.joint_map);
        RetargetReport rr;
        rig.clips.push_back(retarget_to_rig(motion, rig, retarget_options, &rr));
        st.frames = rig.clips.back().times.size();
        if (!rr.by_structure.empty()) {
            std::string roles;
            for (const auto& r : rr.by_structure) roles += (roles.empty() ? "" : ", ") + r;
            log_info(progress, options.motion + ": joints found by the skeleton's structure, not by name: " + roles);
        }
        if (!rr.unmapped.empty()) {
            std::string names;
            for (const auto& n : rr.unmapped) names += (names.empty() ? "" : ", ") + n;
            log_warning(progress, options.motion + ": no motion joint drives " + names +
                                      " (they follow their parents; --joint-map FILE names them)");
        }
    }
    if (!options.names.empty()) {
        // After retargeting, which finds roles by the template's names.
        std::vector<std::string> kept = rename_joints(rig.skeleton, options.names);
        std::string tips, others;
        for (const auto& n : kept) {
            const int j = rig.skeleton.find(n);
            std::string& list = j >= 0 && rig.skeleton.joints[std::size_t(j)].tip ? tips : others;
            list += (list.empty() ? "" : ", ") + n;
        }
        if (!others.empty())
            log_warning(progress, "--names " + options.names + ": no counterpart, names kept: " + others);
        if (!tips.empty())
            log_info(progress,
                     "--names " + options.names + ": chain tips without a counterpart keep their names: " + tips);
    }
    return rig;
}

RigStats rig_file(const std::string& input, const std::string& output, const RigOptions& options,
                  const Progress* progress) {
    RigStats st;
    check_output_not_input(input, output);
    // Nor over any other file the rig reads (`--reuse old.glb -o old.glb` would lose the old rig).
    for (const std::string* other : {&options.reuse, &options.joints, &options.motion, &options.penalty_weights,
                                     &options.joint_map, &options.skeleton})
        if (!other->empty() && fs::exists(*other)) check_output_not_input(*other, output);
    // Fail before the work when the output cannot be written (a folder for Pinocchio's format).
    if (options.format == OutputFormat::Pinocchio) {
        std::error_code ec;
        if (fs::exists(output, ec) && !fs::is_directory(output, ec))
            throw OutputError(output + ": --format pinocchio needs a folder, and this is a file");
    } else {
        check_output_writable(output);
    }
    const Mesh mesh = load_input_mesh(input, options.prepare, &st.times);
    check_cancel(progress);
    Rig rig = rig_mesh(mesh, options, progress, &st);
    check_cancel(progress);
    {
        ScopedTimer t(&st.times, "write");
        if (options.format == OutputFormat::Pinocchio) {
            save_pinocchio(output, rig);
            st.outputs.push_back((fs::path(output) / "skeleton.out").string());
            st.outputs.push_back((fs::path(output) / "attachment.out").string());
        } else {
            GltfExportOptions go;
            go.max_influences = options.max_influences;
            go.generator = std::string("autorig ") + AUTORIG_VERSION;
            save_gltf(output, rig, go);
            st.outputs.push_back(output);
        }
    }
    return st;
}

EmbedStats embed_file(const std::string& input, const std::string& output, const RigOptions& options,
                      const Progress* progress) {
    EmbedStats st;
    check_output_not_input(input, output);
    const bool detect = options.skeleton == "detect";
    Skeleton templ;
    if (!detect) {
        templ = skeleton_from_argument(options.skeleton);
        st.templ.name = options.skeleton;
        check_pins(templ, options.pins);
    }
    const std::optional<PenaltyWeights> weights = read_penalty_weights(options);
    if (templ.space == SkeletonSpace::Mesh)
        log_info(progress,
                 "note: " + options.skeleton + " is in mesh space; only its directions and proportions are used");
    const PreparedMesh prep = prepare_mesh(input, options.prepare, options.threads, progress, &st.times);
    st.orientation = prep.orientation;
    st.result = detect ? embed_detected(prep, options, weights ? &*weights : nullptr, &st.templ, progress, &st.times)
                       : embed_mesh(prep, templ, options, weights ? &*weights : nullptr, progress, &st.times);
    st.review = review_rig(review_input(&st.result.embedding, st.orientation, st.templ));
    {
        ScopedTimer t(&st.times, "write");
        try {
            save_skeleton(output, st.result.skeleton);
        } catch (const OutputError&) {
            throw;
        } catch (const Error& e) {
            throw OutputError(output + ": " + e.what());
        }
    }
    return st;
}

SkeletonizeStats skeletonize_file(const std::string& input, const std::string& output, const PrepareOptions& prepare,
                                  const SkeletonizeOptions& options, int threads, const Progress* progress) {
    SkeletonizeStats st;
    check_output_not_input(input, output);
    check_output_writable(output);
    const PreparedMesh prep = prepare_mesh(input, prepare, threads, progress, &st.times);
    st.orientation = prep.orientation;
    st.skeleton = skeletonize_mesh(prep.repaired, prep.frame, options, threads, progress, &st.times, input, &st.report);
    {
        ScopedTimer t(&st.times, "write");
        save_skeleton(output, st.skeleton);
    }
    return st;
}

} // namespace autorig
