// The messages a new user meets first (issue 31): a mistyped template, broken JSON, a mesh
// given as the motion, a pin on a joint that does not exist and CLI11's usage errors are
// each one line, `autorig: error: ...`, saying what is wrong and what would be right.
#include "test_util.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;
using namespace autorig::test;

namespace {

std::string fresh_dir(const std::string& name) { return fresh_out_dir("cli_messages/" + name); }

// One line on stderr in the form every error has, with each of `words` in it.
void check_one_line(const CliResult& r, int exit_code, const std::vector<std::string>& words) {
    INFO(r.err);
    CHECK(r.exit_code == exit_code);
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    CHECK(r.err.rfind("autorig: error: ", 0) == 0);
    CHECK(r.err.find("json.exception") == std::string::npos);
    for (const std::string& w : words) {
        INFO(w);
        CHECK(r.err.find(w) != std::string::npos);
    }
}

// A skeleton in mesh space inside data/formats/shape.obj, so `rig --joints` gets to the motion.
std::string stick_joints(const std::string& dir) {
    return write_text(dir + "/stick.json", R"({"name": "stick", "space": "mesh", "joints": [
  {"name": "root", "parent": null, "position": [0.5, 0.5, 0.2]},
  {"name": "tip", "parent": "root", "position": [0.5, 0.5, 0.8]}]})");
}

// A skeleton file whose third line has a comma before a closing brace.
constexpr const char* kBrokenJson = "{\"name\": \"stick\",\n  \"joints\": [\n    {\"name\": \"root\",}\n  ]\n}\n";

} // namespace

TEST_CASE("cli messages: an unknown template name lists the templates") {
    const std::string d = fresh_dir("template");
    const auto r = run_cli("rig " + quote(data("formats/shape.obj")) + " -s biped -o " + quote(d + "/out.glb"));
    check_one_line(r, 2, {"biped", "human", "quadruped", "horse", "centaur"});
    CHECK(r.err.find("no such file") == std::string::npos);
    CHECK(fs::is_empty(d));
}

TEST_CASE("cli messages: broken JSON names the file and the line, without the parser's tags") {
    const std::string d = fresh_dir("json");
    const std::string broken = write_text(d + "/broken.json", kBrokenJson);
    const std::string mesh = quote(data("formats/shape.obj"));
    SECTION("--joints") {
        check_one_line(run_cli("rig " + mesh + " --joints " + quote(broken) + " -o " + quote(d + "/out.glb")), 2,
                       {broken + ": not valid JSON at line 3, column"});
    }
    SECTION("--skeleton FILE") {
        check_one_line(run_cli("rig " + mesh + " --skeleton " + quote(broken) + " -o " + quote(d + "/out.glb")), 2,
                       {broken + ": not valid JSON at line 3, column"});
    }
    SECTION("--penalty-weights") {
        check_one_line(run_cli("rig " + mesh + " --penalty-weights " + quote(broken) + " -o " + quote(d + "/out.glb")),
                       2, {broken + ": not valid JSON at line 3, column"});
    }
    SECTION("batch --config") {
        fs::create_directories(d + "/in");
        fs::copy_file(data("formats/shape.obj"), d + "/in/shape.obj");
        check_one_line(
            run_cli("batch " + quote(d + "/in") + " -o " + quote(d + "/rigged") + " --config " + quote(broken) + " -q"),
            2, {broken + ": not valid JSON at line 3, column"});
        CHECK_FALSE(fs::exists(d + "/rigged"));
    }
    CHECK_FALSE(fs::exists(d + "/out.glb"));
}

TEST_CASE("cli messages: a mesh given as --motion is said to be no motion file") {
    const std::string d = fresh_dir("motion");
    const std::string mesh = data("formats/shape.obj");
    const auto r = run_cli("rig " + quote(mesh) + " --joints " + quote(stick_joints(d)) + " --motion " + quote(mesh) +
                           " -o " + quote(d + "/out.glb"));
    check_one_line(r, 2, {mesh + ": ", "not a motion file", ".bvh", ".txt"});
    CHECK_FALSE(fs::exists(d + "/out.glb"));
}

TEST_CASE("cli messages: --pin on an unknown joint lists the joint names, before any work") {
    const std::string d = fresh_dir("pin");
    const auto r = run_cli("rig " + quote(data("formats/shape.obj")) + " -s human --pin lefthand=0,1,0 -o " +
                           quote(d + "/out.glb") + " --json");
    check_one_line(r, 2, {"--pin lefthand", "leftHand", "hips", "rightUpperLeg"});
    // With --json the error is also an object on stdout (docs/cli.md).
    const auto j = nlohmann::json::parse(r.out);
    REQUIRE(j["errors"].size() == 1);
    CHECK(j["errors"][0]["exit_code"] == 2);
    CHECK(fs::is_empty(d));
}

TEST_CASE("cli messages: CLI11 usage errors carry the prefix and keep exit 1") {
    const std::string mesh = quote(data("formats/shape.obj"));
    SECTION("unknown option") {
        const auto r = run_cli("rig " + mesh + " -o x.glb --no-such-option");
        check_one_line(r, 1, {"--no-such-option", "autorig rig --help"});
    }
    SECTION("missing argument") { check_one_line(run_cli("rig " + mesh), 1, {"--output", "autorig rig --help"}); }
    SECTION("option without its value") { check_one_line(run_cli("rig " + mesh + " -o"), 1, {"-o"}); }
    SECTION("no subcommand") { check_one_line(run_cli(""), 1, {"autorig --help"}); }
    SECTION("unknown subcommand") { check_one_line(run_cli("rgi " + mesh), 1, {"'rgi'", "rig", "batch", "preview"}); }
    SECTION("help and version are no errors") {
        CHECK(run_cli("--help").exit_code == 0);
        CHECK(run_cli("rig --help").exit_code == 0);
        const auto v = run_cli("--version");
        CHECK(v.exit_code == 0);
        CHECK(v.err.find("error") == std::string::npos);
    }
}
