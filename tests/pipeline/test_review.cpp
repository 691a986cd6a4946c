// review_rig: which rigs a person should look at, from the search's record; and the review as
// `rig`/`embed` report it on rigs known to be right and known to be wrong.
#include "test_util.h"

#include "autorig/pipeline/review.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <set>

using namespace autorig;
using namespace autorig::test;

namespace {

// A clean search record: optimal, every term a right embedding keeps at zero at zero, a
// penalty of 0.1 per bone over eight reduced bones.
Embedding clean_embedding() {
    Embedding e;
    e.reduced.joint = {0, 1, 2, 3, 4, 5, 6, 7, 8};
    e.terms.fill(0.0);
    e.terms[kShortBones] = 1.0;
    e.penalty = 0.8;
    e.bound_weight = 1.0;
    return e;
}

std::set<std::string> codes(const Review& r) {
    std::set<std::string> c;
    for (const ReviewReason& k : r.reasons) c.insert(k.code);
    return c;
}

} // namespace

TEST_CASE("review: a clean search record with a given orientation and template needs no review") {
    const Embedding e = clean_embedding();
    ReviewInput in;
    in.embedding = &e;
    const Review r = review_rig(in);
    CHECK_FALSE(r.needed);
    CHECK(r.score == 1.0);
    CHECK(r.reasons.empty());
    CHECK(r.penalty_per_bone == Approx(0.1));
}

TEST_CASE("review: each term a right embedding keeps at zero flags the rig on its own") {
    const std::pair<PenaltyTerm, const char*> cases[] = {{kVertexSharing, "limbs_share"},
                                                         {kZeroLength, "bone_collapsed"},
                                                         {kExtremity, "end_short_of_tip"},
                                                         {kShortDistance, "joints_crowded"}};
    for (const auto& [term, code] : cases) {
        Embedding e = clean_embedding();
        e.terms[term] = 0.5;
        ReviewInput in;
        in.embedding = &e;
        const Review r = review_rig(in);
        INFO(code);
        CHECK(r.needed);
        CHECK(codes(r) == std::set<std::string>{code});
        CHECK(r.score < 0.5);
        CHECK_FALSE(r.reasons.front().message.empty());
    }
}

TEST_CASE("review: an incomplete search, a poor fit, an unsure orientation or template") {
    ReviewInput in;
    SECTION("the weighted search's answer is flagged, the greedy completion more strongly") {
        Embedding e = clean_embedding();
        e.bound_weight = 2.0;
        in.embedding = &e;
        const Review weighted = review_rig(in);
        e.bound_weight = 0.0;
        const Review greedy = review_rig(in);
        CHECK(weighted.needed);
        CHECK(codes(weighted) == std::set<std::string>{"search_approximate"});
        CHECK(greedy.needed);
        CHECK(codes(greedy) == std::set<std::string>{"search_gave_up"});
        CHECK(greedy.score < weighted.score);
    }
    SECTION("a penalty per bone above the options' ceiling, and only above it") {
        Embedding e = clean_embedding();
        in.embedding = &e;
        ReviewOptions o;
        e.penalty = 8 * o.max_penalty_per_bone * 0.99;
        CHECK_FALSE(review_rig(in, o).needed);
        e.penalty = 8 * o.max_penalty_per_bone * 1.01;
        const Review r = review_rig(in, o);
        CHECK(r.needed);
        CHECK(codes(r) == std::set<std::string>{"poor_fit"});
        e.penalty = 8 * o.max_penalty_per_bone * 3;
        CHECK(review_rig(in, o).score < r.score); // a worse fit scores lower
    }
    SECTION("orientation: a fall-back flags, a weak detection only lowers the score, a given one is trusted") {
        in.orientation.detected = true;
        in.orientation.fell_back = true;
        in.orientation.confidence = 0.2;
        CHECK(codes(review_rig(in)) == std::set<std::string>{"orientation_unsure"});
        CHECK(review_rig(in).needed);
        in.orientation.fell_back = false;
        in.orientation.confidence = 0.4;
        const Review weak = review_rig(in);
        CHECK(codes(weak) == std::set<std::string>{"orientation_weak"});
        CHECK_FALSE(weak.needed);
        CHECK(weak.score < 1.0);
        in.orientation.detected = false;
        CHECK(review_rig(in).reasons.empty());
    }
    SECTION("template: a fall-back to the other template flags, a low confidence lowers the score") {
        in.template_detected = true;
        in.template_confidence = 0.0;
        CHECK(codes(review_rig(in)) == std::set<std::string>{"template_fallback"});
        CHECK(review_rig(in).needed);
        in.template_confidence = 0.1;
        CHECK(codes(review_rig(in)) == std::set<std::string>{"template_unsure"});
        CHECK_FALSE(review_rig(in).needed);
        in.template_detected = false; // a given template is used as given
        CHECK(review_rig(in).reasons.empty());
    }
    SECTION("two weak reasons together flag; reasons come most severe first; the score is their product") {
        in.orientation.detected = true;
        in.orientation.confidence = 0.4;
        in.template_detected = true;
        in.template_confidence = 0.1;
        Embedding e = clean_embedding();
        e.terms[kZeroLength] = 1;
        in.embedding = &e;
        const Review r = review_rig(in);
        REQUIRE(r.reasons.size() == 3);
        CHECK(r.reasons.front().code == "bone_collapsed");
        CHECK(std::is_sorted(r.reasons.begin(), r.reasons.end(),
                             [](const ReviewReason& a, const ReviewReason& b) { return a.severity > b.severity; }));
        double product = 1;
        for (const ReviewReason& k : r.reasons) product *= 1 - k.severity;
        CHECK(r.score == Approx(product));
        in.embedding = nullptr;
        CHECK(review_rig(in).needed); // the two weak ones alone: 0.7 * 0.7 <= 0.5
    }
}

TEST_CASE("review: the example humanoid rigs unflagged, quadrupeds forced into the human template are flagged") {
    const std::string mesh = out("review_humanoid.obj");
    REQUIRE(run_cli("example -o " + quote(mesh) + " -q").exit_code == 0);
    const CliResult good = run_cli("embed " + quote(mesh) + " -o " + quote(out("review_humanoid.json")) + " --json");
    REQUIRE(good.exit_code == 0);
    const auto g = nlohmann::json::parse(good.out);
    CHECK_FALSE(g["review"]["needed"].get<bool>());
    CHECK(g["review"]["score"].get<double>() > 0.5);
    if (!require_shared("characters")) return;
    for (const char* name : {"fox", "horse", "cat"}) {
        INFO(name);
        const std::string in = shared_data(std::string("characters/") + name + ".obj");
        const std::string o = out(std::string("review_") + name + ".json");
        // --up only: each faces along a different horizontal axis, found from the shape.
        const CliResult r = run_cli("embed " + quote(in) + " -s human --up y -o " + quote(o) + " --json");
        REQUIRE(r.exit_code == 0);
        const auto j = nlohmann::json::parse(r.out);
        CHECK(j["review"]["needed"].get<bool>());
        CHECK_FALSE(j["review"]["reasons"].empty());
        // --strict: the same rig exits 3 with its reason on stderr, and is still written.
        std::filesystem::remove(o);
        const CliResult s = run_cli("embed " + quote(in) + " -s human --up y -o " + quote(o) + " -q --strict");
        CHECK(s.exit_code == 3);
        CHECK(s.err.find("review needed") != std::string::npos);
        CHECK(std::filesystem::exists(o));
    }
}

TEST_CASE("review: artist-checked humanoids rigged with the defaults are not flagged") {
    if (!require_shared("characters")) return;
    for (const char* name : {"cesiumman", "riggedfigure"}) {
        INFO(name);
        const CliResult r = run_cli("rig " + quote(shared_data(std::string("characters/") + name + ".obj")) +
                                    " --up y --forward z -o " + quote(out(std::string("review_") + name + ".glb")) +
                                    " --json --strict");
        CHECK(r.exit_code == 0);
        const auto j = nlohmann::json::parse(r.out);
        CHECK_FALSE(j["review"]["needed"].get<bool>());
        CHECK(j["template"]["name"] == "human");
    }
}
