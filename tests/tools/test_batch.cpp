// autorig batch end to end: good, corrupt and unriggable files; incremental reruns;
// --force; interruption; shards; determinism across -j.
#include "test_util.h"

#include "autorig/io/gltf_export.h"
#include "autorig/tools/batch.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

namespace fs = std::filesystem;
using namespace autorig;
using namespace autorig::test;

namespace {

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

// A folder with two good characters (one in a subfolder), a corrupt file and a flat
// sheet (no inside, so it cannot be rigged).
fs::path make_input_folder(const std::string& name) {
    const fs::path root = fs::path(out(name));
    fs::remove_all(root);
    fs::create_directories(root / "sub");
    fs::copy_file(shared_data("characters/riggedfigure.obj"), root / "figure.obj");
    fs::copy_file(shared_data("pinocchio/meshes/human_male.obj"), root / "sub" / "male.obj");
    fs::copy_file(std::string(AUTORIG_TESTS_DIR) + "/bad-inputs/garbage.stl", root / "sub" / "corrupt.stl");
    std::ofstream sheet(root / "sheet.obj");
    sheet << "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n";
    return root;
}

bool glb_complete(const fs::path& p) {
    const std::string b = slurp(p);
    if (b.size() < 12 || b.compare(0, 4, "glTF") != 0) return false;
    std::uint32_t len;
    std::memcpy(&len, b.data() + 8, 4);
    return len == b.size();
}

std::size_t temp_files(const fs::path& dir) {
    std::size_t n = 0;
    for (auto& e : fs::recursive_directory_iterator(dir))
        if (e.path().filename().string().find(".tmp-") != std::string::npos) ++n;
    return n;
}

} // namespace

TEST_CASE("batch: good files rigged, bad ones reported, exit 3, reruns skip, --force redoes") {
    if (!require_shared("characters") || !require_shared("pinocchio")) return;
    const fs::path in = make_input_folder("batch_in");
    const fs::path outdir = fs::path(out("batch_out"));
    fs::remove_all(outdir);
    const std::string report = out("batch_report.json");
    auto r = run_cli(
        "batch " + quote(in.string()) + " -o " + quote(outdir.string()) + " -j2 -q --report " + quote(report), 300);
    CHECK(r.exit_code == 3);
    const auto j = nlohmann::json::parse(slurp(report));
    REQUIRE(j["files"].size() == 4);
    std::map<std::string, std::string> status;
    for (const auto& f : j["files"]) status[fs::path(f["input"].get<std::string>()).filename().string()] = f["status"];
    CHECK(status["figure.obj"] == "ok");
    CHECK(status["male.obj"] == "ok");
    CHECK(status["corrupt.stl"] == "failed");
    CHECK(status["sheet.obj"] == "failed");
    CHECK(j["summary"]["ok"] == 2);
    CHECK(j["summary"]["failed"] == 2);
    for (const auto& f : j["files"])
        if (f["status"] == "failed") CHECK_FALSE(f["error"].get<std::string>().empty());
    // Outputs mirror the tree and load back as rigs.
    REQUIRE(fs::exists(outdir / "figure.glb"));
    REQUIRE(fs::exists(outdir / "sub" / "male.glb"));
    CHECK_FALSE(fs::exists(outdir / "sub" / "corrupt.glb"));
    CHECK_FALSE(fs::exists(outdir / "sheet.glb"));
    const Rig rig = load_rigged_gltf((outdir / "figure.glb").string());
    CHECK(rig.skeleton.joints.size() > 10);

    // Rerun: the two good files are skipped.
    r = run_cli("batch " + quote(in.string()) + " -o " + quote(outdir.string()) + " -q --report " + quote(report), 300);
    CHECK(r.exit_code == 3);
    auto j2 = nlohmann::json::parse(slurp(report));
    CHECK(j2["summary"]["skipped"] == 2);
    CHECK(j2["summary"]["ok"] == 0);
    // Changed options invalidate the stamp.
    r = run_cli("batch " + quote(in.string()) + " -o " + quote(outdir.string()) + " -q --max-influences 3 --report " +
                    quote(report),
                300);
    j2 = nlohmann::json::parse(slurp(report));
    CHECK(j2["summary"]["ok"] == 2);
    // --force redoes them.
    r = run_cli("batch " + quote(in.string()) + " -o " + quote(outdir.string()) +
                    " -q --max-influences 3 --force --report " + quote(report),
                300);
    j2 = nlohmann::json::parse(slurp(report));
    CHECK(j2["summary"]["ok"] == 2);
    CHECK(j2["summary"]["skipped"] == 0);
}

TEST_CASE("batch: editing a file the options name (penalty weights) re-rigs, an untouched one is skipped") {
    if (!require_shared("pinocchio")) return;
    const fs::path in = fs::path(out("batch_files_in"));
    fs::remove_all(in);
    fs::create_directories(in);
    fs::copy_file(shared_data("pinocchio/meshes/human_half_male.obj"), in / "half.obj");
    const fs::path outdir = fs::path(out("batch_files_out"));
    fs::remove_all(outdir);
    const std::string weights = out("batch_weights.json");
    auto write_weights = [&](double short_bones) {
        std::ofstream w(weights);
        w << "{\"format\": \"autorig-penalty-weights\", \"version\": 1, \"weights\": [" << short_bones
          << ", 0.23, 0.07, 0.46, 0.14, 0.12, 0.72, 0.05, 0.33]}";
    };
    const std::string report = out("batch_files_report.json");
    const std::string cmd = "batch " + quote(in.string()) + " -o " + quote(outdir.string()) + " -q --penalty-weights " +
                            quote(weights) + " --report " + quote(report);
    write_weights(0.27);
    auto r = run_cli(cmd, 300);
    REQUIRE(r.exit_code == 0);
    CHECK(nlohmann::json::parse(slurp(report))["summary"]["ok"] == 1);
    r = run_cli(cmd, 300);
    CHECK(nlohmann::json::parse(slurp(report))["summary"]["skipped"] == 1);
    // Same path, new content: the stamp no longer matches.
    write_weights(0.30);
    r = run_cli(cmd, 300);
    REQUIRE(r.exit_code == 0);
    const auto j = nlohmann::json::parse(slurp(report));
    CHECK(j["summary"]["ok"] == 1);
    CHECK(j["summary"]["skipped"] == 0);
}

TEST_CASE("batch: -j1 and -j2 outputs are byte-identical, shards cover every file once") {
    if (!require_shared("characters") || !require_shared("pinocchio")) return;
    const fs::path in = make_input_folder("batch_det_in");
    const fs::path o1 = fs::path(out("batch_j1")), o2 = fs::path(out("batch_j2"));
    fs::remove_all(o1);
    fs::remove_all(o2);
    run_cli("batch " + quote(in.string()) + " -o " + quote(o1.string()) + " -j1 -q", 300);
    run_cli("batch " + quote(in.string()) + " -o " + quote(o2.string()) + " -j2 -q", 300);
    for (const char* f : {"figure.glb", "sub/male.glb"}) {
        INFO(f);
        REQUIRE(fs::exists(o1 / f));
        CHECK(slurp(o1 / f) == slurp(o2 / f));
    }
    std::multiset<std::string> seen;
    std::vector<std::string> reports;
    for (int k = 1; k <= 3; ++k) {
        const std::string rep = out("shard" + std::to_string(k) + ".json");
        run_cli("batch " + quote(in.string()) + " -o " + quote(out("batch_shard").c_str()) + " --shard " +
                    std::to_string(k) + "/3 -q --force --report " + quote(rep),
                300);
        const auto report = nlohmann::json::parse(slurp(rep)); // keep it alive for the loop
        for (const auto& f : report["files"]) seen.insert(f["input"].get<std::string>());
        reports.push_back(quote(rep));
    }
    CHECK(seen.size() == 4);
    for (const auto& s : seen) CHECK(seen.count(s) == 1);
    const auto merged = run_cli("report merge " + reports[0] + " " + reports[1] + " " + reports[2]);
    REQUIRE(merged.exit_code == 0);
    CHECK(nlohmann::json::parse(merged.out)["summary"]["files"] == 4);
}

TEST_CASE("batch: an interrupted run leaves no partial output and a rerun completes it") {
    if (!require_shared("characters")) return;
    const fs::path in = fs::path(out("batch_int_in"));
    fs::remove_all(in);
    fs::create_directories(in);
    for (int i = 0; i < 6; ++i)
        fs::copy_file(shared_data("characters/cesiumman.obj"), in / ("c" + std::to_string(i) + ".obj"));
    const fs::path outdir = fs::path(out("batch_int_out"));
    fs::remove_all(outdir);
    const std::string cmd = std::string(AUTORIG_CLI) + " batch " + quote(in.string()) + " -o " +
                            quote(outdir.string()) +
                            " -j2 -q >/dev/null 2>&1 & pid=$!; sleep 0.6; kill -INT $pid; wait $pid; echo $?";
    FILE* p = ::popen(cmd.c_str(), "r");
    REQUIRE(p);
    char buf[64] = {0};
    REQUIRE(std::fgets(buf, sizeof buf, p));
    ::pclose(p);
    const int code = std::atoi(buf);
    CHECK((code == 130 || code == 0)); // 0 only if the machine finished all six within the delay
    std::size_t done = 0;
    if (fs::exists(outdir)) {
        CHECK(temp_files(outdir) == 0);
        for (auto& e : fs::recursive_directory_iterator(outdir))
            if (e.path().extension() == ".glb") {
                CHECK(glb_complete(e.path()));
                ++done;
            }
    }
    const auto r = run_cli("batch " + quote(in.string()) + " -o " + quote(outdir.string()) + " -q --json", 300);
    CHECK(r.exit_code == 0);
    std::size_t ok = 0, skipped = 0;
    std::istringstream lines(r.out);
    std::string line;
    while (std::getline(lines, line)) {
        const auto j = nlohmann::json::parse(line);
        if (j["event"] == "summary") {
            ok = j["ok"];
            skipped = j["skipped"];
        }
    }
    CHECK(skipped == done);
    CHECK(ok + skipped == 6);
}

TEST_CASE("batch: sidecar and config options apply per file, bad sidecar is that file's failure") {
    if (!require_shared("characters")) return;
    const fs::path in = fs::path(out("batch_cfg_in"));
    fs::remove_all(in);
    fs::create_directories(in / "quad");
    fs::copy_file(shared_data("characters/riggedfigure.obj"), in / "hero.obj");
    fs::copy_file(shared_data("characters/fox.obj"), in / "quad" / "fox.obj");
    std::ofstream(in / "hero.rig.json") << R"({"max_influences": 2})";
    const std::string cfg = out("batch_cfg.json");
    std::ofstream(cfg) << R"({"rules": [{"match": "quad/*", "options": {"skeleton": "quadruped"}}]})";
    const auto r = run_cli("batch " + quote(in.string()) + " -o " + quote(out("batch_cfg_out")) + " --config " +
                           quote(cfg) + " --dump-config");
    REQUIRE(r.exit_code == 0);
    const auto j = nlohmann::json::parse(r.out);
    REQUIRE(j.size() == 2);
    for (const auto& f : j) {
        if (f["input"].get<std::string>().find("fox") != std::string::npos) {
            CHECK(f["options"]["skeleton"] == "quadruped");
            CHECK(f["options"]["max_influences"] == 4);
        } else {
            CHECK(f["options"]["skeleton"] == "detect"); // the default
            CHECK(f["options"]["max_influences"] == 2);
        }
    }
    std::ofstream(cfg) << R"({"rules": [{"match": "quad/*", "options": {"skeletn": "quadruped"}}]})";
    const auto bad =
        run_cli("batch " + quote(in.string()) + " -o " + quote(out("batch_cfg_out")) + " --config " + quote(cfg));
    CHECK(bad.exit_code == 2);
    CHECK(bad.err.find("skeletn") != std::string::npos);
}

TEST_CASE("batch: a malformed sidecar fails only its own file") {
    if (!require_shared("characters")) return;
    const fs::path in = fs::path(out("batch_sidecar_in"));
    fs::remove_all(in);
    fs::create_directories(in);
    fs::copy_file(shared_data("characters/riggedfigure.obj"), in / "a.obj");
    fs::copy_file(shared_data("characters/riggedfigure.obj"), in / "b.obj");
    std::ofstream(in / "b.rig.json") << "{ not json";
    const std::string rep = out("batch_sidecar.json");
    const auto r = run_cli("batch " + quote(in.string()) + " -o " + quote(out("batch_sidecar_out")) +
                               " -q --force --report " + quote(rep),
                           300);
    CHECK(r.exit_code == 3);
    const auto j = nlohmann::json::parse(slurp(rep));
    REQUIRE(j["files"].size() == 2);
    CHECK(j["files"][0]["status"] == "ok");
    CHECK(j["files"][1]["status"] == "failed");
    CHECK(j["files"][1]["error"].get<std::string>().find("b.rig.json") != std::string::npos);
}

TEST_CASE("batch: FBX and COLLADA files are rigged, formats autorig does not read are skipped with the reason") {
    if (!require_shared("characters")) return;
    const fs::path in = fs::path(out("batch_formats_in"));
    const fs::path outdir = fs::path(out("batch_formats_out"));
    fs::remove_all(in);
    fs::remove_all(outdir);
    fs::create_directories(in / "sub");
    fs::copy_file(shared_data("characters/horse.orig.fbx"), in / "horse.fbx");
    fs::copy_file(shared_data("characters/stormtrooper.orig.dae"), in / "sub" / "trooper.dae");
    std::ofstream(in / "hero.blend") << "BLENDER-v300";
    std::ofstream(in / "sub" / "scene.c4d") << "XC4D";
    std::ofstream(in / "broken.fbx") << "Kaydara FBX Binary  and nothing else";
    std::ofstream(in / "readme.txt") << "not a model";
    // A sanitizer build imports in-process from a threaded batch (src/io/assimp_import.cpp), so
    // there the file that crashes the importer would take the batch down by design.
#if defined(__SANITIZE_ADDRESS__)
    const bool models = false;
#else
    const bool models = fs::exists("/usr/share/assimp/models/MD5/SimpleCube.md5mesh");
#endif
    if (models) { // cut short, it crashes Assimp 5.2's MD5 reader (test_assimp_import.cpp)
        const std::string whole = slurp("/usr/share/assimp/models/MD5/SimpleCube.md5mesh");
        std::ofstream(in / "cut.md5mesh", std::ios::binary) << whole.substr(0, 1200);
    }
    const std::string report = out("batch_formats_report.json");
    const auto r = run_cli(
        "batch " + quote(in.string()) + " -o " + quote(outdir.string()) + " -j2 --report " + quote(report), 300);
    CHECK(r.exit_code == 3);
    const auto j = nlohmann::json::parse(slurp(report));
    std::map<std::string, nlohmann::json> file;
    for (const auto& f : j["files"]) file[fs::path(f["input"].get<std::string>()).filename().string()] = f;
    CHECK(j["files"].size() == (models ? 6u : 5u));
    CHECK(file.count("readme.txt") == 0);
    CHECK(file["horse.fbx"]["status"] == "ok");
    CHECK(file["trooper.dae"]["status"] == "ok");
    CHECK(fs::exists(outdir / "horse.glb"));
    CHECK(fs::exists(outdir / "sub" / "trooper.glb"));
    for (const char* name : {"hero.blend", "scene.c4d"}) {
        INFO(name);
        CHECK(file[name]["status"] == "skipped");
        CHECK(file[name]["error"].get<std::string>().find("files are not read") != std::string::npos);
    }
    CHECK(file["broken.fbx"]["status"] == "failed");
    if (models) CHECK(file["cut.md5mesh"]["status"] == "failed");
    CHECK(j["summary"]["ok"] == 2);
    CHECK(j["summary"]["skipped"] == 2);
    CHECK(r.err.find("skipped: " + (in / "hero.blend").generic_string()) != std::string::npos);
}

TEST_CASE("batch: rigs that need review are said so in the lines, reports and summary, --strict fails them") {
    if (!require_shared("characters")) return;
    const fs::path in = fs::path(out("batch_review_in"));
    fs::remove_all(in);
    fs::create_directories(in);
    fs::copy_file(shared_data("characters/riggedfigure.obj"), in / "figure.obj");
    fs::copy_file(shared_data("characters/fox.obj"), in / "fox.obj");
    const fs::path outdir = fs::path(out("batch_review_out"));
    fs::remove_all(outdir);
    const std::string report = out("batch_review.json"), csv = out("batch_review.csv"), html = out("batch_review.html");
    // The human template on a fox: a wrong rig the review should catch.
    const std::string base =
        "batch " + quote(in.string()) + " -o " + quote(outdir.string()) + " -s human --up y --forward z -j1 --report ";
    auto r = run_cli(base + quote(report), 300);
    CHECK(r.exit_code == 0);
    CHECK(r.err.find("review " + (in / "fox.obj").string()) != std::string::npos);
    CHECK(r.err.find("ok " + (in / "figure.obj").string()) != std::string::npos);
    CHECK(r.err.find("(1 to review)") != std::string::npos);
    auto j = nlohmann::json::parse(slurp(report));
    CHECK(j["summary"]["review"] == 1);
    CHECK(j["summary"]["ok"] == 2);
    for (const auto& f : j["files"]) {
        const bool fox = fs::path(f["input"].get<std::string>()).filename() == "fox.obj";
        CHECK(f["review"]["needed"].get<bool>() == fox);
        CHECK(f["review"]["reasons"].empty() != fox);
    }
    // CSV and HTML carry the review too; the page lists the flagged rig first.
    run_cli(base + quote(csv) + " --force -q", 300);
    const std::string c = slurp(csv);
    CHECK(c.find(",review,review_score,review_reasons\n") != std::string::npos);
    CHECK(c.find(",needed,") != std::string::npos);
    run_cli(base + quote(html) + " --force -q", 300);
    const std::string h = slurp(html);
    const auto fox_row = h.find("<tr class=\"review\""), figure_row = h.find("<tr class=\"ok\"");
    CHECK(fox_row != std::string::npos);
    CHECK(fox_row < figure_row);
    CHECK(h.find("1 to review") != std::string::npos);

    // --strict: the fox fails with exit 3, its file kept for the review; a rerun redoes it.
    fs::remove_all(outdir);
    r = run_cli(base + quote(report) + " --strict -q", 300);
    CHECK(r.exit_code == 3);
    j = nlohmann::json::parse(slurp(report));
    CHECK(j["summary"]["failed"] == 1);
    CHECK(j["summary"]["review"] == 1);
    for (const auto& f : j["files"])
        if (fs::path(f["input"].get<std::string>()).filename() == "fox.obj") {
            CHECK(f["status"] == "failed");
            CHECK(f["exit_code"] == 3);
            CHECK(f["error"].get<std::string>().find("review needed") != std::string::npos);
            CHECK(f["output"].is_string());
        }
    CHECK(fs::exists(outdir / "fox.glb"));
    r = run_cli(base + quote(report) + " --strict -q", 300);
    CHECK(r.exit_code == 3);
    j = nlohmann::json::parse(slurp(report));
    CHECK(j["summary"]["skipped"] == 1); // the figure, done
    CHECK(j["summary"]["failed"] == 1);  // the fox, rigged and flagged again
}

TEST_CASE("batch: sidecars and configs name files inside their own folder only, unless the command line allows") {
    const fs::path root = fs::path(out("batch_confined"));
    fs::remove_all(root);
    fs::create_directories(root / "in");
    REQUIRE(run_cli("example -o " + quote((root / "in" / "a.obj").string()) + " -q").exit_code == 0);
    fs::copy_file(root / "in" / "a.obj", root / "in" / "b.obj");
    std::ofstream(root / "outside.json") << "{}";
    // A sidecar that reaches out of its folder, by a relative and by an absolute path.
    std::ofstream(root / "in" / "a.rig.json") << R"({"joints": "../../../../../../etc/passwd"})";
    std::ofstream(root / "in" / "b.rig.json")
        << nlohmann::json{{"penalty_weights", (root / "outside.json").string()}}.dump();
    const std::string report = (root / "report.json").string();
    const std::string base = "batch " + quote((root / "in").string()) + " -o " + quote((root / "out").string()) +
                             " -q -j1 --report " + quote(report);
    auto r = run_cli(base, 300);
    CHECK(r.exit_code == 3);
    auto j = nlohmann::json::parse(slurp(report));
    CHECK(j["summary"]["failed"] == 2);
    for (const auto& f : j["files"]) {
        CHECK(f["exit_code"] == 2);
        CHECK(f["error"].get<std::string>().find("outside the folder") != std::string::npos);
        CHECK(f["error"].get<std::string>().find(".rig.json") != std::string::npos);
    }
    // The command line can lift it: the file is then read (and is no skeleton).
    r = run_cli(base + " --allow-external-uris", 300);
    j = nlohmann::json::parse(slurp(report));
    for (const auto& f : j["files"])
        CHECK(f["error"].get<std::string>().find("outside the folder") == std::string::npos);
    // A sidecar cannot lift its own confinement.
    std::ofstream(root / "in" / "a.rig.json") << R"({"joints": "/etc/passwd", "allow_external_uris": true})";
    r = run_cli(base, 300);
    j = nlohmann::json::parse(slurp(report));
    for (const auto& f : j["files"])
        CHECK(f["error"].get<std::string>().find("outside the folder") != std::string::npos);
    // A file inside the folder is fine; a config is held to its own folder the same way.
    std::ofstream(root / "in" / "a.rig.json") << R"({"max_influences": 3})";
    fs::remove(root / "in" / "b.rig.json");
    std::ofstream(root / "in" / "cfg.json")
        << R"({"rules": [{"match": "*.obj", "options": {"motion": "../../../../../../etc/hostname"}}]})";
    r = run_cli(base + " --config " + quote((root / "in" / "cfg.json").string()), 300);
    CHECK(r.exit_code == 2);
    CHECK(r.err.find("cfg.json") != std::string::npos);
    CHECK(r.err.find("outside the folder") != std::string::npos);
    r = run_cli(base, 300);
    CHECK(r.exit_code == 0);
}

namespace {

// The example humanoid with a small cube beside its head that touches nothing: a file
// rigged with a warning (the piece is left out of the skeleton's placement).
void write_humanoid(const fs::path& obj, bool loose_piece) {
    REQUIRE(run_cli("example -o " + quote(obj.string()) + " -q").exit_code == 0);
    if (!loose_piece) return;
    std::size_t vertices = 0;
    {
        std::ifstream in(obj);
        std::string line;
        while (std::getline(in, line)) vertices += line.rfind("v ", 0) == 0;
    }
    std::ofstream o(obj, std::ios::app);
    const double x0 = 0.45, y0 = 1.55, z0 = 0.0, s = 0.04;
    for (int k = 0; k < 8; ++k)
        o << "v " << x0 + s * (k & 1) << ' ' << y0 + s * ((k >> 1) & 1) << ' ' << z0 + s * ((k >> 2) & 1) << '\n';
    const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& q : quads) {
        const auto v = [&](int i) { return vertices + 1 + static_cast<std::size_t>(q[i]); };
        o << "f " << v(0) << ' ' << v(1) << ' ' << v(2) << "\nf " << v(0) << ' ' << v(2) << ' ' << v(3) << '\n';
    }
}

} // namespace

TEST_CASE("batch: lines count each file's warnings, and a rerun that skips keeps its last result") {
    const fs::path in = fs::path(out("batch_warn_in"));
    fs::remove_all(in);
    fs::create_directories(in);
    write_humanoid(in / "loose.obj", true);
    write_humanoid(in / "plain.obj", false);
    const fs::path outdir = fs::path(out("batch_warn_out"));
    fs::remove_all(outdir);
    const std::string report = out("batch_warn.json"), csv = out("batch_warn.csv");
    const std::string base =
        "batch " + quote(in.string()) + " -o " + quote(outdir.string()) + " -s human -j1 --report ";
    auto r = run_cli(base + quote(report), 300);
    REQUIRE(r.exit_code == 0);
    const auto first = nlohmann::json::parse(slurp(report));
    REQUIRE(first["files"].size() == 2);
    for (const auto& f : first["files"]) {
        const std::string input = f["input"];
        const std::size_t n = f["warnings"].size();
        const std::string word = f["review"]["needed"].get<bool>() ? "review" : "ok";
        const std::string expected =
            n ? word + ", " + std::to_string(n) + " warning" + (n == 1 ? "" : "s") + " " + input : word + " " + input;
        INFO(r.err);
        CHECK(r.err.find("] " + expected + " (") != std::string::npos);
        for (const auto& w : f["warnings"])
            CHECK(r.err.find("  warning: " + w.get<std::string>()) != std::string::npos);
    }
    // The loose piece's warning says what happened and what to do, in the user's words.
    const auto& loose = first["files"][0];
    REQUIRE(fs::path(loose["input"].get<std::string>()).filename() == "loose.obj");
    REQUIRE_FALSE(loose["warnings"].empty());
    const std::string w = loose["warnings"][0];
    CHECK(w.find("do not touch the body") != std::string::npos);
    CHECK(w.find("join it to the body") != std::string::npos);

    // A rerun skips both files and reports each one's last result, not an empty row.
    r = run_cli(base + quote(report), 300);
    REQUIRE(r.exit_code == 0);
    const auto again = nlohmann::json::parse(slurp(report));
    CHECK(again["summary"]["skipped"] == 2);
    CHECK(again["summary"]["ok"] == 0);
    CHECK(again["summary"]["review"] == first["summary"]["review"]);
    for (std::size_t k = 0; k < 2; ++k) {
        const auto &a = first["files"][k], b = again["files"][k];
        INFO(a["input"]);
        CHECK(b["status"] == "skipped");
        CHECK(b["output"] == a["output"]);
        CHECK(b["counts"] == a["counts"]);
        CHECK(b["template"] == a["template"]);
        CHECK(b["warnings"] == a["warnings"]);
        CHECK(b["times"] == a["times"]);
        CHECK(b["review"]["needed"] == a["review"]["needed"]);
        CHECK(b["review"]["reasons"] == a["review"]["reasons"]);
    }
    const std::size_t n = loose["warnings"].size();
    CHECK(r.err.find("skipped, " + std::to_string(n) + " warning") != std::string::npos);
    // The CSV of a skipping run has the counts too.
    r = run_cli(base + quote(csv) + " -q", 300);
    const std::string c = slurp(csv);
    CHECK(c.find(",skipped,0,") != std::string::npos);
    CHECK(c.find(",skipped,0," + (outdir / "loose.glb").generic_string() + ",,") != std::string::npos);
    CHECK(c.find(",0,0,0,0,") == std::string::npos);
}
