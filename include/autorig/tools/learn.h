#pragma once
// Learning the nine discrete-penalty weights from rigged examples (Pinocchio's
// max-margin step, library side of `autorig learn`; docs/learning.md).
//
// For each example (a mesh with a reference rig) the learner collects "good" discrete
// embeddings (every reduced joint at a candidate sphere close to the reference joint)
// and "bad" ones (A* solutions under random weights, and the good embedding with a joint
// moved to a far candidate, whose joints are far from the reference), keeping each one's
// nine unweighted penalty terms. The weights w (w >= 0, sum 1) are the ones that maximize
//     margin(w) = min over examples e of ( min_bad w.p_b - min_good w.p_g ) / mean_bad w.p_b
// (Pinocchio's max_good instead of min_good with LearnOptions::worst_good; the division
// keeps weights on terms that no embedding has from scoring a margin of 0),
// found by random starts and Nelder-Mead downhill simplex on w_k = x_k^2 / sum x^2.
// The weights written are rescaled to the sum of the built-in ones so that
// EmbeddingOptions::max_penalty keeps its meaning.
#include "autorig/core/progress.h"
#include "autorig/core/types.h"
#include "autorig/embed/embedding.h"
#include "autorig/embed/penalty_weights.h"
#include "autorig/embed/refinement.h"
#include "autorig/field/discretize.h"
#include "autorig/prep/normalize.h"
#include "autorig/prep/repair.h"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace autorig {

/// One example's good and bad embeddings (unweighted nine-term penalty vectors).
struct LearningExample {
    std::string name;
    std::vector<PenaltyVector> good, bad;
};

/// The relative margin of one example:
///   (min over bad of w.p - max over good of w.p) / (mean over bad of w.p),
/// with "min over good" instead when worst_good is false; -inf without good or bad
/// embeddings or when every bad one costs 0 (weights only on terms that never occur).
double example_margin(const LearningExample& example, const PenaltyVector& w, bool worst_good = false);

struct LearnOptions {
    int restarts = 32;            ///< random starting points of the downhill simplex
    std::uint64_t seed = 1;       ///< std::mt19937_64 seed; same seed, same result
    int max_evaluations = 6000;   ///< objective evaluations per start (with its re-starts)
    double tolerance = 1e-10;     ///< simplex spread in objective at which a run stops
    bool include_defaults = true; ///< also start from the built-in weights
    /// true: Pinocchio's margin, against the worst good embedding (concave in w). false
    /// (default, measured better in docs/learning.md): against the best good one, since
    /// the A* only needs one good embedding to win (not concave, hence the restarts).
    bool worst_good = false;
};

struct LearnResult {
    PenaltyVector weights{};             ///< w >= 0, sum 1
    double margin = 0;                   ///< margin(weights), the objective
    std::vector<double> example_margins; ///< per example, same weights
    double default_margin = 0;           ///< margin of the built-in weights normalized to sum 1
    std::vector<double> default_example_margins;
    int evaluations = 0; ///< objective evaluations in all
};

/// Maximizes the margin above over the simplex. Examples without good or without bad
/// embeddings are ignored (their margins are -inf in the result). Throws InputError
/// when no example has both. Deterministic for a given seed (single-threaded).
LearnResult learn_weights(const std::vector<LearningExample>& examples, const LearnOptions& options = {},
                          const Progress* progress = nullptr);

/// A mesh with its reference rig, prepared for learning and for measuring joint error.
struct PreparedExample {
    std::string name;   ///< file stem
    std::string source; ///< the example's path
    Skeleton templ;     ///< the template embedded (template space)
    RepairedMesh mesh;
    Frame frame;
    Discretization disc;
    Eigen::AlignedBox3d bounds; ///< repaired mesh in the unit box
    Points reference;           ///< #J by 3 reference joints in the unit box (template order)
    std::vector<bool> mapped;   ///< #J joint has an artist joint (used for the error)
    double height = 1;          ///< extent along up, unit box
};

struct ExampleOptions {
    std::string skeleton = "human";  ///< template when the example does not name one (glb, no map.json)
    std::optional<Axis> up, forward; ///< the examples' axes; empty: detected
    int threads = 0;
};

/// Reads an example: NAME.obj (or any mesh) with NAME.joints.json and NAME.map.json beside
/// it (as in ../shared/data/characters; map.json's "template" picks the template), or a rigged
/// .glb/.gltf whose joint names are the template's. Prepares it as `rig` does (prepare_mesh)
/// and discretizes it; the reference joints are the template placed on the
/// artist joints (template_on_reference). Throws InputError for missing or malformed files
/// or when no template joint matches.
std::unique_ptr<PreparedExample> prepare_example(const std::string& path, const ExampleOptions& options = {},
                                                 const Progress* progress = nullptr);

/// Mean over mapped joints of |joint - reference| / height (joints #J by 3, unit box).
double joint_error(const PreparedExample& example, const Points& joints);

struct CollectOptions {
    int random_searches = 24;    ///< A* runs under random weight vectors (plus the defaults)
    int good_perturbations = 60; ///< good embeddings besides the nearest one
    int bad_perturbations = 120; ///< good embedding with one or two joints moved far
    double good_slack = 0.04;    ///< a good joint's sphere is within nearest + slack * height
    /// A bad embedding has a reduced joint this much (* height) farther from its reference
    /// joint than the nearest candidate sphere is.
    double bad_distance = 0.08;
    std::size_t max_expansions = 20000; ///< A* budget of each search
    std::uint64_t seed = 1;
    int threads = 0;
};

/// Diagnostics of one collected example.
struct CollectReport {
    int reduced_joints = 0;
    double nearest_error = 0; ///< joint_error of the nearest-candidate embedding (placed)
    double default_error = 0; ///< joint_error of the A* solution with the built-in weights
    int searches = 0, searches_failed = 0;
    int searches_bad = 0; ///< A* solutions far enough to count as bad
};

/// Good and bad embeddings of one prepared example. `extra_weights`: more weight vectors
/// to search with (e.g. the weights of a previous round).
LearningExample collect_example(const PreparedExample& example, const CollectOptions& options = {},
                                const std::vector<PenaltyVector>& extra_weights = {}, CollectReport* report = nullptr,
                                const Progress* progress = nullptr);

/// Embeds the example's template with these weights (A* + place joints), optionally
/// refined; unit-box joints #J by 3.
Points embed_example(const PreparedExample& example, const PenaltyVector& weights, bool refine = true,
                     const RefinementOptions& refinement = {}, const Progress* progress = nullptr);

struct LearnRunOptions {
    CollectOptions collect;
    LearnOptions learn;
    /// Rounds of learning: after each but the last, every example is searched with the
    /// weights learned so far and a solution far from the reference joins the bad set.
    int rounds = 6;
    /// Measure each example's joint error with the learned and the built-in weights
    /// (two more embeddings per example) for the diagnostics.
    bool measure = true;
};

/// What `autorig learn` reports per example.
struct ExampleDiagnostics {
    std::string name, source, template_name;
    CollectReport collect;
    int good = 0, bad = 0;
    double margin = 0, default_margin = 0; ///< with the learned / built-in weights (sum 1)
    double learned_error = 0;              ///< joint_error of the refined embedding with the learned weights
    double default_error = 0;              ///< the same with the built-in weights
};

struct LearnRun {
    PenaltyVector weights{}; ///< learned, scaled like the defaults (what the file holds)
    LearnResult result;      ///< the last round's optimization (weights summing to 1)
    std::vector<LearningExample> examples;
    std::vector<ExampleDiagnostics> diagnostics;
    int rounds = 0; ///< rounds run
    std::uint64_t seed = 0;
    bool worst_good = false;    ///< which margin (LearnOptions::worst_good)
    bool kept_defaults = false; ///< the examples could not separate: the file holds the built-in weights
};

/// Collect, learn, mine hard negatives, learn again (options.rounds), then measure each
/// example's joint error with the learned and the built-in weights. `collected`: the
/// examples' collect_example results when already known (same order), else null.
LearnRun learn_from_examples(const std::vector<const PreparedExample*>& examples, const LearnRunOptions& options = {},
                             const Progress* progress = nullptr,
                             const std::vector<LearningExample>* collected = nullptr,
                             const std::vector<CollectReport>* collected_reports = nullptr);

/// True when the learned weights do not separate good from bad embeddings: the margin is
/// at most a rounding error above zero (or not finite), or the weights collapsed onto one
/// term. Such weights rank embeddings no better than chance; `learn` keeps the defaults.
bool learn_cannot_separate(const LearnRun& run);

/// Puts the built-in weights (and their margins) in place of the learned ones and sets
/// kept_defaults.
void keep_default_weights(LearnRun& run);

/// The penalty-weights file of a run: "weights" (by term name), "margin", "examples" (diagnostics).
std::string learn_run_to_json(const LearnRun& run);

/// Weights rescaled to sum like the built-in ones.
PenaltyVector scale_like_defaults(const PenaltyVector& w);

} // namespace autorig
