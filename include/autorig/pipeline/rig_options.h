#pragma once
// The options of one rig run, declared once. for_each_rig_option is their one table (JSON
// key, flag, help text, the member bound; the default is RigOptions{}'s value): the command
// line of `rig`, `batch` and `embed` and the JSON of sidecars, configs, reports and batch
// stamps are both read and written through it, so the two cannot drift apart.
#include "autorig/core/types.h"
#include "autorig/pipeline/prepare_mesh.h"

#include <optional>
#include <string>
#include <vector>

namespace autorig {

/// A joint fixed by the user (`--pin JOINT=x,y,z`), in the input's units and frame.
struct Pin {
    std::string joint;
    Vec3 position{0, 0, 0};
};

enum class OutputFormat {
    Gltf,      ///< .glb or .gltf, by the output's extension
    Pinocchio, ///< a folder receiving skeleton.out and attachment.out
};

struct RigOptions {
    /// "detect" (a built-in template chosen from the shape: template_choice.h), a built-in
    /// template name, a skeleton file, or "auto" (skeletonize.h)
    std::string skeleton = "detect";
    std::string joints; ///< joint positions file, or "input" (the input's own skeleton): weights only
    std::string reuse;  ///< old rig (.glb/.gltf) to keep unchanged joints from; implies "auto"
    std::vector<Pin> pins;
    std::string motion;     ///< BVH or Pinocchio motion file, empty for none
    std::string joint_map;  ///< JSON {"motion joint": "rig joint"} overriding the automatic correspondence
    std::string names;      ///< joint names written: empty (the template's), "mixamo", "unity" or "vrm"
    PrepareOptions prepare; ///< up, forward (empty: detected), allow_external_uris
    int max_influences = 4; ///< joints per vertex (validate_rig_options: 1..8)
    OutputFormat format = OutputFormat::Gltf;
    std::string penalty_weights; ///< penalty-weights file (`autorig learn`), empty = built-in weights
    int threads = 0;             ///< 0 = all cores; outputs do not depend on it (not in the table)
};

/// What the table says of one option besides the member it binds.
struct RigOptionInfo {
    enum Traits : unsigned {
        kRigOnly = 1,   ///< a flag of `rig`, not of `batch`
        kPath = 2,      ///< a file: relative to the sidecar's or config's folder when it exists there
        kOmitEmpty = 4, ///< written to JSON only when set, so stamps from before it existed still match
    };
    const char* key;   ///< JSON key
    const char* flags; ///< command-line names, CLI11 style
    const char* help;
    unsigned traits = 0;
    int min = 0, max = 0; ///< an integer's allowed range
};

/// Calls visit(info, member) for every option of `options` (a RigOptions, const or not),
/// in the order of `rig --help`.
template <class Options, class Visit>
void for_each_rig_option(Options& o, Visit&& visit) {
    using I = RigOptionInfo;
    visit(I{"skeleton", "--skeleton,-s",
            "detect (human or quadruped, chosen from the shape), human|quadruped|horse|centaur, a skeleton file, "
            "or auto (built from the shape)",
            I::kPath},
          o.skeleton);
    visit(I{"joints", "--joints",
            "Joint positions (embed output, a skeleton file in mesh space, or 'input': the input file's own skeleton): "
            "weights only",
            I::kRigOnly | I::kPath},
          o.joints);
    visit(I{"reuse", "--reuse",
            "Old rig (.glb/.gltf) of this mesh before an edit: keep its joints where the shape did not change "
            "(implies --skeleton auto)",
            I::kRigOnly | I::kPath | I::kOmitEmpty},
          o.reuse);
    visit(I{"pins", "--pin", "JOINT=x,y,z: fix a joint (input units and frame); repeatable"}, o.pins);
    visit(I{"motion", "--motion", "BVH or Pinocchio motion file to retarget and write as an animation", I::kPath},
          o.motion);
    visit(I{"joint_map", "--joint-map",
            "JSON object {\"motion joint\": \"rig joint\", ...} for --motion, where names and structure fail",
            I::kPath | I::kOmitEmpty},
          o.joint_map);
    visit(I{"names", "--names", "Write the joints with another convention's names: mixamo|unity|vrm (human rigs)",
            I::kOmitEmpty},
          o.names);
    visit(I{"up", "--up", "Up axis of the input: auto|x|y|z|-x|-y|-z"}, o.prepare.up);
    visit(I{"forward", "--forward", "Facing direction of the input: auto|x|y|z|-x|-y|-z"}, o.prepare.forward);
    visit(I{"max_influences", "--max-influences", "Joints per vertex, 1..8", 0, 1, 8}, o.max_influences);
    visit(I{"format", "--format", "gltf (.glb/.gltf by extension) or pinocchio (skeleton.out + attachment.out)",
            I::kRigOnly},
          o.format);
    visit(I{"allow_external_uris", "--allow-external-uris", "Let glTF files read buffers outside their folder"},
          o.prepare.allow_external_uris);
    visit(I{"penalty_weights", "--penalty-weights", "Embedding penalty weights from `autorig learn` (docs/learning.md)",
            I::kPath},
          o.penalty_weights);
}

/// "auto" for an empty axis, else as docs/cli.md spells it: x, y, z, -x, -y, -z.
std::string axis_text(const std::optional<Axis>& axis);
/// "auto" -> empty; otherwise parse_axis (InputError naming the text).
std::optional<Axis> axis_from_text(const std::string& text);
/// "gltf" or "pinocchio".
const char* to_string(OutputFormat format);
/// The format named by `text`; InputError naming `source` and `key` otherwise.
OutputFormat format_from_text(const std::string& text, const std::string& key, const std::string& source);

/// The checks of values that their types leave open (the table's integer ranges);
/// InputError naming `source` and the key. Both the command line and the JSON reader run it.
void validate_rig_options(const RigOptions& options, const std::string& source);

/// Options as JSON (stable keys and values; used for sidecars, configs, reports and batch stamps).
std::string rig_options_to_json(const RigOptions& options);
/// Overlays the keys present in a JSON object on `base`, then validate_rig_options. Unknown
/// keys or wrong types -> InputError naming `source`.
RigOptions rig_options_from_json(const std::string& json, const RigOptions& base, const std::string& source);

} // namespace autorig
