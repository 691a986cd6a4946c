#include "autorig/tools/batch.h"

#include "autorig/core/errors.h"
#include "autorig/core/file_util.h"
#include "autorig/core/parallel.h"
#include "autorig/io/mesh_io.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <utility>

namespace fs = std::filesystem;
using nlohmann::json;

namespace autorig {

const char* to_string(BatchStatus s) {
    switch (s) {
    case BatchStatus::Ok:
        return "ok";
    case BatchStatus::Failed:
        return "failed";
    case BatchStatus::Skipped:
        return "skipped";
    case BatchStatus::Cancelled:
        return "cancelled";
    }
    return "?";
}

namespace {

bool has_wildcard(const std::string& s) { return s.find_first_of("*?[") != std::string::npos; }

// Glob matching on '/'-separated paths: '*' and '?' stay within one path element,
// '**' crosses elements, '[...]' is a character class ('!' or '^' negates).
bool glob_match(const char* p, const char* s) {
    while (*p) {
        if (p[0] == '*' && p[1] == '*') {
            p += 2;
            if (*p == '/') ++p; // "**/" also matches zero folders
            for (const char* t = s;; ++t) {
                if (glob_match(p, t)) return true;
                if (!*t) return false;
            }
        }
        if (*p == '*') {
            ++p;
            for (const char* t = s;; ++t) {
                if (glob_match(p, t)) return true;
                if (!*t || *t == '/') return false;
            }
        }
        if (!*s) return false;
        if (*p == '?') {
            if (*s == '/') return false;
        } else if (*p == '[') {
            const char* q = p + 1;
            const bool negate = *q == '!' || *q == '^';
            if (negate) ++q;
            bool hit = false;
            const char* start = q;
            while (*q && (*q != ']' || q == start)) {
                if (q[1] == '-' && q[2] && q[2] != ']') {
                    if (*s >= q[0] && *s <= q[2]) hit = true;
                    q += 3;
                } else {
                    if (*s == *q) hit = true;
                    ++q;
                }
            }
            if (!*q) return false; // unterminated class
            if (hit == negate) return false;
            p = q;
        } else if (*p != *s) {
            return false;
        }
        ++p;
        ++s;
    }
    return !*s;
}

std::string generic(const fs::path& p) { return p.lexically_normal().generic_string(); }

bool is_mesh_file(const fs::path& p) {
    std::string e = p.extension().string();
    if (e.empty()) return false;
    e.erase(0, 1);
    std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    const auto& exts = mesh_extensions();
    return std::find(exts.begin(), exts.end(), e) != exts.end();
}

// Scene and model formats of authoring tools and engines that autorig does not read: a
// folder walk lists them as skipped, with the reason, instead of passing over them.
std::string unsupported_reason(const fs::path& p) {
    std::string e = p.extension().string();
    if (e.empty()) return {};
    e.erase(0, 1);
    std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    static const std::vector<std::string> known{
        "blend", "max",  "ma",   "mb",      "c4d", "lwo", "lws", "lxo", "ms3d", "ase", "ac",   "3mf",  "amf",
        "usd",   "usda", "usdc", "usdz",    "abc", "dxf", "ifc", "smd", "md2",  "md3", "x3d",  "wrl",  "vrml",
        "cob",   "ogex", "irr",  "irrmesh", "hmp", "nff", "sib", "vrm", "pmx",  "pmd", "mesh", "step", "stp"};
    if (std::find(known.begin(), known.end(), e) == known.end()) return {};
    return "." + e + " files are not read (export the character as glTF, FBX or OBJ)";
}

struct Found {
    std::string input, relative;
    std::string unsupported; ///< why the file is skipped, for a model format autorig does not read
};

void walk(const fs::path& root, std::vector<Found>& out, const std::function<bool(const std::string&)>& accept) {
    std::error_code ec;
    std::vector<fs::path> files;
    for (fs::recursive_directory_iterator it(root, fs::directory_options::skip_permission_denied, ec), end; it != end;
         it.increment(ec)) {
        if (ec) break;
        // Not only regular files: a device or FIFO with a mesh's name is listed, and fails as
        // not a regular file, rather than vanishing from the report.
        if (!it->is_directory(ec)) files.push_back(it->path());
    }
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
        const std::string rel = generic(f.lexically_relative(root));
        if (accept(rel)) out.push_back({generic(f), rel, is_mesh_file(f) ? std::string() : unsupported_reason(f)});
    }
}

json options_json(const RigOptions& o) { return json::parse(rig_options_to_json(o)); }

json result_json(const BatchResult& r);
BatchResult result_from_json(const json& f, const std::string& source);

std::string stamp_path(const BatchItem& item, const std::string& output_dir) {
    return generic(fs::path(output_dir) / ".autorig" / "stamps" / (item.relative + ".json"));
}

// The file's last result (result_json), kept beside its stamp so that a rerun that skips
// it reports what the rig was rather than an empty row.
std::string last_result_path(const BatchItem& item, const std::string& output_dir) {
    return generic(fs::path(output_dir) / ".autorig" / "results" / (item.relative + ".json"));
}

// The stats of the last result of a file skipped as up to date; empty when there is none
// (a stamp written before results were kept) or it cannot be read.
RigStats last_stats(const BatchItem& item, const std::string& output_dir) {
    try {
        const std::string path = last_result_path(item, output_dir);
        std::error_code ec;
        if (!fs::exists(path, ec)) return {};
        return result_from_json(json::parse(read_file(path, 16u << 20)), path).stats;
    } catch (const std::exception&) {
        return {};
    }
}

std::string output_dir_of(const BatchItem& item) {
    // relative path = the tail of output; strip it to get OUTDIR
    fs::path out(item.output);
    fs::path rel(item.relative);
    for (auto it = rel.begin(); it != rel.end(); ++it) out = out.parent_path();
    return out.string();
}

// FNV-1a of the file, as hex: enough to notice that a file the options name has changed.
std::string content_hash(const std::string& path) {
    std::uint64_t h = 0;
    try {
        h = fnv1a64(read_file(path, std::size_t(1) << 30));
    } catch (const Error&) {
        return "unreadable";
    }
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
    return buf;
}

std::string stamp_text(const BatchItem& item) {
    json j;
    j["version"] = AUTORIG_VERSION;
    j["options"] = options_json(item.options);
    // The files the options name, by content: editing one re-rigs (paths alone would not).
    const RigOptions& o = item.options;
    json files = json::object();
    std::error_code ec;
    if (!o.skeleton.empty() && fs::is_regular_file(o.skeleton, ec)) files["skeleton"] = content_hash(o.skeleton);
    for (const auto& [name, path] : {std::pair<const char*, const std::string&>{"joints", o.joints},
                                     {"reuse", o.reuse},
                                     {"motion", o.motion},
                                     {"joint_map", o.joint_map},
                                     {"penalty_weights", o.penalty_weights}})
        if (!path.empty() && !(path == "input" && std::string(name) == "joints")) files[name] = content_hash(path);
    j["files"] = files;
    return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

} // namespace

std::vector<BatchItem> plan_batch(const std::vector<std::string>& inputs, const BatchOptions& options) {
    if (options.shard_count < 1 || options.shard_index < 1 || options.shard_index > options.shard_count)
        throw InputError("--shard " + std::to_string(options.shard_index) + "/" + std::to_string(options.shard_count) +
                         ": K must be between 1 and N");
    std::vector<Found> found;
    for (const auto& in : inputs) {
        const std::size_t before = found.size();
        std::error_code ec;
        if (!has_wildcard(in) || fs::exists(in, ec)) {
            if (fs::is_directory(in, ec)) {
                walk(in, found,
                     [](const std::string& rel) { return is_mesh_file(rel) || !unsupported_reason(rel).empty(); });
            } else if (fs::exists(in, ec)) {
                found.push_back({generic(in), fs::path(in).filename().string(), {}});
            } else {
                throw InputError(in + ": no such file or folder");
            }
        } else {
            // Glob: walk from the longest wildcard-free folder prefix.
            const fs::path pat = fs::path(in).lexically_normal();
            fs::path root;
            fs::path rest;
            bool wild = false;
            for (const auto& part : pat) {
                if (!wild && !has_wildcard(part.string()))
                    root /= part;
                else {
                    wild = true;
                    rest /= part;
                }
            }
            if (root.empty()) root = ".";
            const std::string rest_pattern = rest.generic_string();
            if (fs::is_directory(root, ec))
                walk(root, found,
                     [&](const std::string& rel) { return glob_match(rest_pattern.c_str(), rel.c_str()); });
        }
        if (found.size() == before) throw InputError(in + ": matches no mesh file");
    }
    // Sorted and duplicate-free by input path, so shards and reruns see one order.
    std::sort(found.begin(), found.end(), [](const Found& a, const Found& b) { return a.input < b.input; });
    found.erase(
        std::unique(found.begin(), found.end(), [](const Found& a, const Found& b) { return a.input == b.input; }),
        found.end());

    // Config: {"rules": [{"match": "GLOB", "options": {...}}, ...]}, later rules win.
    std::vector<std::pair<std::string, std::string>> rules; // pattern, options json
    if (!options.config.empty()) {
        const std::string text = read_file(options.config, 16u << 20);
        json cfg;
        try {
            cfg = json::parse(text);
        } catch (const std::exception& e) {
            throw InputError(json_error_message(options.config, e.what()));
        }
        if (!cfg.is_object() || !cfg.contains("rules") || !cfg["rules"].is_array())
            throw InputError(options.config + ": expected an object with a \"rules\" array");
        for (const auto& r : cfg["rules"]) {
            if (!r.is_object() || !r.contains("match") || !r["match"].is_string() || !r.contains("options") ||
                !r["options"].is_object())
                throw InputError(options.config + ": each rule needs \"match\" (a glob) and \"options\" (an object)");
            // validate now so a typo fails the whole batch before any work
            (void)rig_options_from_json(r["options"].dump(), options.defaults, options.config);
            rules.emplace_back(r["match"].get<std::string>(), r["options"].dump());
        }
    }

    std::vector<BatchItem> items;
    for (std::size_t i = 0; i < found.size(); ++i) {
        if (static_cast<int>(i % static_cast<std::size_t>(options.shard_count)) != options.shard_index - 1) continue;
        BatchItem item;
        item.input = found[i].input;
        item.relative = found[i].relative;
        item.unsupported = found[i].unsupported;
        fs::path out = fs::path(options.output_dir) / item.relative;
        out.replace_extension(options.extension);
        item.output = generic(out);
        item.options = options.defaults;
        item.options_source = "defaults";
        const std::string name = fs::path(item.relative).filename().string();
        for (const auto& [pattern, opts] : rules) {
            if (glob_match(pattern.c_str(), item.relative.c_str()) || glob_match(pattern.c_str(), name.c_str()) ||
                glob_match(pattern.c_str(), item.input.c_str())) {
                item.options = rig_options_from_json(opts, item.options, options.config);
                item.options_source = options.config;
            }
        }
        fs::path sidecar = fs::path(item.input);
        sidecar.replace_extension(".rig.json");
        std::error_code ec;
        if (fs::exists(sidecar, ec)) {
            try {
                item.options =
                    rig_options_from_json(read_file(sidecar.string(), 1u << 20), item.options, sidecar.string());
            } catch (const InputError& e) {
                item.error = e.what();
            }
            item.options_source = generic(sidecar);
        }
        items.push_back(std::move(item));
    }
    return items;
}

bool batch_up_to_date(const BatchItem& item) {
    std::error_code ec;
    if (!fs::exists(item.output, ec)) return false;
    const auto t_out = fs::last_write_time(item.output, ec);
    if (ec) return false;
    const auto t_in = fs::last_write_time(item.input, ec);
    if (ec || t_out < t_in) return false;
    const std::string stamp = stamp_path(item, output_dir_of(item));
    if (!fs::exists(stamp, ec)) return false;
    try {
        return read_file(stamp, 1u << 20) == stamp_text(item);
    } catch (const Error&) {
        return false;
    }
}

std::vector<BatchResult> run_batch(const std::vector<BatchItem>& items, const BatchOptions& options,
                                   const BatchCallback& on_done, const std::atomic<bool>* cancel) {
    std::vector<BatchResult> results(items.size());
    // -j is the total thread budget: that many files at once, and any threads left over
    // (fewer files than -j) go to the stages inside each file. -j1 is fully serial.
    const int total = resolve_threads(options.jobs);
    const int jobs = std::max(1, std::min<int>(total, static_cast<int>(std::max<std::size_t>(1, items.size()))));
    const int inner = std::max(1, total / jobs); // outputs do not depend on it
    std::mutex mutex;
    std::size_t done = 0;
    // Largest inputs first, so no big file starts last and runs alone (results stay in plan order).
    std::vector<std::size_t> order(items.size());
    std::vector<std::uintmax_t> size(items.size(), 0);
    for (std::size_t i = 0; i < items.size(); ++i) {
        order[i] = i;
        std::error_code ec;
        size[i] = fs::file_size(items[i].input, ec);
        if (ec) size[i] = 0;
    }
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return size[a] > size[b]; });
    parallel_for(items.size(), jobs, [&](std::size_t k) {
        const std::size_t i = order[k];
        BatchResult& r = results[i];
        r.item = items[i];
        const auto start = std::chrono::steady_clock::now();
        if (cancel && cancel->load()) {
            r.status = BatchStatus::Cancelled;
            r.exit_code = 130;
        } else if (!items[i].unsupported.empty()) {
            r.status = BatchStatus::Skipped;
            r.exit_code = 2;
            r.error = items[i].input + ": " + items[i].unsupported;
            r.item.output.clear();
        } else if (!items[i].error.empty()) {
            r.status = BatchStatus::Failed;
            r.exit_code = 2;
            r.error = items[i].error;
        } else if (!options.force && batch_up_to_date(items[i])) {
            r.status = BatchStatus::Skipped;
            r.stats = last_stats(items[i], options.output_dir);
        } else {
            Progress progress;
            progress.cancel = cancel;
            progress.on_log = [&r](LogLevel level, const std::string& msg) {
                if (level == LogLevel::Warning) r.stats.warnings.push_back(msg);
            };
            RigOptions o = items[i].options;
            o.threads = inner;
            try {
                std::error_code ec;
                fs::create_directories(fs::path(items[i].output).parent_path(), ec);
                if (ec) throw OutputError(items[i].output + ": cannot create folder: " + ec.message());
                const auto warnings = std::move(r.stats.warnings);
                r.stats = rig_file(items[i].input, items[i].output, o, &progress);
                r.stats.warnings.insert(r.stats.warnings.begin(), warnings.begin(), warnings.end());
                if (options.strict && r.stats.review.needed) {
                    // No stamp: the next run rigs it again rather than skipping it as done.
                    r.status = BatchStatus::Failed;
                    r.exit_code = 3;
                    r.error = items[i].input + ": review needed (--strict): " + r.stats.review.reasons.front().message;
                } else {
                    r.status = BatchStatus::Ok;
                    const std::string last = last_result_path(items[i], options.output_dir);
                    fs::create_directories(fs::path(last).parent_path(), ec);
                    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
                    write_file_atomically(last,
                                          result_json(r).dump(2, ' ', false, json::error_handler_t::replace) + "\n");
                    const std::string stamp = stamp_path(items[i], options.output_dir);
                    fs::create_directories(fs::path(stamp).parent_path(), ec);
                    write_file_atomically(stamp, stamp_text(items[i]));
                }
            } catch (const Cancelled&) {
                r.status = BatchStatus::Cancelled;
                r.exit_code = 130;
            } catch (const Error& e) {
                r.status = BatchStatus::Failed;
                r.exit_code = e.exit_code();
                r.error = e.what();
            } catch (const std::bad_alloc&) {
                r.status = BatchStatus::Failed;
                r.exit_code = 3;
                r.error = items[i].input + ": out of memory";
            } catch (const std::exception& e) {
                r.status = BatchStatus::Failed;
                r.exit_code = 3;
                r.error = items[i].input + ": " + e.what();
            }
        }
        r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::lock_guard<std::mutex> lock(mutex);
        ++done;
        if (on_done) on_done(r, done, items.size());
    });
    return results;
}

namespace {

json result_json(const BatchResult& r) {
    json j;
    j["input"] = r.item.input;
    // A rig failed under --strict for its review is written all the same, for the person to look at.
    const bool written = r.status == BatchStatus::Ok || (r.status == BatchStatus::Skipped && r.error.empty()) ||
                         (r.status == BatchStatus::Failed && needs_review(r));
    j["output"] = written ? json(r.item.output) : json(nullptr);
    j["status"] = to_string(r.status);
    j["exit_code"] = r.exit_code;
    j["error"] = r.error.empty() ? json(nullptr) : json(r.error);
    j["seconds"] = r.seconds;
    j["options_source"] = r.item.options_source;
    j["skeleton"] = r.item.options.skeleton;
    j["template"] = r.stats.templ.name.empty() ? json(nullptr) : json(r.stats.templ.name);
    json counts;
    counts["vertices"] = r.stats.vertices;
    counts["triangles"] = r.stats.triangles;
    counts["components"] = r.stats.components;
    counts["joints"] = r.stats.joints;
    counts["spheres"] = r.stats.spheres;
    counts["frames"] = r.stats.frames;
    j["counts"] = counts;
    json times = json::object();
    for (const auto& [name, s] : r.stats.times.entries) times[name] = s;
    j["times"] = times;
    j["warnings"] = r.stats.warnings;
    if (r.stats.joints) {
        json reasons = json::array();
        for (const ReviewReason& k : r.stats.review.reasons)
            reasons.push_back({{"code", k.code}, {"message", k.message}});
        j["review"] = {{"needed", r.stats.review.needed}, {"score", r.stats.review.score}, {"reasons", reasons}};
    } else {
        j["review"] = nullptr; // not rigged in this run (skipped, failed before the rig)
    }
    return j;
}

BatchResult result_from_json(const json& f, const std::string& source) {
    auto text = [](const json& f, const char* key) {
        const auto it = f.find(key);
        return it != f.end() && it->is_string() ? it->get<std::string>() : std::string();
    };
    auto count = [](const json& f, const char* key) -> std::size_t {
        const auto it = f.find("counts");
        if (it == f.end() || !it->is_object() || !it->contains(key) || !(*it)[key].is_number_unsigned()) return 0;
        return (*it)[key].get<std::size_t>();
    };
    if (!f.is_object() || !f.contains("input") || !f["input"].is_string())
        throw InputError(source + ": a file entry lacks its input");
    BatchResult r;
    r.item.input = f["input"].get<std::string>();
    r.item.output = text(f, "output");
    r.item.options_source = text(f, "options_source");
    r.item.options.skeleton = text(f, "skeleton");
    const std::string status = text(f, "status");
    bool known = false;
    for (BatchStatus s : {BatchStatus::Ok, BatchStatus::Failed, BatchStatus::Skipped, BatchStatus::Cancelled})
        if (status == to_string(s)) {
            r.status = s;
            known = true;
        }
    if (!known) throw InputError(source + ": " + r.item.input + ": unknown status '" + status + "'");
    if (f.contains("exit_code") && f["exit_code"].is_number_integer()) r.exit_code = f["exit_code"].get<int>();
    r.error = text(f, "error");
    if (f.contains("seconds") && f["seconds"].is_number()) r.seconds = f["seconds"].get<double>();
    r.stats.templ.name = text(f, "template");
    r.stats.vertices = count(f, "vertices");
    r.stats.triangles = count(f, "triangles");
    r.stats.components = count(f, "components");
    r.stats.joints = count(f, "joints");
    r.stats.spheres = count(f, "spheres");
    r.stats.frames = count(f, "frames");
    if (f.contains("times") && f["times"].is_object())
        for (const auto& [name, s] : f["times"].items())
            if (s.is_number()) r.stats.times.entries.emplace_back(name, s.get<double>());
    if (f.contains("warnings") && f["warnings"].is_array())
        for (const json& w : f["warnings"])
            if (w.is_string()) r.stats.warnings.push_back(w.get<std::string>());
    const auto rv = f.find("review");
    if (rv != f.end() && rv->is_object()) {
        Review& review = r.stats.review;
        if (rv->contains("needed") && (*rv)["needed"].is_boolean()) review.needed = (*rv)["needed"].get<bool>();
        if (rv->contains("score") && (*rv)["score"].is_number()) review.score = (*rv)["score"].get<double>();
        if (rv->contains("reasons") && (*rv)["reasons"].is_array())
            for (const json& k : (*rv)["reasons"]) {
                ReviewReason reason;
                reason.code = text(k, "code");
                reason.message = text(k, "message");
                if (k.contains("severity") && k["severity"].is_number()) reason.severity = k["severity"].get<double>();
                if (!reason.message.empty()) review.reasons.push_back(std::move(reason));
            }
        if (review.needed && review.reasons.empty()) review.needed = false; // nothing to say why
    }
    return r;
}

json summary_json(const json& files, double wall) {
    std::map<std::string, int> n{{"ok", 0}, {"failed", 0}, {"skipped", 0}, {"cancelled", 0}};
    double busy = 0;
    int review = 0;
    for (const auto& f : files) {
        n[f["status"].get<std::string>()] += 1;
        busy += f["seconds"].get<double>();
        const auto it = f.find("review");
        if (it == f.end() || !it->is_object()) continue;
        const auto needed = it->find("needed");
        if (needed != it->end() && needed->is_boolean() && needed->get<bool>()) ++review;
    }
    json s;
    s["files"] = files.size();
    for (const auto& [k, v] : n) s[k] = v;
    s["review"] = review; // flagged rigs: ok, failed under --strict, or skipped with their last result
    s["wall_seconds"] = wall;
    s["file_seconds"] = busy;
    return s;
}

} // namespace

std::string batch_report_json(const std::vector<BatchResult>& results, double wall_seconds) {
    json files = json::array();
    for (const auto& r : results) files.push_back(result_json(r));
    json j;
    j["version"] = AUTORIG_VERSION;
    j["summary"] = summary_json(files, wall_seconds);
    j["files"] = files;
    return j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

std::string batch_report_csv(const std::vector<BatchResult>& results) {
    auto esc = [](const std::string& s) {
        if (s.find_first_of(",\"\n") == std::string::npos) return s;
        std::string o = "\"";
        for (char c : s) {
            if (c == '"') o += '"';
            o += c == '\n' ? ' ' : c;
        }
        return o + "\"";
    };
    std::ostringstream out;
    out << "input,status,exit_code,output,error,seconds,vertices,triangles,components,joints,warnings,review,"
           "review_score,review_reasons\n";
    for (const auto& r : results) {
        const bool wrote = r.status == BatchStatus::Ok || r.status == BatchStatus::Skipped || needs_review(r);
        std::string warnings, reasons;
        for (const auto& w : r.stats.warnings) warnings += (warnings.empty() ? "" : "; ") + w;
        for (const auto& k : r.stats.review.reasons) reasons += (reasons.empty() ? "" : "; ") + k.message;
        out << esc(r.item.input) << ',' << to_string(r.status) << ',' << r.exit_code << ','
            << esc(wrote ? r.item.output : "") << ',' << esc(r.error) << ',' << r.seconds << ',' << r.stats.vertices
            << ',' << r.stats.triangles << ',' << r.stats.components << ',' << r.stats.joints << ',' << esc(warnings)
            << ','
            << (!r.stats.joints   ? ""
                : needs_review(r) ? "needed"
                                  : "no")
            << ',';
        if (r.stats.joints) out << r.stats.review.score;
        out << ',' << esc(reasons) << '\n';
    }
    return out.str();
}

std::string merge_batch_reports(const std::vector<std::string>& report_paths) {
    // The same report twice would count each of its files twice; a shell glob and a
    // name typed again, or two spellings of one path, are the usual ways to get there.
    for (std::size_t i = 0; i < report_paths.size(); ++i)
        for (std::size_t k = 0; k < i; ++k) {
            std::error_code ec;
            const bool same =
                report_paths[i] == report_paths[k] || fs::equivalent(report_paths[i], report_paths[k], ec);
            if (same)
                throw InputError(report_paths[i] + ": given twice (as argument " + std::to_string(k + 1) + " and " +
                                 std::to_string(i + 1) + "); each report is merged once");
        }
    json files = json::array();
    double wall = 0;
    for (const auto& p : report_paths) {
        json j;
        const std::string text = read_file(p, 256u << 20);
        try {
            j = json::parse(text);
        } catch (const std::exception& e) {
            throw InputError(json_error_message(p, e.what()));
        }
        if (!j.is_object() || !j.contains("files") || !j["files"].is_array() || !j.contains("summary"))
            throw InputError(p + ": not a batch report (no \"files\" array)");
        if (!j["summary"].is_object())
            throw InputError(p + ": summary is " + j["summary"].type_name() + ", not an object");
        for (std::size_t k = 0; k < j["files"].size(); ++k) {
            const json& f = j["files"][k];
            const std::string at = p + ": files[" + std::to_string(k) + "]";
            if (!f.is_object() || !f.contains("input") || !f.contains("status") || !f.contains("seconds"))
                throw InputError(at + " lacks input/status/seconds");
            // Wrong types are named here: past this point the merge reads them as they are.
            if (!f["input"].is_string())
                throw InputError(at + ".input is " + f["input"].type_name() + ", not a string");
            if (!f["status"].is_string())
                throw InputError(at + ".status is " + f["status"].type_name() + ", not a string");
            (void)result_from_json(f, p); // an unknown status
            if (!f["seconds"].is_number())
                throw InputError(at + ".seconds is " + f["seconds"].type_name() + ", not a number");
            if (f.contains("review") && !f["review"].is_null() && !f["review"].is_object())
                throw InputError(at + ".review is " + f["review"].type_name() + ", not an object or null");
            files.push_back(f);
        }
        if (j["summary"].contains("wall_seconds")) {
            const json& w = j["summary"]["wall_seconds"];
            if (!w.is_number()) throw InputError(p + ": summary.wall_seconds is " + w.type_name() + ", not a number");
            wall = std::max(wall, w.get<double>());
        }
    }
    std::sort(files.begin(), files.end(), [](const json& a, const json& b) {
        return a["input"].get<std::string>() < b["input"].get<std::string>();
    });
    json j;
    j["version"] = AUTORIG_VERSION;
    j["summary"] = summary_json(files, wall);
    j["summary"]["merged_reports"] = report_paths.size();
    j["files"] = files;
    return j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

std::vector<BatchResult> batch_results_from_report(const std::string& json_text, const std::string& source,
                                                   double* wall_seconds) {
    json j;
    try {
        j = json::parse(json_text);
    } catch (const std::exception& e) {
        throw InputError(json_error_message(source, e.what()));
    }
    if (!j.is_object() || !j.contains("files") || !j["files"].is_array())
        throw InputError(source + ": not a batch report (no \"files\" array)");
    std::vector<BatchResult> results;
    for (const json& f : j["files"]) results.push_back(result_from_json(f, source));
    if (wall_seconds) {
        *wall_seconds = 0;
        if (j.contains("summary") && j["summary"].is_object() && j["summary"].contains("wall_seconds") &&
            j["summary"]["wall_seconds"].is_number())
            *wall_seconds = j["summary"]["wall_seconds"].get<double>();
    }
    return results;
}

} // namespace autorig
