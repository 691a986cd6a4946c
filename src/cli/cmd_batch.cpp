// autorig batch INPUT... -o OUTDIR: rig many files; autorig report merge: join shard reports.
#include "cli_common.h"
#include "rig_flags.h"

#include "autorig/core/errors.h"
#include "autorig/core/file_util.h"
#include "autorig/tools/batch.h"
#include "autorig/tools/batch_report_html.h"

#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <unistd.h>

namespace fs = std::filesystem;

namespace autorig::cli {

namespace {

std::atomic<bool> g_interrupted{false};

extern "C" void on_signal(int) { g_interrupted.store(true); }

std::string ends_lower(const std::string& s) {
    std::string e = fs::path(s).extension().string();
    for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return e;
}

// "ok", "ok, 2 warnings", "review, 1 warning": a file's word in its text line.
std::string status_word(const BatchResult& r) {
    std::string what = r.status == BatchStatus::Ok && needs_review(r) ? "review" : to_string(r.status);
    const std::size_t n = r.stats.warnings.size();
    if (n) what += ", " + std::to_string(n) + " warning" + (n == 1 ? "" : "s");
    return what;
}

std::string format_eta(double s) {
    if (!(s >= 0) || s > 1e7) return "--:--";
    const int t = static_cast<int>(s + 0.5);
    char buf[32];
    if (t >= 3600)
        std::snprintf(buf, sizeof buf, "%d:%02d:%02d", t / 3600, t / 60 % 60, t % 60);
    else
        std::snprintf(buf, sizeof buf, "%02d:%02d", t / 60, t % 60);
    return buf;
}

} // namespace

Command add_batch_command(CLI::App& app) {
    struct Opts {
        std::vector<std::string> inputs;
        std::string output_dir, config, report, shard;
        bool force = false, dump_config = false, gltf_text = false, strict = false;
        RigFlags rig;
        CommonFlags common;
    };
    auto opts = std::make_shared<Opts>();
    CLI::App* sub =
        app.add_subcommand("batch", "Rig files, folders and glob patterns into OUTDIR, mirroring the input tree");
    sub->add_option("inputs", opts->inputs, "Mesh files, folders (recursive) or glob patterns (quote them)")
        ->required();
    sub->add_option("-o,--output", opts->output_dir, "Output folder")->required();
    sub->add_option("--config", opts->config, "JSON file mapping glob patterns to options (docs/batch.md)");
    sub->add_option("--report", opts->report,
                    "Write a report: FILE.json, FILE.csv or FILE.html (page with thumbnails)");
    sub->add_flag("--force", opts->force, "Redo files whose output is up to date");
    sub->add_flag("--strict", opts->strict,
                  "Count a rig that needs a person to look at it as failed (its file is kept; docs/review.md)");
    sub->add_option("--shard", opts->shard, "K/N: take every N-th file starting at the K-th (1-based)");
    sub->add_flag("--dump-config", opts->dump_config, "Print the effective options of each file and exit");
    sub->add_flag("--gltf", opts->gltf_text, "Write .gltf (JSON) instead of .glb");
    add_rig_flags(sub, opts->rig, /*batch=*/true);
    add_common_flags(sub, opts->common);

    Command cmd;
    cmd.app = sub;
    cmd.common = &opts->common;
    cmd.input = [opts] { return opts->inputs.size() == 1 ? opts->inputs.front() : std::string(); };
    cmd.run = [opts]() -> int {
        // -o names the folder of rigged files; a report's name there is a report meant for --report.
        const std::string oe = ends_lower(opts->output_dir);
        if ((oe == ".html" || oe == ".htm" || oe == ".json" || oe == ".csv") && !fs::is_directory(opts->output_dir))
            throw InputError("-o " + opts->output_dir +
                             ": batch writes its rigged files into the folder -o names; write a report with --report " +
                             opts->output_dir);
        BatchOptions bo;
        bo.output_dir = opts->output_dir;
        bo.defaults = rig_options_from_flags(opts->rig);
        bo.config = opts->config;
        bo.force = opts->force;
        bo.strict = opts->strict;
        bo.jobs = opts->common.threads;
        bo.extension = opts->gltf_text ? ".gltf" : ".glb";
        if (!opts->shard.empty()) {
            int k = 0, n = 0;
            char tail = 0;
            if (std::sscanf(opts->shard.c_str(), "%d/%d%c", &k, &n, &tail) != 2)
                throw InputError("--shard '" + opts->shard + "': expected K/N, e.g. 2/8");
            bo.shard_index = k;
            bo.shard_count = n;
        }
        if (!opts->report.empty()) {
            const std::string e = ends_lower(opts->report);
            if (e != ".json" && e != ".csv" && e != ".html")
                throw InputError("--report '" + opts->report + "': must end in .json, .csv or .html");
            // Checked before the work: a report that cannot be written after hours of rigging
            // would leave no record of them.
            check_output_writable(opts->report);
        }
        const std::vector<BatchItem> items = plan_batch(opts->inputs, bo);
        if (opts->dump_config) {
            nlohmann::json all = nlohmann::json::array();
            for (const auto& it : items)
                all.push_back({{"input", it.input},
                               {"output", it.output},
                               {"source", it.options_source},
                               {"options", nlohmann::json::parse(rig_options_to_json(it.options))}});
            print_json(all);
            return 0;
        }
        std::error_code ec;
        fs::create_directories(bo.output_dir, ec);
        if (ec || !fs::is_directory(bo.output_dir))
            throw OutputError(bo.output_dir + ": cannot create the output folder" + (ec ? ": " + ec.message() : ""));

        struct sigaction sa {};
        sa.sa_handler = on_signal;
        sigemptyset(&sa.sa_mask);
        sigaction(SIGINT, &sa, nullptr);
        sigaction(SIGTERM, &sa, nullptr);

        const bool tty = ::isatty(STDERR_FILENO) != 0;
        const bool quiet = opts->common.quiet;
        const bool json_lines = opts->common.json;
        std::size_t ok = 0, failed = 0, skipped = 0, review = 0;
        const auto start = std::chrono::steady_clock::now();
        auto on_done = [&](const BatchResult& r, std::size_t done, std::size_t total) {
            review += r.status == BatchStatus::Ok && needs_review(r);
            if (r.status == BatchStatus::Ok)
                ++ok;
            else if (r.status == BatchStatus::Failed)
                ++failed;
            else if (r.status == BatchStatus::Skipped)
                ++skipped;
            if (json_lines) {
                nlohmann::json j{{"event", "file"},
                                 {"input", r.item.input},
                                 {"status", to_string(r.status)},
                                 {"error", r.error},
                                 {"seconds", r.seconds},
                                 {"done", done},
                                 {"total", total},
                                 {"output", r.item.output},
                                 {"review", needs_review(r)},
                                 {"warnings", r.stats.warnings}};
                std::printf("%s\n", j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
                std::fflush(stdout);
                return;
            }
            if (r.status == BatchStatus::Failed)
                std::fprintf(stderr, "%sfailed: %s\n", tty && !quiet ? "\r\033[K" : "", r.error.c_str());
            else if (r.status == BatchStatus::Skipped && !r.error.empty())
                std::fprintf(stderr, "%sskipped: %s\n", tty && !quiet ? "\r\033[K" : "", r.error.c_str());
            if (quiet) return;
            const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            const double eta = done ? elapsed / static_cast<double>(done) * static_cast<double>(total - done) : -1;
            if (tty) {
                const int width = 28;
                const int filled = total ? static_cast<int>(width * done / total) : width;
                std::fprintf(stderr, "\r\033[K[%s%s] %zu/%zu  ok %zu  failed %zu  skipped %zu  ETA %s",
                             std::string(static_cast<std::size_t>(filled), '#').c_str(),
                             std::string(static_cast<std::size_t>(width - filled), ' ').c_str(), done, total, ok,
                             failed, skipped, format_eta(eta).c_str());
                if (done == total) std::fputc('\n', stderr);
            } else if (r.status != BatchStatus::Failed && r.error.empty()) {
                std::fprintf(stderr, "[%zu/%zu] %s %s (%.2f s)\n", done, total, status_word(r).c_str(),
                             r.item.input.c_str(), r.seconds);
                if (r.status == BatchStatus::Ok && needs_review(r))
                    std::fprintf(stderr, "  %s\n", r.stats.review.reasons.front().message.c_str());
                // A skipped file's warnings are its last run's, already shown then.
                if (r.status == BatchStatus::Ok)
                    for (const std::string& w : r.stats.warnings) std::fprintf(stderr, "  warning: %s\n", w.c_str());
            }
            std::fflush(stderr);
        };
        const std::vector<BatchResult> results = run_batch(items, bo, on_done, &g_interrupted);
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (tty && !quiet && !json_lines && g_interrupted.load()) std::fputc('\n', stderr);
        std::size_t cancelled = 0;
        for (const auto& r : results) cancelled += r.status == BatchStatus::Cancelled;
        if (!opts->report.empty()) {
            const std::string e = ends_lower(opts->report);
            std::string text;
            if (e == ".csv") {
                text = batch_report_csv(results);
            } else if (e == ".html") {
                BatchReportHtmlOptions ho;
                ho.threads = opts->common.threads;
                text = batch_report_html(results, wall, "", ho);
            } else {
                text = batch_report_json(results, wall);
            }
            write_file_atomically(opts->report, text);
        }
        if (json_lines) {
            // The common fields (docs/cli.md): every file's output, warnings and errors.
            std::vector<std::string> outputs, warnings;
            for (const auto& r : results)
                if (r.status == BatchStatus::Ok) outputs.push_back(r.item.output);
            if (!opts->report.empty()) outputs.push_back(opts->report);
            for (const auto& r : results)
                for (const std::string& w : r.stats.warnings) // most name their file already
                    warnings.push_back(w.rfind(r.item.input + ": ", 0) == 0 ? w : r.item.input + ": " + w);
            nlohmann::json j =
                json_report(opts->inputs.size() == 1 ? opts->inputs.front() : std::string(), outputs, warnings);
            j["inputs"] = opts->inputs;
            for (const auto& r : results)
                if (r.status == BatchStatus::Failed) j["errors"].push_back(json_error(r.error, r.exit_code));
            j.update({{"event", "summary"},
                      {"files", results.size()},
                      {"ok", ok},
                      {"failed", failed},
                      {"skipped", skipped},
                      {"cancelled", cancelled},
                      {"review", review},
                      {"wall_seconds", wall}});
            std::printf("%s\n", j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
        } else if (!quiet) {
            std::fprintf(stderr, "%zu files: %zu ok (%zu to review), %zu failed, %zu skipped%s in %.1f s\n",
                         results.size(), ok, review, failed, skipped,
                         cancelled ? (", " + std::to_string(cancelled) + " cancelled").c_str() : "", wall);
        }
        if (g_interrupted.load()) return 130;
        return failed > 0 ? 3 : 0;
    };
    return cmd;
}

Command add_report_command(CLI::App& app) {
    struct Opts {
        std::vector<std::string> reports;
        std::string output;
        CommonFlags common;
    };
    auto opts = std::make_shared<Opts>();
    CLI::App* sub = app.add_subcommand("report", "Work with batch reports");
    sub->require_subcommand(1);
    CLI::App* merge = sub->add_subcommand("merge", "Merge the JSON reports of batch shards into one");
    merge->add_option("reports", opts->reports, "Shard reports (JSON)")->required();
    merge->add_option("-o,--output", opts->output,
                      "Merged report: FILE.json, FILE.csv or FILE.html (page with thumbnails); JSON on stdout when "
                      "absent");
    add_common_flags(merge, opts->common);
    Command cmd;
    cmd.app = sub;
    cmd.common = &opts->common;
    cmd.run = [opts]() -> int {
        const std::string e = ends_lower(opts->output);
        if (!opts->output.empty() && e != ".json" && e != ".csv" && e != ".html")
            throw InputError("-o " + opts->output + ": a merged report is .json, .csv or .html");
        const std::string merged = merge_batch_reports(opts->reports);
        std::string text = merged;
        if (e == ".csv" || e == ".html") {
            double wall = 0;
            const std::vector<BatchResult> results = batch_results_from_report(merged, "merged report", &wall);
            if (e == ".csv") {
                text = batch_report_csv(results);
            } else {
                text = batch_report_html(results, wall);
            }
        }
        if (!opts->output.empty()) write_file_atomically(opts->output, text);
        if (opts->common.json) {
            // The common fields and the merged summary; without -o, the merged report too.
            const nlohmann::json m = nlohmann::json::parse(merged);
            nlohmann::json j = json_report(
                "", opts->output.empty() ? std::vector<std::string>{} : std::vector<std::string>{opts->output}, {});
            j["inputs"] = opts->reports;
            j["summary"] = m["summary"];
            if (opts->output.empty()) j["report"] = m;
            print_json(j);
        } else if (opts->output.empty()) {
            std::fwrite(text.data(), 1, text.size(), stdout);
        }
        return 0;
    };
    return cmd;
}

} // namespace autorig::cli
