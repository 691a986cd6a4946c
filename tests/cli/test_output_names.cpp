// Output names (issue 31): an output is written in the format its extension names, or
// refused in one line before any work; the same report merged twice is refused.
#include "test_util.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;
using namespace autorig::test;

namespace {

std::string fresh_dir(const std::string& name) { return fresh_out_dir("output_names/" + name); }

void check_one_line(const CliResult& r, int exit_code, const std::vector<std::string>& words) {
    INFO(r.err);
    CHECK(r.exit_code == exit_code);
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    CHECK(r.err.rfind("autorig: error: ", 0) == 0);
    for (const std::string& w : words) {
        INFO(w);
        CHECK(r.err.find(w) != std::string::npos);
    }
}

// A shard report as `batch --report` writes it: one failed file and one rigged one.
std::string write_report(const std::string& path, const std::string& name, const std::string& rigged) {
    nlohmann::json files = nlohmann::json::array();
    files.push_back({{"input", name + "_bad.obj"},
                     {"output", nullptr},
                     {"status", "failed"},
                     {"exit_code", 2},
                     {"error", name + "_bad.obj: empty file"},
                     {"seconds", 0.01},
                     {"options_source", "defaults"},
                     {"skeleton", "detect"},
                     {"template", nullptr},
                     {"counts", {{"vertices", 0}, {"triangles", 0}}},
                     {"times", nlohmann::json::object()},
                     {"warnings", nlohmann::json::array()}});
    files.push_back({{"input", name + ".obj"},
                     {"output", rigged},
                     {"status", "ok"},
                     {"exit_code", 0},
                     {"error", nullptr},
                     {"seconds", 0.5},
                     {"options_source", "defaults"},
                     {"skeleton", "detect"},
                     {"template", "human"},
                     {"counts", {{"vertices", 8}, {"triangles", 12}, {"joints", 2}}},
                     {"times", {{"load", 0.1}}},
                     {"warnings", {"a warning"}}});
    const nlohmann::json j{{"version", "test"},
                           {"summary", {{"files", 2}, {"ok", 1}, {"failed", 1}, {"wall_seconds", 1.0}}},
                           {"files", files}};
    return write_text(path, j.dump(2));
}

// A small rig, weights only on data/formats/shape.obj, for the preview and the report page.
std::string rig_shape(const std::string& dir) {
    const std::string joints = write_text(dir + "/stick.json", R"({"name": "stick", "space": "mesh", "joints": [
  {"name": "root", "parent": null, "position": [0.5, 0.5, 0.2]},
  {"name": "tip", "parent": "root", "position": [0.5, 0.5, 0.8]}]})");
    const std::string glb = dir + "/shape.glb";
    const auto r =
        run_cli("rig " + quote(data("formats/shape.obj")) + " --joints " + quote(joints) + " -o " + quote(glb) + " -q");
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    return glb;
}

} // namespace

TEST_CASE("output names: report merge refuses a report given twice") {
    const std::string d = fresh_dir("merge_twice");
    const std::string a = write_report(d + "/a.json", "a", "a.glb");
    const std::string b = write_report(d + "/b.json", "b", "b.glb");
    fs::create_directories(d + "/sub");
    for (const std::string& again : {a, d + "/sub/../a.json"}) {
        INFO(again);
        const auto r =
            run_cli("report merge " + quote(a) + " " + quote(b) + " " + quote(again) + " -o " + quote(d + "/all.json"));
        check_one_line(r, 2, {"given twice", "argument 1 and 3"});
        CHECK_FALSE(fs::exists(d + "/all.json"));
    }
    const auto ok = run_cli("report merge " + quote(a) + " " + quote(b));
    INFO(ok.err);
    REQUIRE(ok.exit_code == 0);
    CHECK(nlohmann::json::parse(ok.out)["summary"]["files"] == 4);
}

TEST_CASE("output names: report merge writes JSON, CSV or HTML by -o's extension, refuses others") {
    const std::string d = fresh_dir("merge_formats");
    const std::string glb = rig_shape(d);
    const std::string a = write_report(d + "/a.json", "a", glb);
    const std::string b = write_report(d + "/b.json", "b", glb);
    const std::string both = quote(a) + " " + quote(b);

    REQUIRE(run_cli("report merge " + both + " -o " + quote(d + "/all.json")).exit_code == 0);
    CHECK(nlohmann::json::parse(read_text(d + "/all.json"))["summary"]["files"] == 4);

    REQUIRE(run_cli("report merge " + both + " -o " + quote(d + "/all.csv")).exit_code == 0);
    const std::string csv = read_text(d + "/all.csv");
    CHECK(csv.rfind("input,status,exit_code,", 0) == 0);
    CHECK(std::count(csv.begin(), csv.end(), '\n') == 5);

    const auto html = run_cli("report merge " + both + " -o " + quote(d + "/ALL.HTML"));
    INFO(html.err);
    REQUIRE(html.exit_code == 0);
    const std::string page = read_text(d + "/ALL.HTML");
    CHECK(page.find("<html") != std::string::npos);
    for (const char* input : {"a.obj", "b.obj", "a_bad.obj", "b_bad.obj"}) CHECK(page.find(input) != std::string::npos);
    CHECK(page.find("data:image/png;base64,") != std::string::npos); // the rigged file's thumbnail

    check_one_line(run_cli("report merge " + both + " -o " + quote(d + "/all.txt")), 2,
                   {d + "/all.txt", ".json, .csv or .html"});
    CHECK_FALSE(fs::exists(d + "/all.txt"));
}

TEST_CASE("output names: batch -o with a report's name is refused with a pointer to --report") {
    const std::string d = fresh_dir("batch_o");
    fs::create_directories(d + "/in");
    fs::copy_file(data("formats/shape.obj"), d + "/in/shape.obj");
    for (const std::string name : {"all.html", "all.json", "all.csv"}) {
        INFO(name);
        const auto r = run_cli("batch " + quote(d + "/in") + " -o " + quote(d + "/" + name) + " -q");
        check_one_line(r, 2, {"--report " + d + "/" + name, "folder"});
        CHECK_FALSE(fs::exists(d + "/" + name));
    }
}

TEST_CASE("output names: preview writes JPEG for .jpg and .jpeg, refuses what it cannot write") {
    const std::string d = fresh_dir("preview");
    const std::string glb = rig_shape(d);
    for (const std::string name : {"shape.jpg", "shape.JPEG"}) {
        INFO(name);
        const auto r = run_cli("preview " + quote(glb) + " -o " + quote(d + "/" + name) + " --size 64");
        INFO(r.err);
        REQUIRE(r.exit_code == 0);
        const std::string bytes = read_text(d + "/" + name);
        REQUIRE(bytes.size() > 100);
        CHECK(bytes.compare(0, 3, "\xFF\xD8\xFF") == 0);            // SOI and a marker
        CHECK(bytes.compare(bytes.size() - 2, 2, "\xFF\xD9") == 0); // EOI
    }
    const auto png = run_cli("preview " + quote(glb) + " -o " + quote(d + "/shape.png") + " --size 64");
    REQUIRE(png.exit_code == 0);
    CHECK(read_text(d + "/shape.png").compare(0, 8, "\x89PNG\r\n\x1a\n") == 0);

    for (const std::string name : {"shape.bmp", "shape"}) {
        INFO(name);
        check_one_line(run_cli("preview " + quote(glb) + " -o " + quote(d + "/" + name)), 2,
                       {d + "/" + name + ": cannot write", ".png, .jpg or .jpeg"});
        CHECK_FALSE(fs::exists(d + "/" + name));
    }
    // rig --preview: refused before the rigging, so no rig is written either.
    const auto r = run_cli("rig " + quote(data("formats/shape.obj")) + " --joints " + quote(d + "/stick.json") +
                           " -o " + quote(d + "/again.glb") + " --preview " + quote(d + "/again.gif"));
    check_one_line(r, 2, {"again.gif: cannot write"});
    CHECK_FALSE(fs::exists(d + "/again.glb"));
    const auto jpg = run_cli("rig " + quote(data("formats/shape.obj")) + " --joints " + quote(d + "/stick.json") +
                             " -o " + quote(d + "/again.glb") + " --preview " + quote(d + "/again.jpg") + " -q");
    INFO(jpg.err);
    CHECK(jpg.exit_code == 0);
    CHECK(read_text(d + "/again.jpg").compare(0, 3, "\xFF\xD8\xFF") == 0);
}
