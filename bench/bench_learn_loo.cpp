// Leave-one-out over the shared characters: learn the nine penalty weights on three,
// embed the fourth with them and with the built-in weights, and print the mean joint
// error / height (docs/learning.md). Usage: bench_learn_loo [SEED] [RESTARTS] [ROUNDS] [worst|best]
#include "autorig/core/errors.h"
#include "autorig/tools/learn.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

using namespace autorig;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Joint error / height of the refined (and the unrefined) embedding, NaN when the A* fails.
std::pair<double, double> errors(const PreparedExample& ex, const PenaltyVector& w) {
    try {
        const double raw = joint_error(ex, embed_example(ex, w, false));
        const double refined = joint_error(ex, embed_example(ex, w, true));
        return {refined, raw};
    } catch (const RigError&) {
        return {NAN, NAN};
    }
}

} // namespace

int main(int argc, char** argv) {
    const std::uint64_t seed = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 1;
    LearnRunOptions lo;
    lo.learn.seed = seed;
    lo.collect.seed = seed;
    if (argc > 2) lo.learn.restarts = std::atoi(argv[2]);
    if (argc > 3) lo.rounds = std::atoi(argv[3]);
    if (argc > 4) lo.learn.worst_good = std::string(argv[4]) == "worst";
    lo.measure = false;
    const std::vector<std::string> names{"cesiumman", "brainstem", "riggedfigure", "fox"};
    const auto t0 = std::chrono::steady_clock::now();

    std::vector<std::unique_ptr<PreparedExample>> ex;
    std::vector<LearningExample> collected;
    std::vector<CollectReport> reports;
    for (const std::string& n : names) {
        const auto t = std::chrono::steady_clock::now();
        ex.push_back(prepare_example(std::string(AUTORIG_SHARED_DATA_DIR) + "/characters/" + n + ".obj"));
        const double tp = seconds_since(t);
        CollectReport rep;
        collected.push_back(collect_example(*ex.back(), lo.collect, {}, &rep));
        reports.push_back(rep);
        std::printf("%-13s %-9s %4zu spheres, %zu main; good %zu, bad %zu (A* %d, %d failed, %d far); "
                    "nearest-candidate error %.3f; prepare %.1f s, collect %.1f s\n",
                    n.c_str(), ex.back()->templ.name.c_str(), ex.back()->disc.report.spheres,
                    ex.back()->disc.report.main_spheres, collected.back().good.size(), collected.back().bad.size(),
                    rep.searches, rep.searches_failed, rep.searches_bad, rep.nearest_error, tp, seconds_since(t) - tp);
        std::fflush(stdout);
    }

    std::printf("\n| held out | template | defaults: refined (A* only) | learned on the other three: refined (A* only) "
                "| margin on held-out (defaults / learned) |\n");
    std::printf("|---|---|---|---|---|\n");
    double sum_d = 0, sum_l = 0;
    int n_ok = 0;
    std::vector<PenaltyVector> learned;
    for (std::size_t h = 0; h < names.size(); ++h) {
        std::vector<const PreparedExample*> train;
        std::vector<LearningExample> train_collected;
        std::vector<CollectReport> train_reports;
        for (std::size_t e = 0; e < names.size(); ++e)
            if (e != h)
                train.push_back(ex[e].get()), train_collected.push_back(collected[e]),
                    train_reports.push_back(reports[e]);
        const LearnRun run = learn_from_examples(train, lo, nullptr, &train_collected, &train_reports);
        learned.push_back(run.weights);
        const auto d = errors(*ex[h], EmbeddingOptions{}.weights);
        const auto l = errors(*ex[h], run.weights);
        PenaltyVector wl = run.result.weights;
        double s = 0;
        PenaltyVector wd = EmbeddingOptions{}.weights;
        for (double v : wd) s += v;
        for (double& v : wd) v /= s;
        std::printf("| %s | %s | %.3f (%.3f) | %.3f (%.3f) | %.3f / %.3f |\n", names[h].c_str(),
                    ex[h]->templ.name.c_str(), d.first, d.second, l.first, l.second,
                    example_margin(collected[h], wd, lo.learn.worst_good),
                    example_margin(collected[h], wl, lo.learn.worst_good));
        std::fflush(stdout);
        if (std::isfinite(d.first) && std::isfinite(l.first)) sum_d += d.first, sum_l += l.first, ++n_ok;
    }
    std::printf("| mean | | %.3f | %.3f | |\n", sum_d / std::max(1, n_ok), sum_l / std::max(1, n_ok));
    std::printf("\nweights learned per fold (held out):\n");
    for (std::size_t h = 0; h < names.size(); ++h) {
        std::printf("  %-13s", names[h].c_str());
        for (int k = 0; k < kPenaltyTermCount; ++k) std::printf(" %s=%.3f", penalty_term_names()[k], learned[h][k]);
        std::printf("\n");
    }
    std::printf("total %.1f s\n", seconds_since(t0));
    return 0;
}
