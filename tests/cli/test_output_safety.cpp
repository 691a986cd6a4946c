// Output safety: never overwrite the input, files appear whole or not at all, an
// unwritable destination is exit 4 with nothing left behind (docs/security.md).
#include "test_util.h"

#include "autorig/core/errors.h"
#include "autorig/core/file_util.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

namespace fs = std::filesystem;
using namespace autorig::test;

namespace {

std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

void spit(const std::string& path, const std::string& bytes) {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f << bytes;
}

// A fresh empty folder under the test output.
std::string fresh_dir(const std::string& name) {
    const std::string d = out("output_safety/" + name);
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}

std::vector<std::string> entries(const std::string& dir) {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
}

// The cube of data/formats/shape.obj with a two-joint skeleton inside it, in mesh space,
// so `rig --joints` (weights only) gets all the way to writing.
std::string write_joints(const std::string& dir) {
    const std::string p = dir + "/shape.joints.json";
    spit(p, R"({"name": "stick", "space": "mesh", "joints": [
  {"name": "root", "parent": null, "position": [0.5, 0.5, 0.2]},
  {"name": "tip", "parent": "root", "position": [0.5, 0.5, 0.8]}]})");
    return p;
}

} // namespace

TEST_CASE("output safety: rig works into a writable folder (the control case)") {
    const std::string d = fresh_dir("control");
    const std::string joints = write_joints(d);
    const auto r = run_cli("rig " + quote(data("formats/shape.obj")) + " --joints " + quote(joints) + " -o " +
                           quote(d + "/out.glb"));
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    CHECK(fs::file_size(d + "/out.glb") > 100);
    // only the joints file and the result: no temporary left over
    CHECK(entries(d) == std::vector<std::string>{"out.glb", "shape.joints.json"});
}

TEST_CASE("output safety: output equal to the input is refused with exit 4, input untouched") {
    const std::string d = fresh_dir("same");
    const std::string joints = write_joints(d);
    const std::string input = d + "/shape.glb";
    fs::copy_file(data("formats/shape.glb"), input);
    const std::string before = slurp(input);
    // the same path, another spelling of it, and a hard link to the same file
    fs::create_directories(d + "/sub");
    fs::create_hard_link(input, d + "/link.glb");
    for (const std::string& output : {input, d + "/sub/../shape.glb", d + "/link.glb"}) {
        INFO(output);
        const auto r = run_cli("rig " + quote(input) + " --joints " + quote(joints) + " -o " + quote(output));
        CHECK(r.exit_code == 4);
        CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
        CHECK(r.err.find("input") != std::string::npos);
        CHECK(slurp(input) == before);
    }
    CHECK(entries(d) == std::vector<std::string>{"link.glb", "shape.glb", "shape.joints.json", "sub"});
}

TEST_CASE("output safety: unwritable destinations are exit 4, nothing half-written") {
    const std::string d = fresh_dir("unwritable");
    const std::string joints = write_joints(d);
    const std::string input = d + "/shape.obj";
    fs::copy_file(data("formats/shape.obj"), input);
    const std::string before = slurp(input);
    spit(d + "/file.txt", "a regular file, not a folder\n");
    fs::create_directories(d + "/already-a-folder.glb");
    // Tests may run as root, where permissions do not stop a write; use destinations
    // that nobody can write: below a regular file, inside /proc, a missing folder, a folder.
    const std::vector<std::string> outputs = {d + "/file.txt/out.glb", "/proc/autorig-test-out.glb",
                                              d + "/missing/deeper/out.glb", d + "/already-a-folder.glb"};
    for (const std::string& output : outputs) {
        INFO(output);
        const auto r = run_cli("rig " + quote(input) + " --joints " + quote(joints) + " -o " + quote(output));
        INFO(r.err);
        CHECK(r.exit_code == 4);
        CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
        CHECK(r.err.find(output) != std::string::npos);
        CHECK_FALSE(fs::is_regular_file(output));
    }
    CHECK(slurp(input) == before);
    CHECK(slurp(d + "/file.txt") == "a regular file, not a folder\n");
    CHECK(fs::is_empty(d + "/already-a-folder.glb"));
    CHECK(entries(d) == std::vector<std::string>{"already-a-folder.glb", "file.txt", "shape.joints.json", "shape.obj"});
}

TEST_CASE("write_atomically: a failing writer leaves the old file and no temporary") {
    const std::string d = fresh_dir("atomic");
    const std::string target = d + "/result.txt";
    spit(target, "old content\n");
    CHECK_THROWS_AS(autorig::write_atomically(target,
                                              [](const std::string& tmp) {
                                                  spit(tmp, "half of the new");
                                                  throw autorig::OutputError("simulated failure half-way");
                                              }),
                    autorig::OutputError);
    CHECK(slurp(target) == "old content\n");
    CHECK(entries(d) == std::vector<std::string>{"result.txt"});

    // A writer that writes nothing is an error too, not an empty file.
    CHECK_THROWS_AS(autorig::write_atomically(d + "/nothing.txt", [](const std::string&) {}), autorig::OutputError);
    CHECK(entries(d) == std::vector<std::string>{"result.txt"});

    // Success replaces the content whole; the temporary is gone.
    autorig::write_file_atomically(target, "new content\n");
    CHECK(slurp(target) == "new content\n");
    CHECK(entries(d) == std::vector<std::string>{"result.txt"});
}

TEST_CASE("check_output_not_input: same file by path, spelling or inode, others pass") {
    const std::string d = fresh_dir("same_check");
    const std::string a = d + "/a.obj";
    spit(a, "v 0 0 0\n");
    fs::create_directories(d + "/sub");
    CHECK_THROWS_AS(autorig::check_output_not_input(a, a), autorig::OutputError);
    CHECK_THROWS_AS(autorig::check_output_not_input(a, d + "/sub/../a.obj"), autorig::OutputError);
    CHECK_THROWS_AS(autorig::check_output_not_input(a, d + "/./a.obj"), autorig::OutputError);
    fs::create_symlink(a, d + "/sym.obj");
    CHECK_THROWS_AS(autorig::check_output_not_input(a, d + "/sym.obj"), autorig::OutputError);
    CHECK_NOTHROW(autorig::check_output_not_input(a, d + "/b.glb"));
    CHECK_NOTHROW(autorig::check_output_not_input(a, d + "/sub/a.obj"));
}
