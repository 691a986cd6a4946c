#pragma once
// Shared pieces of the thin CLI: each src/cli/cmd_<name>.cpp adds one subcommand.
#include "autorig/core/progress.h"
#include "autorig/core/types.h"
#include "autorig/pipeline/pipeline.h"
#include <CLI/CLI.hpp>
#include <cstdio>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace autorig::cli {

/// `"template": {"name", "chosen": "detected"|"given", "confidence", "candidates": [{"name", "score"}]}`,
/// or null when no template was used (--joints, --skeleton auto).
inline nlohmann::json template_json(const TemplateReport& t) {
    if (t.name.empty()) return nullptr;
    nlohmann::json c = nlohmann::json::array();
    for (const TemplateCandidate& k : t.candidates) c.push_back({{"name", k.name}, {"score", k.score}});
    return {{"name", t.name},
            {"chosen", t.detected ? "detected" : "given"},
            {"confidence", t.confidence},
            {"candidates", c}};
}

/// `"review": {"needed", "score", "reasons": [{"code", "message", "severity"}]}` (docs/review.md).
inline nlohmann::json review_json(const Review& r) {
    nlohmann::json reasons = nlohmann::json::array();
    for (const ReviewReason& k : r.reasons)
        reasons.push_back({{"code", k.code}, {"message", k.message}, {"severity", k.severity}});
    return {{"needed", r.needed}, {"score", r.score}, {"reasons", reasons}, {"penalty_per_bone", r.penalty_per_bone}};
}

/// The one text line of a rig that needs a person to look at it: its most severe reason.
inline std::string review_line(const std::string& input, const Review& r) {
    char score[16];
    std::snprintf(score, sizeof score, "%.2f", r.score);
    std::string line = input + ": review needed (score " + score + "): " + r.reasons.front().message;
    if (r.reasons.size() > 1)
        line += " (and " + std::to_string(r.reasons.size() - 1) + " more reason" + (r.reasons.size() > 2 ? "s" : "") +
                "; --json lists them)";
    return line;
}

/// Exit code of a flagged rig under --strict (the rig error's code, docs/cli.md).
inline constexpr int kReviewExitCode = 3;

/// The help text of a mesh argument: the formats load_mesh reads.
inline constexpr const char* kMeshFileHelp =
    "Mesh file (.obj .gltf .glb .fbx .dae .zae .x .b3d .iqm .md5mesh .mdl .3ds .off .ply .stl)";

/// Flags every subcommand takes.
struct CommonFlags {
    bool json = false;  ///< print one JSON object on stdout instead of text
    bool quiet = false; ///< print nothing but errors
    int threads = 0;    ///< -j, 0 = all cores
    /// Every warning a Console of these flags saw, shared with main so that an error's
    /// --json object can carry the warnings given before it.
    std::shared_ptr<std::vector<std::string>> seen_warnings = std::make_shared<std::vector<std::string>>();
};

void add_common_flags(CLI::App* app, CommonFlags& flags);

/// A subcommand: its CLI11 app and what to run once it parsed. run returns the exit code
/// and may throw autorig::Error (mapped to its exit code by main, which prints the error's
/// --json object from `common` and `input`).
struct Command {
    CLI::App* app = nullptr;
    std::function<int()> run;
    const CommonFlags* common = nullptr; ///< the subcommand's --json, -q, -j
    std::function<std::string()> input;  ///< the file it works on, "" for none or several
};

/// The fields every subcommand's --json object starts with (docs/cli.md): `version`,
/// `input` (null when "": none, or several), `outputs`, `warnings`, `errors` (empty).
/// Each subcommand adds its own fields beside them.
nlohmann::json json_report(const std::string& input, const std::vector<std::string>& outputs,
                           const std::vector<std::string>& warnings);

/// One entry of `errors`: {"message", "exit_code", "kind"}; kind names the exit code's
/// class (usage, input, rig, output, cancelled) unless given (internal, out_of_memory).
nlohmann::json json_error(const std::string& message, int exit_code, const char* kind = nullptr);

/// Progress to stderr: a bar per stage on a TTY, nothing when quiet or json.
/// Warnings are printed (unless quiet) and collected into `warnings`.
class Console {
public:
    explicit Console(const CommonFlags& flags);
    ~Console();
    Progress* progress() { return &progress_; }
    const std::vector<std::string>& warnings() const { return warnings_; }
    void info(const std::string& line) const; ///< a plain line to stderr unless quiet/json
    void finish_bar();
    int threads() const { return flags_.threads; } ///< -j
    /// SIGINT and SIGTERM cancel the work at its next check (exit 130, nothing half-written);
    /// a second one ends the program at once. For subcommands whose stages poll Progress::cancel.
    void cancel_on_interrupt();

private:
    CommonFlags flags_;
    bool tty_ = false;
    bool bar_open_ = false;
    std::string stage_;
    Progress progress_;
    std::vector<std::string> warnings_;
};

/// Prints j on stdout (2-space indent).
void print_json(const nlohmann::json& j);

/// {"joint": [x, y, z], ...} of a skeleton's joints.
nlohmann::json positions_json(const Skeleton& skeleton);
/// Adds "times" (per stage), "total_seconds" and "warnings" to a --json report.
void add_report_tail(nlohmann::json& j, const StageTimes& times, const Console& console);

// One registration function per subcommand (defined in cmd_<name>.cpp).
Command add_info_command(CLI::App& app);
Command add_embed_command(CLI::App& app);
Command add_from_animation_command(CLI::App& app);
Command add_rig_command(CLI::App& app);
Command add_batch_command(CLI::App& app);
Command add_report_command(CLI::App& app);
Command add_preview_command(CLI::App& app);
Command add_skeletonize_command(CLI::App& app);
Command add_learn_command(CLI::App& app);
Command add_eval_command(CLI::App& app);
Command add_example_command(CLI::App& app);

} // namespace autorig::cli
