// Hostile paths (issue 33): devices, FIFOs and links to them as any input or output, an absurd
// thread count. Each is one error line and its exit code, quickly, or a clearly capped run; a
// device is never read and never replaced.
#include "test_util.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sys/stat.h>

namespace fs = std::filesystem;
using namespace autorig::test;

namespace {

std::string fresh_dir(const std::string& name) { return fresh_out_dir("hostile/" + name); }

std::string example_mesh(const std::string& dir) {
    const std::string mesh = dir + "/humanoid.obj";
    REQUIRE(run_cli("example -o " + quote(mesh) + " -q").exit_code == 0);
    return mesh;
}

// Exit code and one line naming the path and saying it is not a regular file, within a few
// seconds (a device would read forever, a FIFO block in open()).
void check_refused(const std::string& args, const std::string& path, int code) {
    INFO(args);
    const auto start = std::chrono::steady_clock::now();
    const CliResult r = run_cli(args, 30);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    CHECK(r.exit_code == code);
    CHECK(secs < 20);
    CHECK(r.err.find(path) != std::string::npos);
    CHECK(r.err.find("not a regular file") != std::string::npos);
}

} // namespace

TEST_CASE("hostile files: devices, FIFOs and links to them are refused as inputs") {
    const std::string d = fresh_dir("inputs");
    const std::string mesh = example_mesh(d);
    const std::string zero = d + "/zero.obj", random = d + "/random.json", fifo = d + "/fifo.obj",
                      fifo_bvh = d + "/walk.bvh";
    fs::create_symlink("/dev/zero", zero);
    fs::create_symlink("/dev/urandom", random);
    REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
    REQUIRE(::mkfifo(fifo_bvh.c_str(), 0600) == 0);
    const std::string o = " -o " + quote(d + "/out.glb") + " -q";
    check_refused("rig " + quote(zero) + o, zero, 2);
    check_refused("rig " + quote(fifo) + o, fifo, 2);
    check_refused("info " + quote(fifo), fifo, 2);
    check_refused("rig " + quote(mesh) + " --skeleton " + quote(random) + o, random, 2);
    check_refused("rig " + quote(mesh) + " --joints " + quote(random) + o, random, 2);
    check_refused("rig " + quote(mesh) + " --motion " + quote(fifo_bvh) + o, fifo_bvh, 2);
    check_refused("rig " + quote(mesh) + " --penalty-weights " + quote(random) + o, random, 2);
    CHECK_FALSE(fs::exists(d + "/out.glb"));
}

TEST_CASE("hostile files: outputs onto devices and links to them are refused, links to files written through") {
    const std::string d = fresh_dir("outputs");
    const std::string mesh = example_mesh(d);
    const std::string null_link = d + "/null.glb", fifo = d + "/fifo.json", dangling = d + "/dangling.glb";
    fs::create_symlink("/dev/null", null_link);
    REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
    fs::create_symlink(d + "/no/such/place.glb", dangling);
    check_refused("rig " + quote(mesh) + " -o " + quote(null_link) + " -q", null_link, 4);
    check_refused("embed " + quote(mesh) + " -o " + quote(fifo) + " -q", fifo, 4);
    check_refused("rig " + quote(mesh) + " -o " + quote(dangling) + " -q", dangling, 4);
    // The device and the FIFO are still what they were.
    struct stat st {};
    REQUIRE(::stat("/dev/null", &st) == 0);
    CHECK(S_ISCHR(st.st_mode));
    CHECK(fs::is_symlink(null_link));
    REQUIRE(::stat(fifo.c_str(), &st) == 0);
    CHECK(S_ISFIFO(st.st_mode));
    // A link to a regular file: the file gets the rig, the link stays a link.
    const std::string target = d + "/target.glb", link = d + "/link.glb";
    std::ofstream(target) << "old";
    fs::create_symlink(target, link);
    REQUIRE(run_cli("rig " + quote(mesh) + " -o " + quote(link) + " -q").exit_code == 0);
    CHECK(fs::is_symlink(link));
    CHECK(fs::file_size(target) > 1000);
}

TEST_CASE("hostile files: a batch reports a FIFO among its inputs as failed and rigs the rest") {
    const std::string d = fresh_dir("batch");
    const std::string in = d + "/in";
    fs::create_directories(in);
    const std::string mesh = example_mesh(d);
    fs::copy_file(mesh, in + "/good.obj");
    REQUIRE(::mkfifo((in + "/stuck.obj").c_str(), 0600) == 0);
    const std::string report = d + "/report.json";
    const CliResult r =
        run_cli("batch " + quote(in) + " -o " + quote(d + "/out") + " -q --report " + quote(report), 120);
    CHECK(r.exit_code == 3);
    std::ifstream rs(report);
    const auto j = nlohmann::json::parse(rs);
    CHECK(j["summary"]["ok"] == 1);
    CHECK(j["summary"]["failed"] == 1);
    for (const auto& f : j["files"])
        if (f["input"].get<std::string>().find("stuck.obj") != std::string::npos) {
            CHECK(f["exit_code"] == 2);
            CHECK(f["error"].get<std::string>().find("not a regular file") != std::string::npos);
        }
}

TEST_CASE("hostile files: an absurd thread count is capped, said, and gives the same rig") {
    const std::string d = fresh_dir("threads");
    const std::string mesh = example_mesh(d);
    const CliResult capped = run_cli("rig " + quote(mesh) + " -o " + quote(d + "/many.glb") + " -j 100000");
    CHECK(capped.exit_code == 0);
    CHECK(capped.err.find("at most 256 threads") != std::string::npos);
    REQUIRE(run_cli("rig " + quote(mesh) + " -o " + quote(d + "/one.glb") + " -j 1 -q").exit_code == 0);
    std::ifstream a(d + "/many.glb", std::ios::binary), b(d + "/one.glb", std::ios::binary);
    const std::string sa((std::istreambuf_iterator<char>(a)), {}), sb((std::istreambuf_iterator<char>(b)), {});
    CHECK(sa == sb);
}

TEST_CASE("hostile files: huge skeletons, far joints and oversized previews are refused up front") {
    const std::string d = fresh_dir("bounds");
    const std::string mesh = example_mesh(d);
    auto chain = [&](const std::string& name, int n, double step) {
        std::ofstream f(d + "/" + name);
        f << "root 0 0 0 -1\n";
        for (int i = 1; i < n; ++i)
            f << "j" << i << " 0 " << i * step << " 0 " << (i == 1 ? "root" : "j" + std::to_string(i - 1)) << "\n";
        return d + "/" + name;
    };
    const std::string o = " -o " + quote(d + "/out.glb") + " -q";
    struct Case {
        std::string args, words;
    };
    const std::string huge = chain("huge.txt", 100000, 1e-5), big = chain("big.txt", 300, 1e-3);
    std::ofstream(d + "/far.txt") << "root 0 0 0 -1\nj1 0 1e308 0 root\n";
    for (const Case& c : {Case{"rig " + quote(mesh) + " -s " + quote(huge) + o, "more than the 4096"},
                          Case{"rig " + quote(mesh) + " -s " + quote(big) + o, "more than the 256"},
                          Case{"rig " + quote(mesh) + " -s " + quote(d + "/far.txt") + o, "out of range"}}) {
        INFO(c.args);
        const auto start = std::chrono::steady_clock::now();
        const CliResult r = run_cli(c.args, 60);
        CHECK(r.exit_code == 2);
        CHECK(r.err.find(c.words) != std::string::npos);
        CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() < 10);
    }
    REQUIRE(run_cli("rig " + quote(mesh) + " -o " + quote(d + "/rig.glb") + " -q").exit_code == 0);
    const std::string p = "preview " + quote(d + "/rig.glb") + " -o " + quote(d + "/p.png") + " -q";
    CliResult r = run_cli(p + " --views front,front");
    CHECK(r.exit_code == 2);
    CHECK(r.err.find("twice") != std::string::npos);
    r = run_cli(p + " --views front,side,top --size 8192");
    CHECK(r.exit_code == 2);
    CHECK(r.err.find("million pixels") != std::string::npos);
    CHECK_FALSE(fs::exists(d + "/p.png"));
}

TEST_CASE("hostile files: NaN normals and texture coordinates are dropped, not the file") {
    const std::string d = fresh_dir("nan_attributes");
    const std::string mesh = example_mesh(d), with_nan = d + "/nan_attributes.obj";
    {
        std::ifstream in(mesh);
        std::ofstream f(with_nan);
        f << "vn nan 0 0\nvt inf 0\nvn 0 -inf 1\n" << in.rdbuf();
    }
    const CliResult r = run_cli("info " + quote(with_nan) + " --json");
    REQUIRE(r.exit_code == 0);
    const auto j = nlohmann::json::parse(r.out);
    CHECK_FALSE(j["has_normals"].get<bool>());
    CHECK_FALSE(j["has_uvs"].get<bool>());
    CHECK(j["vertices"].get<int>() > 100);
}

TEST_CASE("hostile files: bytes that are not UTF-8 in names and messages never cost a report") {
    const std::string d = fresh_dir("utf8");
    const std::string mesh = example_mesh(d);
    fs::create_directories(d + "/in");
    const std::string latin1 = d + "/in/caf\xe9.obj"; // Latin-1 e-acute: not UTF-8
    fs::copy_file(mesh, latin1);
    const std::string report = d + "/report.json";
    CliResult r = run_cli("batch " + quote(d + "/in") + " -o " + quote(d + "/out") + " -q --report " + quote(report));
    CHECK(r.exit_code == 0);
    std::ifstream rs(report);
    const auto j = nlohmann::json::parse(rs); // valid JSON, the name's byte replaced
    CHECK(j["summary"]["ok"] == 1);
    r = run_cli("rig " + quote(latin1) + " -o " + quote(d + "/rig.glb") + " --json");
    CHECK(r.exit_code == 0);
    CHECK_NOTHROW(nlohmann::json::parse(r.out));
    // A UTF-16 joints file: its parse error, with the file's bytes in it, is still valid JSON.
    const std::string utf16 = d + "/joints.json";
    {
        std::ofstream f(utf16, std::ios::binary);
        const std::string text = "{\"joints\": []}";
        f << "\xff\xfe";
        for (char c : text) f << c << '\0';
    }
    r = run_cli("rig " + quote(mesh) + " --joints " + quote(utf16) + " -o " + quote(d + "/x.glb") + " --json");
    CHECK(r.exit_code == 2);
    const auto e = nlohmann::json::parse(r.out);
    CHECK_FALSE(e["errors"].empty());
}

TEST_CASE("hostile files: no input overwritten, every destination checked first, long names, file-size limits") {
    const std::string d = fresh_dir("output_gaps");
    const std::string mesh = example_mesh(d), rig = d + "/rig.glb";
    REQUIRE(run_cli("rig " + quote(mesh) + " -o " + quote(rig) + " -q").exit_code == 0);
    const auto size = fs::file_size(rig);
    // --reuse old.glb -o old.glb, and learn onto an example's reference file.
    CHECK(run_cli("rig " + quote(mesh) + " --reuse " + quote(rig) + " -o " + quote(rig) + " -q").exit_code == 4);
    CHECK(fs::file_size(rig) == size);
    std::ofstream(d + "/humanoid.joints.json") << "{}";
    std::ofstream(d + "/humanoid.map.json") << "{}";
    CHECK(run_cli("learn " + quote(mesh) + " " + quote(mesh) + " -o " + quote(d + "/humanoid.joints.json") + " -q")
              .exit_code == 4);
    // A preview or report that cannot be written stops the run before anything is written.
    const std::string fresh = d + "/fresh.glb";
    CHECK(run_cli("rig " + quote(mesh) + " -o " + quote(fresh) + " --preview " + quote(d + "/no/dir/p.png") + " -q")
              .exit_code == 4);
    CHECK_FALSE(fs::exists(fresh));
    fs::create_directories(d + "/in");
    fs::copy_file(mesh, d + "/in/a.obj");
    CHECK(run_cli("batch " + quote(d + "/in") + " -o " + quote(d + "/out") + " -q --report " +
                  quote(d + "/no/dir/r.json"))
              .exit_code == 4);
    CHECK_FALSE(fs::exists(d + "/out/a.glb"));
    // A legal 250-byte name.
    const std::string long_name = d + "/" + std::string(246, 'a') + ".glb";
    CHECK(run_cli("rig " + quote(mesh) + " -o " + quote(long_name) + " -q").exit_code == 0);
    CHECK(fs::exists(long_name));
    // Past `ulimit -f`: exit 4, no temporary left behind.
    const std::string capped = d + "/capped.glb";
    const std::string cmd =
        "sh -c " + quote("ulimit -f 64; exec " + std::string(AUTORIG_CLI) + " rig " + mesh + " -o " + capped + " -q") +
        " 2>/dev/null";
    const int status = std::system(cmd.c_str());
    CHECK(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 4);
    CHECK_FALSE(fs::exists(capped));
    for (const auto& e : fs::directory_iterator(d))
        CHECK(e.path().filename().string().find(".tmp-") == std::string::npos);
}
