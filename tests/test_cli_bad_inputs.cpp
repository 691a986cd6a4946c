// Every file in tests/bad-inputs/cases.tsv through the CLI: the documented exit code,
// one clear line naming the file, no crash, within a time limit and a memory limit.
#include "test_util.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <fstream>
#include <sstream>

using namespace autorig::test;

namespace {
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
} // namespace

TEST_CASE("bad inputs: exit code, one clear line, no crash, bounded time and memory") {
    const auto cases = load_cases();
    REQUIRE(cases.size() >= 20);
    for (const auto& c : cases) {
        INFO(c.file << ": " << c.what);
        const std::string path = std::string(AUTORIG_TESTS_DIR) + "/bad-inputs/" + c.file;
        // ulimit -v bounds what a lying header could make us allocate (not under ASan, which reserves a lot).
#if defined(__SANITIZE_ADDRESS__)
        const std::string limit;
#else
        const std::string limit = "ulimit -v 2000000; ";
#endif
        const std::string args = c.command + " " + quote(path);
        CliResult r;
        {
            // run through sh so the ulimit applies to autorig only
            const std::string cmd = "sh -c " + quote(limit + "exec " + std::string(AUTORIG_CLI) + " " + args);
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
        CHECK(r.exit_code == c.exit_code);
        // one line, naming the file
        CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
        CHECK(r.err.find(c.file) != std::string::npos);
        CHECK(r.err.find("error") != std::string::npos);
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
    const auto r = run_cli("info --json " + quote(data("characters/brainstem.obj")));
    REQUIRE(r.exit_code == 0);
    const auto j = nlohmann::json::parse(r.out);
    CHECK(j["components"] == 391);
    CHECK(j["closed"] == false);
    CHECK(j["nonmanifold_edges"] == 72);
    CHECK(j["triangles"] == 61666);
}
