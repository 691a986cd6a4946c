// Learning the penalty weights: the max-margin optimizer on a problem with a known
// separating vector, the penalty-weights file, the collector on a real character, and
// --penalty-weights through the CLI.
#include "autorig/core/errors.h"
#include "autorig/tools/learn.h"

#include "test_util.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <random>

using namespace autorig;
using autorig::test::out;
using autorig::test::quote;
using autorig::test::require_shared;
using autorig::test::run_cli;
using autorig::test::shared_data;

namespace {

double cosine(const PenaltyVector& a, const PenaltyVector& b) {
    double ab = 0, aa = 0, bb = 0;
    for (int k = 0; k < kPenaltyTermCount; ++k) ab += a[k] * b[k], aa += a[k] * a[k], bb += b[k] * b[k];
    return ab / std::sqrt(aa * bb);
}

// Examples separated by the hyperplane w.p = t_e (a threshold per example) with a gap of
// 2 * gap: random penalty vectors in [0, scale_e]^9, good below, bad above.
std::vector<LearningExample> separable(const PenaltyVector& w, int examples, int points, double gap, unsigned seed) {
    std::mt19937_64 rng(seed);
    auto u = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
    std::vector<LearningExample> out(examples);
    for (int e = 0; e < examples; ++e) {
        const double scale = 1.0 + e; // examples of different magnitudes
        const double t = 0.5 * scale;
        out[e].name = "synthetic" + std::to_string(e);
        while (static_cast<int>(out[e].good.size() + out[e].bad.size()) < points) {
            PenaltyVector p;
            double s = 0;
            for (int k = 0; k < kPenaltyTermCount; ++k) s += w[k] * (p[k] = scale * u());
            if (s < t - gap * scale)
                out[e].good.push_back(p);
            else if (s > t + gap * scale)
                out[e].bad.push_back(p);
        }
    }
    return out;
}

void write(const std::string& path, const std::string& text) {
    std::ofstream f(path, std::ios::binary);
    f << text;
}

std::string weights_json(const std::string& weights) { return "{\"weights\": " + weights + "}"; }

} // namespace

namespace autorig {
std::string test_read(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}
} // namespace autorig

TEST_CASE("learn_weights recovers a known separating vector") {
    const PenaltyVector truth{0.04, 0.16, 0.08, 0.12, 0.06, 0.14, 0.10, 0.18, 0.12}; // sums to 1
    const std::vector<LearningExample> ex = separable(truth, 3, 1500, 0.004, 7);
    for (const auto& e : ex) {
        REQUIRE(e.good.size() > 100);
        REQUIRE(e.bad.size() > 100);
    }
    // Pinocchio's margin (worst good embedding): concave, the truth is near its maximum.
    double truth_margin = INFINITY;
    for (const auto& e : ex) truth_margin = std::min(truth_margin, example_margin(e, truth, true));
    REQUIRE(truth_margin > 0);

    LearnOptions lo;
    lo.restarts = 12;
    lo.seed = 3;
    lo.worst_good = true;
    const LearnResult r = learn_weights(ex, lo);
    double sum = 0;
    for (double v : r.weights) {
        CHECK(v >= 0);
        sum += v;
    }
    CHECK(sum == Approx(1.0).epsilon(1e-9));
    INFO("cosine " << cosine(r.weights, truth) << ", margin " << r.margin << " (truth " << truth_margin << ")");
    CHECK(cosine(r.weights, truth) > 0.99);
    // The optimizer does at least as well as the truth, and the margin it reports is the
    // margin of the weights it returns.
    CHECK(r.margin >= truth_margin - 1e-9);
    double m = INFINITY;
    for (const auto& e : ex) m = std::min(m, example_margin(e, r.weights, true));
    CHECK(r.margin == Approx(m).margin(1e-12));
    // The built-in weights do not separate this problem as well.
    CHECK(r.default_margin < r.margin);

    SECTION("deterministic for a seed") {
        const LearnResult again = learn_weights(ex, lo);
        CHECK(again.weights == r.weights);
        lo.seed = 11;
        const LearnResult other = learn_weights(ex, lo);
        CHECK(cosine(other.weights, truth) > 0.99);
    }
}

TEST_CASE("learn_weights: nothing to learn from") {
    LearningExample only_good;
    only_good.good.push_back(PenaltyVector{});
    CHECK_THROWS_AS(learn_weights({only_good}), InputError);
}

TEST_CASE("penalty-weights file: read, validate") {
    const PenaltyWeights byname = parse_penalty_weights(
        R"({"weights": {"short_bones": 1, "wrong_direction": 2, "length_asymmetry": 3, "vertex_sharing": 4,
            "feet": 5, "zero_length": 6, "wrong_direction_unreduced": 7, "extremity": 8, "short_distance": 9},
            "margin": 0.1, "examples": []})",
        "a.json");
    for (int k = 0; k < kPenaltyTermCount; ++k) CHECK(byname.penalty[k] == k + 1);
    CHECK_FALSE(byname.has_refinement);
    const PenaltyWeights byarray =
        parse_penalty_weights(R"({"weights": [1,2,3,4,5,6,7,8,9], "refinement": {"surface": 1, "length": 2,
            "angle": 3, "symmetry": 4}})",
                              "b.json");
    CHECK(byarray.penalty == byname.penalty);
    REQUIRE(byarray.has_refinement);
    RefinementOptions ro;
    byarray.apply(ro);
    CHECK(ro.surface_weight == 1);
    CHECK(ro.symmetry_weight == 4);

    for (const char* bad :
         {"[1,2,3,4,5,6,7,8]", "[1,2,3,4,5,6,7,8,9,10]", "[1,2,3,4,\"x\",6,7,8,9]", "[1,2,3,4,-5,6,7,8,9]",
          "[0,0,0,0,0,0,0,0,0]", "{\"short_bones\": 1}", "\"nine\"",
          "{\"short_bones\": 1, \"wrong_direction\": 2, \"length_asymmetry\": 3, \"vertex_sharing\": 4, "
          "\"feet\": 5, \"zero_length\": 6, \"wrong_direction_unreduced\": 7, \"extremity\": 8, "
          "\"short_distance\": 9, \"tenth\": 1}"}) {
        INFO(bad);
        CHECK_THROWS_AS(parse_penalty_weights(weights_json(bad), "bad.json"), InputError);
    }
    CHECK_THROWS_AS(parse_penalty_weights("{\"weights\": [1,2,3", "bad.json"), InputError);
    CHECK_THROWS_AS(parse_penalty_weights("{\"w\": [1,2,3,4,5,6,7,8,9]}", "bad.json"), InputError);
    CHECK_THROWS_AS(
        parse_penalty_weights(R"({"weights": [1,2,3,4,5,6,7,8,9], "refinement": {"surface": 1}})", "bad.json"),
        InputError);
    CHECK_THROWS_AS(load_penalty_weights(out("learn_no_such_file.json")), InputError);

    // What learn writes reads back.
    LearnRun run;
    run.weights = {0.3, 0.2, 0.1, 0.4, 0.1, 0.1, 0.7, 0.05, 0.3};
    run.diagnostics.push_back({});
    run.result.margin = 0.25;
    const std::string text = learn_run_to_json(run);
    CHECK(parse_penalty_weights(text, "run.json").penalty == run.weights);
    CHECK(nlohmann::json::parse(text)["margin"].get<double>() == 0.25);
}

TEST_CASE("bad penalty-weights files through the CLI exit 2 before any work") {
    const std::string mesh = shared_data("characters/cesiumman.obj");
    const std::string eight = out("learn_weights_eight.json"), word = out("learn_weights_word.json");
    write(eight, weights_json("[0.27, 0.23, 0.07, 0.46, 0.14, 0.12, 0.72, 0.05]"));
    write(word, weights_json("[0.27, 0.23, 0.07, 0.46, 0.14, 0.12, \"heavy\", 0.05, 0.33]"));
    for (const std::string& f : {eight, word, out("learn_weights_missing.json")}) {
        INFO(f);
        auto r = run_cli("embed " + quote(mesh) + " -o " + quote(out("learn_bad.joints.json")) + " --penalty-weights " +
                             quote(f),
                         60);
        CHECK(r.exit_code == 2);
        CHECK(r.err.find(f) != std::string::npos);
        r = run_cli("rig " + quote(mesh) + " -o " + quote(out("learn_bad.glb")) + " --penalty-weights " + quote(f), 60);
        CHECK(r.exit_code == 2);
        r = run_cli("batch " + quote(mesh) + " -o " + quote(out("learn_bad_batch")) + " --penalty-weights " + quote(f),
                    60);
        CHECK(r.exit_code == 2);
    }
    // learn: an example without its reference rig.
    const std::string lone = out("learn_lone.obj");
    write(lone, "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n");
    auto r = run_cli("learn " + quote(lone) + " -o " + quote(out("learn_lone.json")));
    CHECK(r.exit_code == 2);
}

TEST_CASE("collect_example on cesiumman: good embeddings near the artist's joints, bad ones far") {
    if (!require_shared("characters")) return;
    const auto ex = prepare_example(shared_data("characters/cesiumman.obj"));
    REQUIRE(ex->templ.name == "human");
    CollectOptions co;
    co.random_searches = 6;
    CollectReport rep;
    const LearningExample le = collect_example(*ex, co, {}, &rep);
    CHECK(le.good.size() >= 10);
    CHECK(le.bad.size() >= 10);
    CHECK(rep.searches == 7);
    // The nearest-candidate embedding is close to the artist's joints; the A* with the
    // built-in weights too (cesiumman is the easy case).
    CHECK(rep.nearest_error < 0.06);
    CHECK(rep.default_error < 0.06);
    for (const auto& p : le.good)
        for (double v : p) CHECK((std::isfinite(v) && v >= 0 && v < 1e9));
    // The learner starts at the built-in weights, so it never does worse than them.
    const LearnResult r = learn_weights({le});
    CHECK(r.margin >= r.default_margin - 1e-12);
}

TEST_CASE("learn and --penalty-weights through the CLI") {
    if (!require_shared("characters")) return;
    const std::string mesh = shared_data("characters/cesiumman.obj");
    const std::string a = out("learn_cm_a.json"), b = out("learn_cm_b.json");
    const std::string args = " --restarts 3 --rounds 2 --searches 3 -q -o ";
    auto r = run_cli("learn " + quote(mesh) + args + quote(a));
    REQUIRE(r.exit_code == 0);
    r = run_cli("learn " + quote(mesh) + args + quote(b) + " -j1");
    REQUIRE(r.exit_code == 0);
    const std::string ta = autorig::test_read(a), tb = autorig::test_read(b);
    CHECK(ta == tb); // same seed, same file, whatever the thread count
    const nlohmann::json j = nlohmann::json::parse(ta);
    CHECK(j["examples"].size() == 1);
    CHECK(j["examples"][0]["good"].get<int>() > 0);
    CHECK(parse_penalty_weights(ta, a).penalty.size() == kPenaltyTermCount);

    // The built-in weights written as a file embed exactly as without the flag; other
    // weights change the search's penalty.
    const std::string same = out("learn_defaults.json"), other = out("learn_other.json");
    write(same, weights_json("[0.27, 0.23, 0.07, 0.46, 0.14, 0.12, 0.72, 0.05, 0.33]"));
    write(other, weights_json("[0.5, 0.1, 0.2, 0.9, 0.3, 0.05, 0.4, 0.6, 0.1]"));
    auto plain = run_cli("embed " + quote(mesh) + " -o " + quote(out("learn_plain.joints.json")) + " --json");
    auto with = run_cli("embed " + quote(mesh) + " -o " + quote(out("learn_same.joints.json")) +
                        " --json --penalty-weights " + quote(same));
    auto changed = run_cli("embed " + quote(mesh) + " -o " + quote(out("learn_other.joints.json")) +
                           " --json --penalty-weights " + quote(other));
    REQUIRE(plain.exit_code == 0);
    REQUIRE(with.exit_code == 0);
    REQUIRE(changed.exit_code == 0);
    CHECK(autorig::test_read(out("learn_plain.joints.json")) == autorig::test_read(out("learn_same.joints.json")));
    const auto jp = nlohmann::json::parse(plain.out), jc = nlohmann::json::parse(changed.out);
    // The reported penalty is the terms weighted with the file's weights, not the built-in ones.
    const double w[] = {0.5, 0.1, 0.2, 0.9, 0.3, 0.05, 0.4, 0.6, 0.1};
    const double d[] = {0.27, 0.23, 0.07, 0.46, 0.14, 0.12, 0.72, 0.05, 0.33};
    double expect = 0, builtin = 0;
    for (int k = 0; k < kPenaltyTermCount; ++k) {
        const double t = jc["penalty_terms"][penalty_term_names()[k]].get<double>();
        expect += w[k] * t;
        builtin += d[k] * t;
    }
    REQUIRE(expect > 0);
    CHECK(jc["penalty"].get<double>() == Approx(expect).epsilon(1e-9));
    CHECK(std::abs(expect - builtin) > 1e-6 * expect);
    CHECK(jp["penalty"].get<double>() > 0);
}

TEST_CASE("learn: examples that cannot separate keep the built-in weights") {
    // Good and bad embeddings with the same penalties: no weights rank one above the other.
    std::mt19937_64 rng(5);
    auto u = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
    std::vector<LearningExample> ex(2);
    for (auto& e : ex)
        for (int i = 0; i < 40; ++i) {
            PenaltyVector p;
            for (double& v : p) v = u();
            e.good.push_back(p);
            e.bad.push_back(p);
        }
    LearnRun run;
    run.result = learn_weights(ex);
    run.weights = scale_like_defaults(run.result.weights);
    INFO("margin " << run.result.margin);
    CHECK(learn_cannot_separate(run));
    keep_default_weights(run);
    CHECK(run.kept_defaults);
    CHECK(run.weights == EmbeddingOptions{}.weights);
    const auto j = nlohmann::json::parse(learn_run_to_json(run));
    CHECK(j["kept_defaults"] == true);
    CHECK(j["margin"] == Approx(run.result.default_margin));

    // A problem that separates is left alone.
    const PenaltyVector truth{0.04, 0.16, 0.08, 0.12, 0.06, 0.14, 0.10, 0.18, 0.12};
    LearnRun good;
    good.result = learn_weights(separable(truth, 2, 400, 0.01, 7));
    good.weights = scale_like_defaults(good.result.weights);
    CHECK_FALSE(learn_cannot_separate(good));
}
