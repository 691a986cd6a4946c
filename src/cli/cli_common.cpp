#include "cli_common.h"

#include "autorig/core/errors.h"
#include "autorig/io/mesh_io.h"

#include <cstdio>
#include <iostream>
#include <unistd.h>

namespace autorig::cli {

void add_common_flags(CLI::App* app, CommonFlags& flags) {
    app->add_flag("--json", flags.json, "Print one JSON object on stdout");
    app->add_flag("-q,--quiet", flags.quiet, "Print nothing but errors");
    app->add_option("-j,--threads", flags.threads, "Worker threads (0 = all cores)")->check(CLI::NonNegativeNumber);
}

void add_orientation_flags(CLI::App* app, std::string& up, std::string& forward, const std::string& what) {
    app->add_option("--up", up, "Up axis of the " + what + ": auto|x|y|z|-x|-y|-z")->capture_default_str();
    app->add_option("--forward", forward, "Facing direction of the " + what + ": auto|x|y|z|-x|-y|-z")
        ->capture_default_str();
}

void add_external_uris_flag(CLI::App* app, bool& allow) {
    app->add_flag("--allow-external-uris", allow, "Let glTF files read buffers outside their folder");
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
        std::fprintf(stderr, "\r  %-16s [%s%s] %3d%%", stage.c_str(), std::string(static_cast<std::size_t>(filled), '#').c_str(),
                     std::string(static_cast<std::size_t>(width - filled), ' ').c_str(), static_cast<int>(fraction * 100 + 0.5));
        std::fflush(stderr);
        bar_open_ = true;
    };
    progress_.on_log = [this](LogLevel level, const std::string& msg) {
        if (level == LogLevel::Warning) warnings_.push_back(msg);
        if (flags_.quiet || flags_.json) return;
        if (level == LogLevel::Debug) return;
        finish_bar();
        std::fprintf(stderr, "%s%s\n", level == LogLevel::Warning ? "warning: " : "", msg.c_str());
    };
}

Console::~Console() { finish_bar(); }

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

void print_json(const nlohmann::json& j) { std::cout << j.dump(2) << std::endl; }

OrientedMesh load_oriented(const std::string& path, bool allow_external_uris, const std::string& up,
                           const std::string& forward, Console& console, StageTimes& times) {
    OrientedMesh m;
    LoadOptions lo;
    lo.allow_external_uris = allow_external_uris;
    {
        ScopedTimer t(&times, "load");
        m.mesh = load_mesh(path, lo);
    }
    {
        ScopedTimer t(&times, "repair");
        m.repaired = repair(m.mesh, {}, console.progress());
    }
    if (m.repaired.F.rows() == 0) throw InputError(path + ": no usable faces after repair (all degenerate)");
    {
        ScopedTimer t(&times, "orientation");
        m.orientation = orient_mesh(m.repaired, up, forward, console.progress(), console.threads(), path);
    }
    NormalizeOptions no;
    no.up = parse_axis(m.orientation.up);
    no.forward = parse_axis(m.orientation.forward);
    m.frame = normalize(m.repaired.V, no);
    return m;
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
