// autorig command-line tool: CLI11 parsing -> library calls -> files -> exit codes (docs/cli.md).
#include "cli_common.h"

#include "autorig/errors.h"

#include <cstdio>
#include <exception>
#include <new>
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#if defined(__linux__) && defined(__GLIBC__)
#include <cstdlib>
#include <cstring>
#include <string>
#include <unistd.h>
#endif

namespace {

#if defined(__linux__) && defined(__GLIBC__)
/// Runs the program again, once, with glibc's transparent-huge-page heap
/// (GLIBC_TUNABLES=glibc.malloc.hugetlb=1, read only at start-up). The field, graph and
/// solver arrays are touched once each; in 4 KiB pages that is thousands of page faults,
/// which on virtual machines cost a fifth of a small mesh's run (docs/pipeline.md).
/// Left alone when the variable already names the tunable (the user's choice, or the
/// second start); if the exec fails the program simply goes on.
void reexec_with_huge_pages(char** argv) {
    // AUTORIG_REEXEC guards against a loop where the loader drops the tunable (setuid).
    if (std::getenv("AUTORIG_REEXEC")) {
        ::unsetenv("AUTORIG_REEXEC");
        return;
    }
    const char* tunables = std::getenv("GLIBC_TUNABLES");
    if (tunables && std::strstr(tunables, "glibc.malloc.hugetlb")) return;
    const std::string value = tunables && *tunables ? std::string(tunables) + ":glibc.malloc.hugetlb=1"
                                                    : std::string("glibc.malloc.hugetlb=1");
    if (::setenv("GLIBC_TUNABLES", value.c_str(), 1) != 0 || ::setenv("AUTORIG_REEXEC", "1", 1) != 0) return;
    ::execv("/proc/self/exe", argv);
    ::unsetenv("AUTORIG_REEXEC"); // the exec failed: go on in this process
}
#endif

} // namespace

int main(int argc, char** argv) {
#if defined(__linux__) && defined(__GLIBC__)
    reexec_with_huge_pages(argv);
#endif
#if defined(__GLIBC__)
    // The stages allocate and free many large arrays; by default glibc maps each block of
    // 128 KiB or more afresh and returns freed memory at once, and on virtual machines the
    // page faults of that churn are a large part of a small mesh's run. Keep freed
    // memory in the heap for reuse instead (peak memory is unchanged).
    mallopt(M_MMAP_THRESHOLD, 256 << 20);
    mallopt(M_TRIM_THRESHOLD, 512 << 20);
#endif
    using namespace autorig::cli;
    CLI::App app{"autorig: automatic rigging of 3D characters (mesh + skeleton template -> rigged glTF)"};
    app.set_version_flag("--version", std::string("autorig ") + AUTORIG_VERSION);
    app.require_subcommand(1);
    std::vector<Command> commands;
    commands.push_back(add_info_command(app));
    commands.push_back(add_embed_command(app));
    commands.push_back(add_from_animation_command(app));
    commands.push_back(add_rig_command(app));
    commands.push_back(add_batch_command(app));
    commands.push_back(add_report_command(app));
    commands.push_back(add_preview_command(app));
    commands.push_back(add_skeletonize_command(app));
    commands.push_back(add_learn_command(app));
    commands.push_back(add_eval_command(app));

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = app.exit(e); // prints help/version or the usage error
        return code == 0 ? 0 : 1;
    }
    for (const auto& cmd : commands) {
        if (!cmd.app->parsed()) continue;
        try {
            return cmd.run();
        } catch (const autorig::Error& e) {
            std::fprintf(stderr, "autorig: error: %s\n", e.what());
            return e.exit_code();
        } catch (const std::bad_alloc&) {
            std::fprintf(stderr, "autorig: error: out of memory\n");
            return 3;
        } catch (const std::exception& e) {
            std::fprintf(stderr, "autorig: error: %s\n", e.what());
            return 3;
        }
    }
    return 1;
}
