#pragma once
// The library never prints: every stage reports through an optional Progress.
#include <atomic>
#include <chrono>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace autorig {

enum class LogLevel { Debug, Info, Warning };

/// Callbacks a caller may set; all are optional. Callbacks may be invoked from
/// worker threads only through the helpers below, which serialize nothing: stages
/// call them from the thread that called the stage.
struct Progress {
    /// stage name (e.g. "distance_field") and fraction done in [0,1].
    std::function<void(const std::string& stage, double fraction)> on_progress;
    /// a message for the user; warnings end up in reports.
    std::function<void(LogLevel, const std::string& message)> on_log;
    /// when set and true, long stages throw Cancelled at their next check.
    const std::atomic<bool>* cancel = nullptr;
};

inline void report_progress(const Progress* p, const std::string& stage, double fraction) {
    if (p && p->on_progress) p->on_progress(stage, fraction);
}
inline void log_message(const Progress* p, LogLevel level, const std::string& msg) {
    if (p && p->on_log) p->on_log(level, msg);
}
inline void log_info(const Progress* p, const std::string& msg) { log_message(p, LogLevel::Info, msg); }
inline void log_warning(const Progress* p, const std::string& msg) { log_message(p, LogLevel::Warning, msg); }
/// Throws Cancelled when the caller asked to stop.
void check_cancel(const Progress* p);

/// Log messages of a try that may be discarded, passed on only if it is kept: give
/// `&quiet` to the try. Progress and cancellation go through as they come.
struct HeldLog {
    Progress quiet;
    std::vector<std::pair<LogLevel, std::string>> held;
    explicit HeldLog(const Progress* progress) {
        if (progress) {
            quiet.on_progress = progress->on_progress;
            quiet.cancel = progress->cancel;
        }
        quiet.on_log = [this](LogLevel level, const std::string& message) { held.emplace_back(level, message); };
    }
    HeldLog(const HeldLog&) = delete;
    HeldLog& operator=(const HeldLog&) = delete;
    void pass_on(const Progress* progress) const {
        for (const auto& [level, message] : held) log_message(progress, level, message);
    }
};

/// Wall time of each named phase, in order, for `--json` reports.
struct StageTimes {
    std::vector<std::pair<std::string, double>> entries; // name, seconds
    void add(const std::string& name, double seconds);
    double total() const;
};

/// Adds the time from construction to destruction to a StageTimes entry.
class ScopedTimer {
public:
    ScopedTimer(StageTimes* times, std::string name)
        : times_(times), name_(std::move(name)), start_(std::chrono::steady_clock::now()) {}
    ~ScopedTimer() {
        if (times_) times_->add(name_, seconds());
    }
    double seconds() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }
    ScopedTimer(const ScopedTimer&) = delete;
    ScopedTimer& operator=(const ScopedTimer&) = delete;

private:
    StageTimes* times_;
    std::string name_;
    std::chrono::steady_clock::time_point start_;
};

} // namespace autorig
