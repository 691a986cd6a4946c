// The set-up scripts (issue 31): the Quick start installs what building and rigging need,
// and only the test command adds the test tools (Chromium, Node.js, npm, Catch2,
// clang-format, assimp-testmodels). Read through `install-deps.sh --list`, which installs nothing.
#include "test_util.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

namespace {

const std::string kRoot = std::string(AUTORIG_TESTS_DIR) + "/..";

struct Run {
    int exit_code = -1;
    std::set<std::string> lines;
};

Run install_deps(const std::string& args) {
    Run r;
    const std::string cmd = "bash '" + kRoot + "/scripts/install-deps.sh' " + args + " 2>/dev/null";
    FILE* p = ::popen(cmd.c_str(), "r");
    if (!p) return r;
    std::string text;
    std::array<char, 4096> buf;
    std::size_t n;
    while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) text.append(buf.data(), n);
    const int status = ::pclose(p);
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);)
        if (!line.empty()) r.lines.insert(line);
    return r;
}

std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

const std::vector<std::string> kTestOnly = {"chromium", "nodejs", "npm", "assimp-testmodels", "catch2", "clang-format"};

} // namespace

TEST_CASE("setup: the build set has what building and rigging need and no test tools") {
    const Run build = install_deps("--list build");
    REQUIRE(build.exit_code == 0);
    for (const char* p : {"build-essential", "cmake", "libeigen3-dev", "libopenmesh-dev", "libtinygltf-dev",
                          "nlohmann-json3-dev", "libcli11-dev", "libstb-dev", "libassimp-dev"}) {
        INFO(p);
        CHECK(build.lines.count(p) == 1);
    }
    for (const std::string& p : kTestOnly) {
        INFO(p);
        CHECK(build.lines.count(p) == 0);
    }
}

TEST_CASE("setup: the test set is the build set and the test tools") {
    const Run build = install_deps("--list build");
    const Run test = install_deps("--list test");
    REQUIRE(test.exit_code == 0);
    CHECK(std::includes(test.lines.begin(), test.lines.end(), build.lines.begin(), build.lines.end()));
    for (const std::string& p : kTestOnly) {
        INFO(p);
        CHECK(test.lines.count(p) == 1);
    }
    CHECK(install_deps("").exit_code == 1);
    CHECK(install_deps("--list everything").exit_code == 1);
}

TEST_CASE("setup: quickstart.sh installs the build set, test.sh the test set") {
    const std::string quick = slurp(kRoot + "/scripts/quickstart.sh");
    CHECK(quick.find("bash scripts/install-deps.sh build\n") != std::string::npos);
    CHECK(quick.find("-DAUTORIG_BUILD_TESTS=OFF") != std::string::npos); // no Catch2 in the build set
    const std::string test = slurp(kRoot + "/scripts/test.sh");
    CHECK(test.find("bash scripts/install-deps.sh test\n") != std::string::npos);
    CHECK(test.find("-DAUTORIG_BUILD_TESTS=ON") != std::string::npos);
    CHECK(slurp(kRoot + "/.ci/run").find("bash scripts/test.sh") != std::string::npos);
}
