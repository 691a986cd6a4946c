// Progress and interruption of one rig: each stage reports as one bar (the two passes of
// the embedding do not show theirs twice), and SIGINT at any point of a large rig stops it
// within half a second with exit 130 and nothing written.
#include "test_util.h"

#include "autorig/pipeline/pipeline.h"
#include "autorig/tools/example_character.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace autorig;
using namespace autorig::test;

TEST_CASE("progress: a rig reports each stage in one run, its fractions never going back") {
    const ExampleCharacter ch = example_character();
    std::vector<std::pair<std::string, double>> calls;
    Progress progress;
    progress.on_progress = [&](const std::string& stage, double f) { calls.emplace_back(stage, f); };
    RigOptions o;
    o.skeleton = "human";
    o.threads = 1;
    (void)rig_mesh(ch.mesh, o, &progress);
    std::vector<std::string> runs; // consecutive calls of one stage are one bar
    for (std::size_t k = 0; k < calls.size(); ++k) {
        INFO(calls[k].first << " " << calls[k].second);
        CHECK(calls[k].second >= 0.0);
        CHECK(calls[k].second <= 1.0);
        if (runs.empty() || runs.back() != calls[k].first) {
            runs.push_back(calls[k].first);
        } else {
            CHECK(calls[k].second >= calls[k - 1].second);
        }
    }
    std::string seen;
    for (const std::string& s : runs) seen += s + " ";
    INFO(seen);
    for (const char* stage : {"embedding", "refinement", "heat_weights"}) {
        INFO(stage);
        CHECK(std::count(runs.begin(), runs.end(), stage) == 1);
    }
    for (std::size_t a = 0; a < runs.size(); ++a)
        for (std::size_t b = a + 1; b < runs.size(); ++b) CHECK(runs[a] != runs[b]);
    // The bars end full.
    for (const char* stage : {"embedding", "refinement"}) {
        double last = -1;
        for (const auto& [s, f] : calls)
            if (s == stage) last = f;
        CHECK(last == 1.0);
    }
}

// The 0.5 s is the release build's promise; a sanitizer build runs every stage several
// times slower, between the same cancellation checks.
// Its start-up is slower too: a signal before the handler is installed is ignored (a
// shell's background job inherits SIGINT ignored), so its delays are stretched alike.
#if defined(__SANITIZE_ADDRESS__)
constexpr double kStopSeconds = 2.0, kDelayScale = 4.0;
#else
constexpr double kStopSeconds = 0.5, kDelayScale = 1.0;
#endif

TEST_CASE("rig: SIGINT stops a large rig within 0.5 s at any point, exit 130, nothing written") {
    if (!require_shared("characters")) return;
    const std::string mesh = shared_data("characters/brainstem.obj");
    const fs::path dir = fs::path(out("interrupt_rig"));
    int interrupted = 0;
    for (const double step : {0.05, 0.15, 0.3, 0.45, 0.6, 0.8, 1.0, 1.2, 1.4}) {
        const double delay = step * kDelayScale;
        fs::remove_all(dir);
        fs::create_directories(dir);
        const std::string glb = (dir / "rig.glb").string();
        // The time from the signal to the exit, measured by the shell around `wait`.
        std::ostringstream cmd;
        cmd << AUTORIG_CLI << " rig " << quote(mesh) << " -o " << quote(glb) << " -q >/dev/null 2>&1 & pid=$!; sleep "
            << delay << "; t0=$(date +%s.%N); kill -INT $pid; wait $pid; rc=$?; t1=$(date +%s.%N); echo $rc $t0 $t1";
        FILE* p = ::popen(cmd.str().c_str(), "r");
        REQUIRE(p);
        int rc = -1;
        double t0 = 0, t1 = 0;
        const int got = std::fscanf(p, "%d %lf %lf", &rc, &t0, &t1);
        ::pclose(p);
        REQUIRE(got == 3);
        INFO("signal after " << delay << " s: exit " << rc << " after " << t1 - t0 << " s");
        if (rc == 0) break; // the rig was done before the signal: later delays add nothing
        ++interrupted;
        CHECK(rc == 130);
        CHECK(t1 - t0 < kStopSeconds);
        CHECK(fs::is_empty(dir)); // no rig, no temporary file
    }
    CHECK(interrupted >= 3);
}
