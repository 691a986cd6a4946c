// autorig command-line tool: CLI11 parsing -> library calls -> files -> exit codes (docs/cli.md).
#include "cli_common.h"

#include "autorig/core/errors.h"

#include <csignal>
#include <cstdio>
#include <exception>
#include <new>
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#if defined(__linux__) && defined(__GLIBC__)
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <sys/mman.h>
#include <unistd.h>
#endif

namespace {

#if defined(__linux__) && defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
/// Transparent huge pages for the heap, without a second start. The field, graph and
/// solver arrays are touched once each; in 4 KiB pages that is thousands of page faults,
/// which on virtual machines are a large part of a small mesh's run (docs/pipeline.md). Where
/// the kernel gives huge pages only on request (the usual "madvise" setting), the heap is
/// grown once by kHeapReserve of untouched address space (no memory is committed until
/// used) and that range is marked MADV_HUGEPAGE. Kept in the heap by the mallopt calls in
/// main. Left alone when GLIBC_TUNABLES names glibc.malloc.hugetlb (the user's choice);
/// if any step fails the program simply goes on with small pages.
void advise_huge_pages() {
    const char* tunables = std::getenv("GLIBC_TUNABLES");
    if (tunables && std::strstr(tunables, "glibc.malloc.hugetlb")) return;
    constexpr std::size_t kHeapReserve = std::size_t(192) << 20; // under M_MMAP_THRESHOLD
    constexpr std::uintptr_t kHuge = std::uintptr_t(2) << 20;
    const auto before = reinterpret_cast<std::uintptr_t>(::sbrk(0));
    void* block = std::malloc(kHeapReserve);
    if (!block) return;
    std::free(block); // returns to the heap's top, not to the system (M_TRIM_THRESHOLD)
    const auto after = reinterpret_cast<std::uintptr_t>(::sbrk(0));
    const std::uintptr_t lo = (before + kHuge - 1) & ~(kHuge - 1);
    if (after <= lo + kHuge) return; // served by mmap, or too little: nothing to advise
    ::madvise(reinterpret_cast<void*>(lo), (after - lo) & ~(kHuge - 1), MADV_HUGEPAGE);
}
#endif

/// An error's --json object on stdout (docs/cli.md): the common fields, with the error in
/// `errors` and the warnings given before it.
void print_error_json(const autorig::cli::Command* cmd, const std::string& message, int exit_code,
                      const char* kind = nullptr) {
    using namespace autorig::cli;
    const std::vector<std::string> none;
    const std::vector<std::string>& warnings =
        cmd && cmd->common && cmd->common->seen_warnings ? *cmd->common->seen_warnings : none;
    nlohmann::json j = json_report(cmd && cmd->input ? cmd->input() : std::string(), {}, warnings);
    j["errors"].push_back(json_error(message, exit_code, kind));
    std::fflush(stdout);
    print_json(j);
}

/// "--json" among the arguments, for a usage error CLI11 raised before any subcommand ran.
bool asks_json(int argc, char** argv) {
    for (int k = 1; k < argc; ++k)
        if (std::string(argv[k]) == "--json") return true;
    return false;
}

} // namespace

int main(int argc, char** argv) {
#if defined(__GLIBC__)
    // The stages allocate and free many large arrays; by default glibc maps each block of
    // 128 KiB or more afresh and returns freed memory at once, and on virtual machines the
    // page faults of that churn are a large part of a small mesh's run. Keep freed
    // memory in the heap for reuse instead (peak memory is unchanged).
    mallopt(M_MMAP_THRESHOLD, 256 << 20);
    mallopt(M_TRIM_THRESHOLD, 512 << 20);
#endif
#if defined(__linux__) && defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
    advise_huge_pages(); // (a sanitizer's allocator does not use the glibc heap)
#endif
    // Past `ulimit -f` a write fails with EFBIG (reported, the temporary removed) instead of
    // the default SIGXFSZ killing the process with a temporary file left behind.
    std::signal(SIGXFSZ, SIG_IGN);

    using namespace autorig::cli;
    CLI::App app{"autorig: automatic rigging of 3D characters (mesh + skeleton template -> rigged glTF)"};
    app.set_version_flag("--version", std::string("autorig ") + AUTORIG_VERSION);
    app.require_subcommand(1);
    // Usage errors in the one-line form every other error has, with the help of the
    // subcommand that was being parsed; the exit code stays 1 (docs/cli.md).
    app.failure_message([](const CLI::App* root, const CLI::Error& e) {
        std::string help = "autorig";
        for (const CLI::App* a = root; a && !a->get_subcommands().empty();) {
            a = a->get_subcommands().back();
            help += " " + a->get_name();
        }
        std::string what = e.what();
        for (char& c : what)
            if (c == '\n') c = ' ';
        return "autorig: error: " + what + " (see '" + help + " --help')\n";
    });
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
    commands.push_back(add_example_command(app));

    // CLI11 says only "A subcommand is required" for a mistyped one ("autorig rgi ..."): name it and the real ones.
    if (argc > 1 && argv[1][0] != '-') {
        std::string names;
        bool known = false;
        for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
            known = known || sub->get_name() == argv[1];
            names += (names.empty() ? "" : ", ") + sub->get_name();
        }
        if (!known) {
            const std::string message =
                std::string("unknown subcommand '") + argv[1] + "' (subcommands: " + names + ")";
            std::fprintf(stderr, "autorig: error: %s\n", message.c_str());
            if (asks_json(argc, argv)) print_error_json(nullptr, message, 1);
            return 1;
        }
    }
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = app.exit(e); // prints help/version or the usage error
        if (code == 0) return 0;
        // A value the option refuses (out of range, not a number, not one of the choices) is
        // a bad input, exit 2; an unknown option or a missing argument is a usage error, exit 1.
        const bool bad_value = dynamic_cast<const CLI::ValidationError*>(&e) != nullptr ||
                               dynamic_cast<const CLI::ConversionError*>(&e) != nullptr;
        if (asks_json(argc, argv)) print_error_json(nullptr, e.what(), bad_value ? 2 : 1);
        return bad_value ? 2 : 1;
    }
    for (const auto& cmd : commands) {
        if (!cmd.app->parsed()) continue;
        const bool json = cmd.common && cmd.common->json;
        try {
            return cmd.run();
        } catch (const autorig::Error& e) {
            std::fprintf(stderr, "autorig: error: %s\n", e.what());
            if (json) print_error_json(&cmd, e.what(), e.exit_code());
            return e.exit_code();
        } catch (const nlohmann::json::exception& e) {
            // A JSON file of the right shape with a value of the wrong type, where a reader did
            // not check it: an input error, without the library's "[json.exception...]" tag.
            std::string what = e.what();
            if (what.rfind("[json.exception.", 0) == 0 && what.find("] ") != std::string::npos)
                what = what.substr(what.find("] ") + 2);
            const std::string input = cmd.input ? cmd.input() : std::string();
            const std::string message = (input.empty() ? "" : input + ": ") + "a JSON value of the wrong type: " + what;
            std::fprintf(stderr, "autorig: error: %s\n", message.c_str());
            if (json) print_error_json(&cmd, message, 2);
            return 2;
        } catch (const std::bad_alloc&) {
            std::fprintf(stderr, "autorig: error: out of memory\n");
            if (json) print_error_json(&cmd, "out of memory", 3, "out_of_memory");
            return 3;
        } catch (const std::exception& e) {
            std::fprintf(stderr, "autorig: error: %s\n", e.what());
            if (json) print_error_json(&cmd, e.what(), 3, "internal");
            return 3;
        }
    }
    return 1;
}
