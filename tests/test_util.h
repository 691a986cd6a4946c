#pragma once
// Helpers shared by the tests: data paths and running the CLI.
#include <array>
#include <cstdio>
#include <filesystem>
#include <string>
#include <sys/wait.h>

namespace autorig::test {

inline std::string data(const std::string& rel) { return std::string(AUTORIG_DATA_DIR) + "/" + rel; }
inline std::string out(const std::string& rel) {
    std::filesystem::create_directories(AUTORIG_TEST_OUT);
    return std::string(AUTORIG_TEST_OUT) + "/" + rel;
}

struct CliResult {
    int exit_code = -1;
    std::string out, err;
};

/// Runs `autorig ARGS` through the shell (args are pasted as they are), capturing
/// stdout and stderr. timeout_s bounds the run (exit 124 on a time-out).
inline CliResult run_cli(const std::string& args, int timeout_s = 120) {
    static int counter = 0;
    const std::string err_file = out("cli_stderr_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + ".txt");
    const std::string cmd = "timeout " + std::to_string(timeout_s) + " " + std::string(AUTORIG_CLI) + " " + args +
                            " 2>" + err_file;
    CliResult r;
    FILE* p = ::popen(cmd.c_str(), "r");
    if (!p) return r;
    std::array<char, 4096> buf;
    std::size_t n;
    while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
    const int status = ::pclose(p);
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    if (FILE* e = std::fopen(err_file.c_str(), "rb")) {
        while ((n = std::fread(buf.data(), 1, buf.size(), e)) > 0) r.err.append(buf.data(), n);
        std::fclose(e);
    }
    std::remove(err_file.c_str());
    return r;
}

inline std::string quote(const std::string& s) { return "'" + s + "'"; }

} // namespace autorig::test
