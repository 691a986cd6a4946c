#pragma once
// Helpers shared by the tests: data paths, skipping without the shared data, running the CLI.
#include <catch2/catch.hpp>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>

namespace autorig::test {

/// A file the project wrote itself (data/formats, ...).
inline std::string data(const std::string& rel) { return std::string(AUTORIG_DATA_DIR) + "/" + rel; }

/// The third-party meshes, rigs and motions live outside the repository (../shared/data
/// beside the checkout unless configured otherwise); $AUTORIG_SHARED_DATA overrides it
/// when the tests run.
inline std::string shared_data_dir() {
    const char* env = std::getenv("AUTORIG_SHARED_DATA");
    return env && *env ? std::string(env) : std::string(AUTORIG_SHARED_DATA_DIR);
}
inline std::string shared_data(const std::string& rel) { return shared_data_dir() + "/" + rel; }

/// False, after a warning naming the missing folder, when shared_data(folder) does not
/// exist, so that a test needing it returns early: `if (!require_shared("characters")) return;`.
/// ctest reports such a test as skipped (tests/CMakeLists.txt matches the message).
inline bool require_shared(const std::string& folder) {
    if (std::filesystem::is_directory(shared_data(folder))) return true;
    WARN("skipped: shared data " << shared_data(folder) << " not found");
    return false;
}
inline std::string out(const std::string& rel) {
    std::filesystem::create_directories(AUTORIG_TEST_OUT);
    return std::string(AUTORIG_TEST_OUT) + "/" + rel;
}

/// out(rel) emptied: a fresh folder for one test's files.
inline std::string fresh_out_dir(const std::string& rel) {
    const std::string d = out(rel);
    std::filesystem::remove_all(d);
    std::filesystem::create_directories(d);
    return d;
}

/// Writes text to path (bytes as given) and returns the path.
inline std::string write_text(const std::string& path, const std::string& text) {
    std::ofstream(path, std::ios::binary) << text;
    return path;
}

/// The whole file as bytes ("" when it cannot be read).
inline std::string read_text(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

struct CliResult {
    int exit_code = -1;
    std::string out, err;
};

/// Runs `autorig ARGS` through the shell (args are pasted as they are), capturing
/// stdout and stderr. timeout_s bounds the run (exit 124 on a time-out).
inline CliResult run_cli(const std::string& args, int timeout_s = 120) {
    static int counter = 0;
    const std::string err_file =
        out("cli_stderr_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + ".txt");
    const std::string cmd =
        "timeout " + std::to_string(timeout_s) + " " + std::string(AUTORIG_CLI) + " " + args + " 2>" + err_file;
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
