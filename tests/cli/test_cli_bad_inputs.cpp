// Every file in tests/bad-inputs/cases.tsv through the CLI: the documented exit code,
// one clear line naming the file, no crash, within a time limit and a memory limit.
#include "test_util.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "autorig/core/errors.h"
#include "autorig/io/motion.h"

#include <filesystem>
#include <fstream>
#include <sstream>

using namespace autorig::test;

namespace {
// One row of cases.tsv. The command column is either CLI arguments or "lib:motion"
// (the motion parser called in-process: no CLI command reads a motion file yet).
// Placeholders: {file} the bad file (appended at the end when absent), {good_mesh} a
// valid small mesh, {out} an output path in a fresh empty folder that must stay empty.
// A file named "gen:NAME" is written by this test (too large to keep in the repository).
struct Case {
    std::string file, command, what;
    int exit_code;
};
std::vector<Case> load_cases() {
    std::ifstream in(std::string(AUTORIG_TESTS_DIR) + "/bad-inputs/cases.tsv");
    std::vector<Case> cases;
    std::string line;
    while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#') continue;
        std::istringstream ls(line);
        Case c;
        std::string code;
        std::getline(ls, c.file, '\t');
        std::getline(ls, c.command, '\t');
        std::getline(ls, code, '\t');
        std::getline(ls, c.what);
        c.exit_code = std::stoi(code);
        cases.push_back(c);
    }
    return cases;
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
    for (std::size_t p = s.find(from); p != std::string::npos; p = s.find(from, p + to.size()))
        s.replace(p, from.size(), to);
    return s;
}

// Files too large for the repository, made on demand.
std::string generated_file(const std::string& name) {
    const std::string path = out("bad-inputs-gen/" + name);
    std::filesystem::create_directories(out("bad-inputs-gen"));
    if (std::filesystem::exists(path)) return path;
    std::ofstream f(path, std::ios::binary);
    if (name == "gltf_huge_data_uri.gltf") {
        // 48 MiB of base64 in a data: URI for a buffer that claims 42 bytes.
        f << R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],)"
          << R"("meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],)"
          << R"("bufferViews":[{"buffer":0,"byteLength":36}],)"
          << R"("accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}],)"
          << R"("buffers":[{"byteLength":42,"uri":"data:application/octet-stream;base64,)";
        const std::string chunk(1 << 20, 'A');
        for (int i = 0; i < 48; ++i) f << chunk;
        f << R"("}]})";
    }
    return path;
}

// Text in double quotes in the description is what the message must say.
std::vector<std::string> quoted(const std::string& what) {
    std::vector<std::string> q;
    for (std::size_t a = what.find('"'); a != std::string::npos; a = what.find('"', a + 1)) {
        const std::size_t b = what.find('"', a + 1);
        if (b == std::string::npos) break;
        q.push_back(what.substr(a + 1, b - a - 1));
        a = b;
    }
    return q;
}

std::size_t count_entries(const std::string& dir) {
    std::size_t n = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir)) (void)e, ++n;
    return n;
}
} // namespace

TEST_CASE("bad inputs: exit code, one clear line, no crash, bounded time and memory") {
    const auto cases = load_cases();
    REQUIRE(cases.size() >= 40);
    int index = 0;
    for (const auto& c : cases) {
        INFO(c.file << ": " << c.what << " [" << c.command << "]");
        const bool generated = c.file.rfind("gen:", 0) == 0;
        const std::string name = generated ? c.file.substr(4) : c.file;
        const std::string path =
            generated ? generated_file(name) : std::string(AUTORIG_TESTS_DIR) + "/bad-inputs/" + c.file;
        if (c.command == "lib:motion") {
            // In-process: the parser must throw InputError, one line naming the file.
            std::string msg;
            bool input_error = false;
            try {
                autorig::load_motion(path);
            } catch (const autorig::InputError& e) {
                input_error = true;
                msg = e.what();
            } catch (const std::exception& e) {
                msg = e.what();
            }
            CHECK(input_error);
            CHECK(c.exit_code == 2);
            CHECK(msg.find('\n') == std::string::npos);
            CHECK(msg.find(name) != std::string::npos);
            for (const auto& q : quoted(c.what)) CHECK(msg.find(q) != std::string::npos);
            continue;
        }
        // A fresh, empty output folder per case: nothing may be left in it.
        const std::string out_dir = out("bad-inputs-out/" + std::to_string(index++));
        std::filesystem::remove_all(out_dir);
        std::filesystem::create_directories(out_dir);
        std::string args = c.command;
        if (args.find("{file}") == std::string::npos) args += " {file}";
        args = replace_all(args, "{file}", quote(path));
        args = replace_all(args, "{good_mesh}", quote(data("formats/shape.obj")));
        args = replace_all(args, "{out}", quote(out_dir + "/out.glb"));
        // ulimit -v bounds what a lying header could make us allocate (not under ASan, which reserves a lot).
#if defined(__SANITIZE_ADDRESS__)
        const std::string limit;
#else
        const std::string limit = "ulimit -v 2000000; ";
#endif
        CliResult r;
        {
            // run through sh so the ulimit applies to autorig only
            const std::string cmd =
                "sh -c " + quote(limit + "exec " + std::string(AUTORIG_CLI) + " " + replace_all(args, "'", "'\\''"));
            const std::string err_file = out("bad_input_stderr.txt");
            FILE* p = ::popen(("timeout 20 " + cmd + " 2>" + err_file).c_str(), "r");
            REQUIRE(p);
            char buf[4096];
            std::size_t n;
            while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
            const int status = ::pclose(p);
            r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
            std::ifstream e(err_file);
            std::stringstream ss;
            ss << e.rdbuf();
            r.err = ss.str();
        }
        INFO("stderr: " << r.err);
        CHECK(r.exit_code == c.exit_code);
        // one line, naming the file
        CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
        CHECK(r.err.find(name) != std::string::npos);
        CHECK(r.err.find("error") != std::string::npos);
        for (const auto& q : quoted(c.what)) CHECK(r.err.find(q) != std::string::npos);
        CHECK(count_entries(out_dir) == 0);
    }
}

TEST_CASE("usage errors exit 1, --help and --version exit 0") {
    CHECK(run_cli("").exit_code == 1);
    CHECK(run_cli("no-such-command").exit_code == 1);
    CHECK(run_cli("info").exit_code == 1);
    CHECK(run_cli("info --up w " + quote(data("formats/shape.obj"))).exit_code == 2);
    const auto v = run_cli("--version");
    CHECK(v.exit_code == 0);
    CHECK(v.out.find("autorig") != std::string::npos);
    CHECK(run_cli("info --help").exit_code == 0);
}

TEST_CASE("info --json reports topology of a multi-piece open mesh") {
    if (!require_shared("characters")) return;
    const auto r = run_cli("info --json " + quote(shared_data("characters/brainstem.obj")));
    REQUIRE(r.exit_code == 0);
    const auto j = nlohmann::json::parse(r.out);
    CHECK(j["components"] == 391);
    CHECK(j["closed"] == false);
    CHECK(j["nonmanifold_edges"] == 72);
    CHECK(j["triangles"] == 61666);
}
