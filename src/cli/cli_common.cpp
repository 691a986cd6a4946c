#include "cli_common.h"

#include "autorig/core/errors.h"
#include "autorig/core/parallel.h"

#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <unistd.h>

namespace autorig::cli {

namespace {

std::atomic<bool> g_interrupted{false};

extern "C" void on_interrupt(int) { g_interrupted.store(true); }

} // namespace

void add_common_flags(CLI::App* app, CommonFlags& flags) {
    app->add_flag("--json", flags.json, "Print one JSON object on stdout");
    app->add_flag("-q,--quiet", flags.quiet, "Print nothing but errors");
    app->add_option("-j,--threads", flags.threads, "Worker threads (0 = all cores)")->check(CLI::NonNegativeNumber);
}

Console::Console(const CommonFlags& flags) : flags_(flags), tty_(::isatty(STDERR_FILENO) != 0) {
    progress_.on_progress = [this](const std::string& stage, double fraction) {
        if (flags_.quiet || flags_.json || !tty_) return;
        if (stage != stage_) {
            finish_bar();
            stage_ = stage;
        }
        const int width = 30;
        const int filled = static_cast<int>(fraction * width + 0.5);
        std::fprintf(
            stderr, "\r  %-16s [%s%s] %3d%%", stage.c_str(), std::string(static_cast<std::size_t>(filled), '#').c_str(),
            std::string(static_cast<std::size_t>(width - filled), ' ').c_str(), static_cast<int>(fraction * 100 + 0.5));
        std::fflush(stderr);
        bar_open_ = true;
    };
    progress_.on_log = [this](LogLevel level, const std::string& msg) {
        if (level == LogLevel::Warning) {
            warnings_.push_back(msg);
            if (flags_.seen_warnings) flags_.seen_warnings->push_back(msg);
        }
        if (flags_.quiet || flags_.json) return;
        if (level == LogLevel::Debug) return;
        finish_bar();
        std::fprintf(stderr, "%s%s\n", level == LogLevel::Warning ? "warning: " : "", msg.c_str());
    };
    if (flags_.threads > kMaxThreads)
        progress_.on_log(LogLevel::Warning, "-j " + std::to_string(flags_.threads) + ": at most " +
                                                std::to_string(kMaxThreads) + " threads are used");
}

Console::~Console() { finish_bar(); }

void Console::cancel_on_interrupt() {
    struct sigaction sa {};
    sa.sa_handler = on_interrupt;
    sa.sa_flags = SA_RESETHAND; // the second Ctrl-C is the default: the program ends
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    progress_.cancel = &g_interrupted;
}

void Console::finish_bar() {
    if (bar_open_) {
        std::fputc('\n', stderr);
        bar_open_ = false;
    }
}

void Console::info(const std::string& line) const {
    if (flags_.quiet || flags_.json) return;
    std::fprintf(stderr, "%s\n", line.c_str());
}

nlohmann::json json_report(const std::string& input, const std::vector<std::string>& outputs,
                           const std::vector<std::string>& warnings) {
    nlohmann::json j;
    j["version"] = AUTORIG_VERSION;
    j["input"] = input.empty() ? nlohmann::json(nullptr) : nlohmann::json(input);
    j["outputs"] = outputs;
    j["warnings"] = warnings;
    j["errors"] = nlohmann::json::array();
    return j;
}

nlohmann::json json_error(const std::string& message, int exit_code, const char* kind) {
    if (!kind)
        kind = exit_code == 1     ? "usage"
               : exit_code == 2   ? "input"
               : exit_code == 3   ? "rig"
               : exit_code == 4   ? "output"
               : exit_code == 130 ? "cancelled"
                                  : "internal";
    return {{"message", message}, {"exit_code", exit_code}, {"kind", kind}};
}

void print_json(const nlohmann::json& j) {
    std::cout << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << std::endl;
}

nlohmann::json positions_json(const Skeleton& skeleton) {
    nlohmann::json positions = nlohmann::json::object();
    for (const Joint& jt : skeleton.joints)
        positions[jt.name] = nlohmann::json::array({jt.position.x(), jt.position.y(), jt.position.z()});
    return positions;
}

void add_report_tail(nlohmann::json& j, const StageTimes& times, const Console& console) {
    nlohmann::json tj = nlohmann::json::object();
    for (const auto& e : times.entries) tj[e.first] = e.second;
    j["times"] = tj;
    j["total_seconds"] = times.total();
    j["warnings"] = console.warnings();
}

} // namespace autorig::cli
