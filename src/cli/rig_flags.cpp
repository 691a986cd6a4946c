#include "rig_flags.h"

#include "cli_common.h"

#include "autorig/core/errors.h"
#include "autorig/embed/penalty_weights.h"

#include <cmath>
#include <cstdlib>

namespace autorig::cli {

void add_rig_flags(CLI::App* app, RigFlags& f, bool batch) {
    app->add_option("--skeleton,-s", f.skeleton,
                    "human|quadruped|horse|centaur, a skeleton file, or auto (built from the shape)")
        ->capture_default_str();
    if (!batch) {
        app->add_option("--joints", f.joints, "Joint positions (embed output or a skeleton file in mesh space): weights only");
        app->add_option("--reuse", f.reuse,
                        "Old rig (.glb/.gltf) of this mesh before an edit: keep its joints where the shape did not "
                        "change (implies --skeleton auto)");
    }
    app->add_option("--pin", f.pins, "JOINT=x,y,z: fix a joint (input units and frame); repeatable");
    app->add_option("--motion", f.motion, "BVH or Pinocchio motion file to retarget and write as an animation");
    add_orientation_flags(app, f.up, f.forward);
    app->add_option("--max-influences", f.max_influences, "Joints per vertex, 1..8")
        ->check(CLI::Range(1, 8))
        ->capture_default_str();
    if (!batch)
        app->add_option("--format", f.format, "gltf (.glb/.gltf by extension) or pinocchio (skeleton.out + attachment.out)")
            ->check(CLI::IsMember({"gltf", "pinocchio"}))
            ->capture_default_str();
    add_external_uris_flag(app, f.allow_external_uris);
    app->add_option("--penalty-weights", f.penalty_weights, "Embedding penalty weights from `autorig learn` (docs/learning.md)");
}

RigOptions rig_options_from_flags(const RigFlags& f) {
    RigOptions o;
    o.skeleton = f.skeleton;
    o.joints = f.joints;
    o.reuse = f.reuse;
    o.motion = f.motion;
    o.up = f.up;
    o.forward = f.forward;
    o.max_influences = f.max_influences;
    o.format = f.format;
    o.allow_external_uris = f.allow_external_uris;
    o.penalty_weights = f.penalty_weights;
    for (const auto& p : f.pins) {
        const auto eq = p.find('=');
        if (eq == std::string::npos || eq == 0) throw InputError("--pin '" + p + "': expected JOINT=x,y,z");
        Pin pin;
        pin.joint = p.substr(0, eq);
        const std::string xyz = p.substr(eq + 1);
        const char* s = xyz.c_str();
        for (int k = 0; k < 3; ++k) {
            char* e = nullptr;
            const double v = std::strtod(s, &e);
            if (e == s || !std::isfinite(v)) throw InputError("--pin '" + p + "': expected JOINT=x,y,z with three numbers");
            pin.position[k] = v;
            s = e;
            if (k < 2) {
                if (*s != ',') throw InputError("--pin '" + p + "': expected JOINT=x,y,z");
                ++s;
            }
        }
        if (*s) throw InputError("--pin '" + p + "': trailing characters");
        o.pins.push_back(pin);
    }
    // A bad weights file fails before any work (batch: before the first file).
    if (!o.penalty_weights.empty()) (void)load_penalty_weights(o.penalty_weights);
    // Validate axes early so the message names the option.
    if (o.up != "auto") (void)parse_axis(o.up);
    if (o.forward != "auto") (void)parse_axis(o.forward);
    return o;
}

} // namespace autorig::cli
