// autorig learn EXAMPLE... -o penalty.json: the nine embedding penalty weights that best
// separate good from bad embeddings of rigged examples (docs/learning.md).
#include "cli_common.h"

#include "autorig/core/errors.h"
#include "autorig/core/file_util.h"
#include "autorig/pipeline/rig_options.h"
#include "autorig/tools/learn.h"

#include <cmath>
#include <cstdio>
#include <filesystem>

namespace fs = std::filesystem;

namespace autorig::cli {

Command add_learn_command(CLI::App& app) {
    struct Opts {
        std::vector<std::string> examples;
        std::string output, skeleton = "human", up = "auto", forward = "auto";
        int restarts = LearnOptions{}.restarts;
        std::uint64_t seed = LearnOptions{}.seed;
        int rounds = LearnRunOptions{}.rounds;
        int searches = CollectOptions{}.random_searches;
        std::string margin = "best";
        bool force = false;
        CommonFlags common;
    };
    auto opts = std::make_shared<Opts>();
    CLI::App* sub = app.add_subcommand("learn", "Learn embedding penalty weights from rigged examples");
    sub->add_option("examples", opts->examples,
                    "Examples: NAME.obj with NAME.joints.json + NAME.map.json beside it, or a rigged .glb/.gltf")
        ->required();
    sub->add_option("-o,--output", opts->output, "Penalty-weights file to write (JSON)")->required();
    sub->add_option("--skeleton,-s", opts->skeleton, "Template for examples whose map.json names none (glTF examples)")
        ->capture_default_str();
    sub->add_option("--restarts", opts->restarts, "Random starts of the downhill simplex")
        ->check(CLI::Range(1, 10000))
        ->capture_default_str();
    sub->add_option("--seed", opts->seed, "Random seed (same seed, same weights)")->capture_default_str();
    sub->add_option("--rounds", opts->rounds, "Learning rounds (hard negatives mined between them)")
        ->check(CLI::Range(1, 20))
        ->capture_default_str();
    sub->add_option("--searches", opts->searches, "A* searches under random weights per example")
        ->check(CLI::Range(0, 1000))
        ->capture_default_str();
    sub->add_option("--margin", opts->margin, "Margin against the best good embedding, or the worst (Pinocchio's)")
        ->check(CLI::IsMember({"best", "worst"}))
        ->capture_default_str();
    sub->add_flag("--force", opts->force,
                  "Write the learned weights even when they cannot separate good from bad embeddings");
    sub->add_option("--up", opts->up, "Up axis of the examples: auto|x|y|z|-x|-y|-z")->capture_default_str();
    sub->add_option("--forward", opts->forward, "Facing direction of the examples: auto|x|y|z|-x|-y|-z")
        ->capture_default_str();
    add_common_flags(sub, opts->common);

    Command cmd;
    cmd.app = sub;
    cmd.common = &opts->common;
    cmd.input = [opts] { return std::string(); };
    cmd.run = [opts]() -> int {
        Console console(opts->common);
        // Neither an example nor the reference files beside it (NAME.joints.json, ...).
        for (const std::string& e : opts->examples) {
            check_output_not_input(e, opts->output);
            const std::string stem = (fs::path(e).parent_path() / fs::path(e).stem()).string();
            for (const char* side : {".joints.json", ".map.json", ".weights.json"})
                if (fs::exists(stem + side)) check_output_not_input(stem + side, opts->output);
        }
        check_output_writable(opts->output);
        StageTimes times;
        ExampleOptions eo;
        eo.up = axis_from_text(opts->up);
        eo.forward = axis_from_text(opts->forward);
        eo.skeleton = opts->skeleton;
        eo.threads = opts->common.threads;
        std::vector<std::unique_ptr<PreparedExample>> prepared;
        {
            ScopedTimer t(&times, "prepare");
            for (const std::string& e : opts->examples) {
                console.info("example " + e);
                prepared.push_back(prepare_example(e, eo, console.progress()));
            }
        }
        std::vector<const PreparedExample*> ptrs;
        for (const auto& p : prepared) ptrs.push_back(p.get());
        LearnRunOptions lo;
        lo.learn.restarts = opts->restarts;
        lo.learn.seed = opts->seed;
        lo.learn.worst_good = opts->margin == "worst";
        lo.rounds = opts->rounds;
        lo.collect.random_searches = opts->searches;
        lo.collect.threads = opts->common.threads;
        LearnRun run;
        {
            ScopedTimer t(&times, "learn");
            run = learn_from_examples(ptrs, lo, console.progress());
        }
        console.finish_bar();
        if (learn_cannot_separate(run)) {
            char b[96];
            std::snprintf(b, sizeof b, "margin %.4f", run.result.margin);
            if (opts->force) {
                log_warning(console.progress(), opts->output +
                                                    ": the examples cannot separate good from bad embeddings (" + b +
                                                    "); writing the learned weights anyway (--force)");
            } else {
                log_warning(console.progress(),
                            opts->output + ": the examples cannot separate good from bad embeddings (" + b +
                                "); writing the built-in weights instead (more or other examples help; --force "
                                "writes the learned ones)");
                keep_default_weights(run);
            }
        }
        {
            ScopedTimer t(&times, "write");
            write_file_atomically(opts->output, learn_run_to_json(run));
        }
        if (opts->common.json) {
            nlohmann::json j = json_report("", {opts->output}, console.warnings());
            j["inputs"] = opts->examples;
            j.update(nlohmann::json::parse(learn_run_to_json(run)));
            j["version"] = AUTORIG_VERSION;
            nlohmann::json tj = nlohmann::json::object();
            for (const auto& e : times.entries) tj[e.first] = e.second;
            j["times"] = tj;
            j["total_seconds"] = times.total();
            print_json(j);
        } else if (!opts->common.quiet) {
            std::printf("%-16s %6s %6s %10s %10s %10s %10s\n", "example", "good", "bad", "margin", "default", "error",
                        "default");
            for (const ExampleDiagnostics& d : run.diagnostics)
                std::printf("%-16s %6d %6d %10.4f %10.4f %10.4f %10.4f\n", d.name.c_str(), d.good, d.bad, d.margin,
                            d.default_margin, d.learned_error, d.default_error);
            std::printf("weights:");
            for (int k = 0; k < kPenaltyTermCount; ++k)
                std::printf(" %s=%.4g", penalty_term_names()[k], run.weights[k]);
            std::printf("\nmargin %.4f (defaults %.4f), %d round(s), %.1f s -> %s\n", run.result.margin,
                        run.result.default_margin, run.rounds, times.total(), opts->output.c_str());
        }
        return 0;
    };
    return cmd;
}

} // namespace autorig::cli
