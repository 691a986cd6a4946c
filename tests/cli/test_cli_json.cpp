// --json has one shape for every subcommand (docs/cli.md): `version`, `input`, `outputs`,
// `warnings`, `errors`; an error is an object on stdout as well as the line on stderr; bad
// option values exit 2, usage errors 1; malformed reports are named with the field.
#include "test_util.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;
using namespace autorig::test;
using nlohmann::json;

namespace {

std::string fresh_dir(const std::string& name) { return fresh_out_dir("cli_json/" + name); }

// The common fields, with `input` as given ("" for null) and no errors.
void check_common(const json& j, const std::string& input) {
    INFO(j.dump());
    CHECK(j["version"].is_string());
    if (input.empty())
        CHECK(j["input"].is_null());
    else
        CHECK(j["input"] == input);
    CHECK(j["outputs"].is_array());
    CHECK(j["warnings"].is_array());
    REQUIRE(j["errors"].is_array());
    CHECK(j["errors"].empty());
}

// One line on stderr, and with --json the same error as an object on stdout.
json check_error(const CliResult& r, int exit_code, const std::string& kind) {
    INFO(r.err << r.out);
    CHECK(r.exit_code == exit_code);
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    CHECK(r.err.rfind("autorig: error: ", 0) == 0);
    CHECK(r.err.find("json.exception") == std::string::npos);
    const json j = json::parse(r.out);
    CHECK(j["outputs"].empty());
    REQUIRE(j["errors"].size() == 1);
    CHECK(j["errors"][0]["exit_code"] == exit_code);
    CHECK(j["errors"][0]["kind"] == kind);
    const std::string message = j["errors"][0]["message"];
    CHECK(r.err.find(message) != std::string::npos);
    return j;
}

// The example humanoid, written once for the cases below.
std::string example_mesh() {
    static const std::string path = [] {
        const std::string p = out("cli_json/humanoid.obj");
        fs::create_directories(fs::path(p).parent_path());
        REQUIRE(run_cli("example -o " + quote(p) + " -q").exit_code == 0);
        return p;
    }();
    return path;
}

} // namespace

TEST_CASE("cli json: every subcommand's object starts with version, input, outputs, warnings, errors") {
    const std::string d = fresh_dir("shape");
    const std::string mesh = example_mesh();
    SECTION("example") {
        const std::string obj = d + "/h.obj", joints = d + "/h.joints.json";
        const auto r = run_cli("example -o " + quote(obj) + " --joints-out " + quote(joints) + " --json");
        REQUIRE(r.exit_code == 0);
        const json j = json::parse(r.out);
        check_common(j, "");
        CHECK(j["outputs"] == json::array({obj, joints}));
    }
    SECTION("info") {
        const auto r = run_cli("info " + quote(mesh) + " --json");
        REQUIRE(r.exit_code == 0);
        const json j = json::parse(r.out);
        check_common(j, mesh);
        CHECK(j["outputs"].empty());
        CHECK(j["vertices"].get<int>() > 0);
    }
    SECTION("skeletonize") {
        const std::string sk = d + "/auto.json";
        const auto r = run_cli("skeletonize " + quote(mesh) + " -o " + quote(sk) + " --json");
        REQUIRE(r.exit_code == 0);
        const json j = json::parse(r.out);
        check_common(j, mesh);
        CHECK(j["outputs"] == json::array({sk}));
    }
    SECTION("embed") {
        const std::string joints = d + "/joints.json";
        const auto r = run_cli("embed " + quote(mesh) + " -s human -o " + quote(joints) + " --json");
        REQUIRE(r.exit_code == 0);
        const json j = json::parse(r.out);
        check_common(j, mesh);
        CHECK(j["outputs"] == json::array({joints}));
    }
    SECTION("rig, then preview and eval of the rig") {
        const std::string glb = d + "/h.glb";
        auto r = run_cli("rig " + quote(mesh) + " -s human -o " + quote(glb) + " --json");
        REQUIRE(r.exit_code == 0);
        json j = json::parse(r.out);
        check_common(j, mesh);
        CHECK(j["outputs"] == json::array({glb}));
        CHECK(j["reuse"].is_null());
        const std::string png = d + "/h.png";
        r = run_cli("preview " + quote(glb) + " -o " + quote(png) + " --size 64 --json");
        REQUIRE(r.exit_code == 0);
        j = json::parse(r.out);
        check_common(j, glb);
        CHECK(j["outputs"] == json::array({png}));
        // eval without a reference is an error, in the same shape.
        r = run_cli("eval " + quote(glb) + " --reference " + quote(d + "/none") + " --json");
        j = check_error(r, 2, "input");
        CHECK(j["input"] == glb);
    }
    SECTION("batch: the summary line") {
        fs::create_directories(d + "/in");
        fs::copy_file(mesh, d + "/in/h.obj");
        const std::string report = d + "/report.json";
        const auto r = run_cli("batch " + quote(d + "/in") + " -o " + quote(d + "/rigged") + " -s human --report " +
                                   quote(report) + " --json",
                               300);
        REQUIRE(r.exit_code == 0);
        std::istringstream lines(r.out);
        std::string line, last;
        while (std::getline(lines, line)) last = line;
        const json j = json::parse(last);
        CHECK(j["event"] == "summary");
        check_common(j, d + "/in");
        CHECK(j["outputs"] == json::array({d + "/rigged/h.glb", report}));
    }
}

TEST_CASE("cli json: an error is one line on stderr and an object on stdout") {
    const std::string d = fresh_dir("errors");
    SECTION("missing input") {
        const std::string missing = d + "/missing.obj";
        const json j =
            check_error(run_cli("rig " + quote(missing) + " -o " + quote(d + "/x.glb") + " --json"), 2, "input");
        CHECK(j["input"] == missing);
        CHECK(j["version"].is_string());
        CHECK(j["warnings"].is_array());
        CHECK(fs::is_empty(d));
    }
    SECTION("output path equal to the input") {
        const std::string mesh = d + "/shape.obj";
        fs::copy_file(data("formats/shape.obj"), mesh);
        check_error(run_cli("rig " + quote(mesh) + " -o " + quote(mesh) + " --json"), 4, "output");
    }
    SECTION("a usage error with --json") {
        const auto r = run_cli("rig " + quote(data("formats/shape.obj")) + " -o x.glb --colour --json");
        CHECK(r.exit_code == 1);
        const json j = json::parse(r.out);
        CHECK(j["errors"][0]["kind"] == "usage");
    }
}

TEST_CASE("cli json: under --strict a rig that needs review has its error in the object") {
    if (!require_shared("characters")) return;
    const std::string d = fresh_dir("strict");
    const std::string fox = shared_data("characters/fox.obj"), glb = d + "/fox.glb";
    // The human template on a four-legged character: a wrong rig the review flags.
    const auto r = run_cli("rig " + quote(fox) + " -s human --up y --forward z --strict --json -o " + quote(glb), 300);
    CHECK(r.exit_code == 3);
    const json j = json::parse(r.out);
    CHECK(j["outputs"] == json::array({glb})); // written for the person who looks at it
    CHECK(j["review"]["needed"] == true);
    REQUIRE(j["errors"].size() == 1);
    CHECK(j["errors"][0]["exit_code"] == 3);
    CHECK(j["errors"][0]["kind"] == "rig");
    CHECK(r.err.find(j["errors"][0]["message"].get<std::string>()) != std::string::npos);
}

TEST_CASE("cli json: bad option values exit 2, usage errors stay 1") {
    const std::string mesh = quote(data("formats/shape.obj"));
    for (const std::string& bad :
         {"--max-influences 99", "--max-influences abc", "-j -3", "--format fbx", "--up sideways"}) {
        INFO(bad);
        const auto r = run_cli("rig " + mesh + " -o " + quote(out("cli_json_bad.glb")) + " " + bad);
        CHECK(r.exit_code == 2);
        CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
        CHECK(r.err.rfind("autorig: error: ", 0) == 0);
        CHECK_FALSE(fs::exists(out("cli_json_bad.glb")));
    }
    CHECK(run_cli("eval x.glb --reference y --tolerance abc").exit_code == 2); // refused before the files
    CHECK(run_cli("skeletonize " + mesh + " -o s.json --tolerance -1").exit_code == 2);
    CHECK(run_cli("rig " + mesh + " -o x.glb --no-such-option").exit_code == 1);
    CHECK(run_cli("rig " + mesh).exit_code == 1);
}

TEST_CASE("cli json: rig --reuse --json counts the joints kept and placed afresh") {
    const std::string d = fresh_dir("reuse");
    const std::string mesh = example_mesh();
    const std::string old_rig = d + "/old.glb", new_rig = d + "/new.glb";
    REQUIRE(run_cli("rig " + quote(mesh) + " -s auto -o " + quote(old_rig) + " -q").exit_code == 0);
    const auto r = run_cli("rig " + quote(mesh) + " --reuse " + quote(old_rig) + " -o " + quote(new_rig) + " --json");
    REQUIRE(r.exit_code == 0);
    const json j = json::parse(r.out);
    check_common(j, mesh);
    REQUIRE(j["reuse"].is_object());
    const int kept = j["reuse"]["kept"], placed = j["reuse"]["placed"];
    CHECK(kept + placed == j["counts"]["joints"].get<int>());
    CHECK(kept > 0); // the same mesh: every joint's surroundings are unchanged
}

TEST_CASE("cli json: report merge --json prints the merged summary") {
    const std::string d = fresh_dir("merge");
    auto report = [&](const std::string& name, const std::string& input, const json& wall) {
        json j{{"version", "test"},
               {"summary", {{"files", 1}, {"wall_seconds", wall}}},
               {"files", json::array({{{"input", input}, {"status", "ok"}, {"seconds", 1.5}}})}};
        std::ofstream(d + "/" + name) << j.dump();
        return d + "/" + name;
    };
    const std::string a = report("a.json", "a.obj", 2.0), b = report("b.json", "b.obj", 3.0);
    SECTION("to stdout") {
        const auto r = run_cli("report merge " + quote(a) + " " + quote(b) + " --json");
        REQUIRE(r.exit_code == 0);
        const json j = json::parse(r.out);
        check_common(j, "");
        CHECK(j["outputs"].empty());
        CHECK(j["summary"]["files"] == 2);
        CHECK(j["summary"]["ok"] == 2);
        CHECK(j["summary"]["wall_seconds"] == 3.0);
        CHECK(j["report"]["files"].size() == 2);
    }
    SECTION("to a file") {
        const std::string merged = d + "/merged.json";
        const auto r = run_cli("report merge " + quote(a) + " " + quote(b) + " -o " + quote(merged) + " --json");
        REQUIRE(r.exit_code == 0);
        const json j = json::parse(r.out);
        CHECK(j["outputs"] == json::array({merged}));
        CHECK(j["summary"]["files"] == 2);
        CHECK(json::parse(read_text(merged))["files"].size() == 2);
    }
    SECTION("a field of the wrong type is exit 2, naming the file and the field") {
        const std::string bad = report("bad.json", "c.obj", "3 s");
        const auto r = run_cli("report merge " + quote(a) + " " + quote(bad));
        INFO(r.err);
        CHECK(r.exit_code == 2);
        CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
        CHECK(r.err.find(bad + ": summary.wall_seconds is string, not a number") != std::string::npos);
        CHECK(r.err.find("json.exception") == std::string::npos);
        std::ofstream(bad) << R"({"summary": {}, "files": [{"input": "c.obj", "status": "ok", "seconds": "1"}]})";
        const auto s = run_cli("report merge " + quote(bad));
        CHECK(s.exit_code == 2);
        CHECK(s.err.find(bad + ": files[0].seconds is string, not a number") != std::string::npos);
    }
}
