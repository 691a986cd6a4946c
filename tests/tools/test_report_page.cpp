// The batch report page: content (failures first, one thumbnail per rigged file,
// escaping) and, when chromium is installed, loading it headless: scripts run without
// console errors, thumbnails decode, #sort works, and a screenshot is kept.
#include "character_rig.h"
#include "test_util.h"

#include "autorig/core/file_util.h"
#include "autorig/io/gltf_export.h"
#include "autorig/tools/batch_report_html.h"

#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

namespace fs = std::filesystem;
using namespace autorig;

namespace {

std::string slurp(const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

std::size_t count(const std::string& s, const std::string& what) {
    std::size_t n = 0;
    for (std::size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + what.size())) ++n;
    return n;
}

// Runs a shell command, returns its exit code; stdout/stderr go to the given files.
int sh(const std::string& cmd) {
    const int s = std::system(cmd.c_str());
    return WIFEXITED(s) ? WEXITSTATUS(s) : 128;
}

std::string chromium() {
    for (const char* c : {"chromium", "chromium-browser", "google-chrome"})
        if (sh(std::string("command -v ") + c + " >/dev/null 2>&1") == 0) return c;
    return "";
}

BatchResult ok_result(const std::string& name, const std::string& output, std::size_t verts, double seconds) {
    BatchResult r;
    r.item.input = "in/" + name + ".obj";
    r.item.output = output;
    r.status = BatchStatus::Ok;
    r.seconds = seconds;
    r.stats.vertices = verts;
    r.stats.triangles = 2 * verts;
    r.stats.joints = 20;
    return r;
}

// Four rigged files, one failure (with markup in its message), one skipped file whose
// output exists, one "ok" whose output went missing.
std::vector<BatchResult> sample_results() {
    std::vector<BatchResult> results;
    const std::vector<std::pair<std::string, std::size_t>> chars{
        {"cesiumman", 3273}, {"fox", 1728}, {"riggedfigure", 370}};
    for (const auto& [name, verts] : chars) {
        const std::string glb = autorig::test::out("report_" + name + ".glb");
        save_gltf(glb, autorig_test::character_rig(autorig::test::shared_data_dir(), name));
        results.push_back(ok_result(name, glb, verts, 1.0 + double(verts) / 1000));
    }
    results[1].stats.warnings = {"fox: the tail <tip> has little weight"};
    BatchResult bad;
    bad.item.input = "in/broken.obj";
    bad.item.output = autorig::test::out("report_broken.glb");
    bad.status = BatchStatus::Failed;
    bad.exit_code = 2;
    bad.error = "in/broken.obj: line 3: bad vertex <script>alert(1)</script>";
    results.insert(results.begin() + 1, bad);
    BatchResult skipped = ok_result("again", results[0].item.output, 0, 0.0);
    skipped.status = BatchStatus::Skipped;
    skipped.stats = {};
    results.push_back(skipped);
    BatchResult gone = ok_result("gone", autorig::test::out("report_does_not_exist.glb"), 10, 0.5);
    results.push_back(gone);
    return results;
}

} // namespace

TEST_CASE("report page: failures first, one thumbnail per readable output, escaped text", "[report]") {
    if (!autorig::test::require_shared("characters")) return;
    const std::vector<BatchResult> results = sample_results();
    const std::string html = batch_report_html(results, 12.5);
    // 3 rigged + 1 skipped with an existing output; the missing one gets no image.
    CHECK(count(html, "<img class=\"thumb\"") == 4);
    CHECK(count(html, "src=\"data:image/png;base64,") == 4);
    CHECK(count(html, "no preview") == 1);
    CHECK(html.find("<script>alert") == std::string::npos);
    CHECK(html.find("&lt;script&gt;alert(1)&lt;/script&gt;") != std::string::npos);
    CHECK(html.find("&lt;tip&gt;") != std::string::npos);
    // Rows: the failed one first, the ok ones last.
    const std::size_t failed = html.find("<tr class=\"failed\""), first_ok = html.find("<tr class=\"ok\"");
    REQUIRE(failed != std::string::npos);
    REQUIRE(first_ok != std::string::npos);
    CHECK(failed < first_ok);
    CHECK(html.find("<tr class=\"skipped\"") < first_ok);
    // Self-contained: no external URLs.
    CHECK(html.find("http://") == std::string::npos);
    CHECK(html.find("https://") == std::string::npos);
    CHECK(count(html, "<tr class=") == results.size());

    // Thumbnails beside the page instead of inline.
    const fs::path dir = fs::path(autorig::test::out("report_files")) / "report_thumbs";
    fs::remove_all(dir.parent_path());
    const std::string html2 = batch_report_html(results, 12.5, dir.string());
    CHECK(count(html2, "src=\"report_thumbs/thumb_") == 4);
    std::size_t pngs = 0;
    for (const auto& e : fs::directory_iterator(dir)) pngs += e.path().extension() == ".png";
    CHECK(pngs == 4);
}

TEST_CASE("report page loads in headless chromium without console errors", "[report][chromium]") {
    if (!autorig::test::require_shared("characters")) return;
    const std::string browser = chromium();
    if (browser.empty()) {
        WARN("chromium not installed: skipping the browser check (scripts/install-deps.sh installs it)");
        return;
    }
    const std::vector<BatchResult> results = sample_results();
    const std::string page = autorig::test::out("report_page.html");
    write_file_atomically(page, batch_report_html(results, 12.5));
    const std::string profile = autorig::test::out("chromium_profile");
    fs::remove_all(profile);
    fs::create_directories(profile);
    const std::string base = "timeout 90 " + browser +
                             " --headless --no-sandbox --disable-gpu --disable-background-networking"
                             " --disable-component-update --disable-sync --no-first-run --disable-dev-shm-usage"
                             " --user-data-dir=" +
                             autorig::test::quote(profile) + " ";
    const std::string url = "file://" + fs::absolute(page).string();

    // DOM after the scripts ran (and after load, so images have decoded).
    const std::string dom = autorig::test::out("report_page.dom.html"), log = autorig::test::out("report_page.log");
    REQUIRE(sh(base + "--enable-logging=stderr --v=0 --virtual-time-budget=3000 --dump-dom " +
               autorig::test::quote(url) + " >" + autorig::test::quote(dom) + " 2>" + autorig::test::quote(log)) == 0);
    const std::string d = slurp(dom), l = slurp(log);
    INFO(l);
    CHECK(d.find("data-ready=\"1\"") != std::string::npos);         // the script ran to its end
    CHECK(d.find("data-thumbs-loaded=\"4\"") != std::string::npos); // every thumbnail decoded
    CHECK(count(d, "<img class=\"thumb\"") == 4);
    CHECK(l.find("Uncaught") == std::string::npos);
    CHECK(l.find(":CONSOLE") == std::string::npos); // console.* output or errors from the page

    // #sort=-vertices: most vertices first (cesiumman 3273 > fox 1728 > riggedfigure 370).
    const std::string dom2 = autorig::test::out("report_page.sorted.html");
    REQUIRE(sh(base + "--dump-dom " + autorig::test::quote(url + "#sort=-vertices") + " >" +
               autorig::test::quote(dom2) + " 2>/dev/null") == 0);
    const std::string s = slurp(dom2);
    const std::size_t c = s.find("in/cesiumman.obj"), f = s.find("in/fox.obj"), r = s.find("in/riggedfigure.obj"),
                      b = s.find("in/broken.obj");
    REQUIRE(c != std::string::npos);
    CHECK(c < f);
    CHECK(f < r);
    CHECK(r < b); // failed rows have no vertex count and sort last when descending
    CHECK(s.find("aria-sort=\"descending\"") != std::string::npos);

    // A screenshot, kept as test output.
    const std::string shot = autorig::test::out("report_page.png");
    fs::remove(shot);
    REQUIRE(sh(base + "--hide-scrollbars --window-size=1200,900 --screenshot=" + autorig::test::quote(shot) + " " +
               autorig::test::quote(url) + " >/dev/null 2>&1") == 0);
    REQUIRE(fs::exists(shot));
    CHECK(fs::file_size(shot) > 10000);
    WARN("report screenshot: " << shot);
}
