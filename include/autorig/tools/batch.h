#pragma once
// Batch rigging of many files for build pipelines: discovery, per-file options,
// incremental skips, sharding, parallel runs that survive bad files, reports.
#include "autorig/core/progress.h"
#include "autorig/pipeline/pipeline.h"
#include <atomic>
#include <functional>
#include <string>
#include <vector>

namespace autorig {

/// One input file and where its output goes.
struct BatchItem {
    std::string input;          ///< path as found
    std::string relative;       ///< path below its input root, used to mirror the tree
    std::string output;         ///< OUTDIR/relative with the output extension
    RigOptions options;         ///< effective options (defaults < config rules < sidecar)
    std::string options_source; ///< where the options came from ("defaults", config path, sidecar path)
    std::string error;          ///< a malformed sidecar: this file fails, the batch goes on
    std::string unsupported;    ///< a model format autorig does not read: skipped with this reason
};

struct BatchOptions {
    std::string output_dir;
    RigOptions defaults; ///< from the command line
    std::string config;  ///< config file mapping glob patterns to options, or empty
    std::string extension = ".glb";
    bool force = false;  ///< redo files that are up to date
    int shard_index = 1; ///< K of --shard K/N (1-based)
    int shard_count = 1; ///< N
    int jobs = 0;        ///< files in parallel, 0 = all cores
    /// A rig flagged for review (docs/review.md) counts as failed (exit code 3); its output is
    /// kept for the person who looks at it, and it is redone on the next run.
    bool strict = false;
};

/// Expands files, folders (recursive: the mesh extensions load_mesh reads, and the model
/// formats it does not, which run_batch reports as skipped with the reason) and glob patterns into a
/// sorted, duplicate-free list, applies the shard, per-file sidecars (`NAME.rig.json`
/// beside `NAME.ext`) and config rules. An input that matches nothing -> InputError.
/// Throws InputError for a malformed config (naming it); a malformed sidecar becomes
/// that item's `error`.
std::vector<BatchItem> plan_batch(const std::vector<std::string>& inputs, const BatchOptions& options);

enum class BatchStatus { Ok, Failed, Skipped, Cancelled };
const char* to_string(BatchStatus s);

struct BatchResult {
    BatchItem item;
    BatchStatus status = BatchStatus::Ok;
    int exit_code = 0; ///< the code `autorig rig` would have returned for this file
    std::string error; ///< one line, for Failed, and for a file Skipped as unreadable (its reason)
    double seconds = 0;
    RigStats stats;
};

/// Called from worker threads (serialized by the batch) after each file.
using BatchCallback = std::function<void(const BatchResult& result, std::size_t done, std::size_t total)>;

/// True when `item.output` exists, is newer than the input (and its sidecar/config),
/// and its stamp says it was made with the same options and tool version.
bool batch_up_to_date(const BatchItem& item);

/// Rigs every item, `options.jobs` at a time. One failing file never stops the rest.
/// When *cancel becomes true, running files are abandoned (no partial outputs) and
/// the rest are reported Cancelled. Results come back in plan order.
std::vector<BatchResult> run_batch(const std::vector<BatchItem>& items, const BatchOptions& options,
                                   const BatchCallback& on_done = {}, const std::atomic<bool>* cancel = nullptr);

/// True when the result is a rig a person should look at (its review flagged it).
inline bool needs_review(const BatchResult& r) { return r.stats.joints > 0 && r.stats.review.needed; }

/// The report as JSON (`{"version", "summary", "files": [...]}`) or CSV (one row per file).
std::string batch_report_json(const std::vector<BatchResult>& results, double wall_seconds);
std::string batch_report_csv(const std::vector<BatchResult>& results);

/// Merges JSON reports of shards into one (files concatenated and sorted by input,
/// summary recomputed). Throws InputError naming a report that is not one. A report given twice (the same path, or two
/// names of one file) is an InputError too.
std::string merge_batch_reports(const std::vector<std::string>& report_paths);

/// The results a JSON report (batch_report_json, merge_batch_reports) holds, so a merged
/// report can be written as CSV or as the HTML page too; *wall_seconds gets its summary's.
/// Throws InputError naming `source` for text that is not a batch report.
std::vector<BatchResult> batch_results_from_report(const std::string& json_text, const std::string& source,
                                                   double* wall_seconds = nullptr);

} // namespace autorig
