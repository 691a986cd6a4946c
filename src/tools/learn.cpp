#include "autorig/tools/learn.h"

#include "autorig/core/errors.h"
#include "autorig/core/file_util.h"
#include "autorig/core/skeleton.h"
#include "autorig/embed/templates.h"
#include "autorig/io/gltf_export.h"
#include "autorig/io/mesh_io.h"
#include "autorig/io/skeleton_io.h"
#include "autorig/pipeline/pipeline.h"
#include "autorig/pipeline/prepare_mesh.h"
#include "autorig/tools/eval.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numeric>
#include <random>
#include <set>

namespace fs = std::filesystem;
using nlohmann::json;

namespace autorig {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kImpossible = 1e9; // penalty_vector charges 1e10 for an impossible bone

// Portable uniform double in [0, 1) from the engine (std::uniform_real_distribution is
// not specified bit for bit across standard libraries).
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }
std::size_t pick(std::mt19937_64& rng, std::size_t n) {
    return static_cast<std::size_t>(uniform01(rng) * double(n)) % n;
}
double normal01(std::mt19937_64& rng) {
    // Box-Muller from two portable uniforms.
    const double u1 = std::max(uniform01(rng), 1e-300), u2 = uniform01(rng);
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

// A point of the simplex drawn uniformly (Dirichlet(1)).
PenaltyVector random_simplex(std::mt19937_64& rng) {
    PenaltyVector w;
    double s = 0;
    for (double& v : w) s += v = -std::log(std::max(1.0 - uniform01(rng), 1e-300));
    for (double& v : w) v /= s;
    return w;
}

PenaltyVector normalized(PenaltyVector w) {
    double s = 0;
    for (double v : w) s += v;
    if (s > 0)
        for (double& v : w) v /= s;
    return w;
}

double dot(const PenaltyVector& a, const PenaltyVector& b) {
    double s = 0;
    for (int k = 0; k < kPenaltyTermCount; ++k) s += a[k] * b[k];
    return s;
}

bool feasible(const PenaltyVector& p) {
    for (double v : p)
        if (!std::isfinite(v) || v >= kImpossible) return false;
    return true;
}

} // namespace

PenaltyVector scale_like_defaults(const PenaltyVector& w) {
    const PenaltyVector d = EmbeddingOptions{}.weights;
    double sd = 0, sw = 0;
    for (int k = 0; k < kPenaltyTermCount; ++k) sd += d[k], sw += w[k];
    PenaltyVector out = w;
    if (sw > 0)
        for (double& v : out) v *= sd / sw;
    return out;
}

// ---------------------------------------------------------------------------------------
// The margin and its maximization.

double example_margin(const LearningExample& e, const PenaltyVector& w, bool worst_good) {
    if (e.good.empty() || e.bad.empty()) return -kInf;
    double good = worst_good ? -kInf : kInf, best_bad = kInf, mean_bad = 0;
    for (const PenaltyVector& g : e.good) good = worst_good ? std::max(good, dot(w, g)) : std::min(good, dot(w, g));
    for (const PenaltyVector& b : e.bad) {
        const double v = dot(w, b);
        best_bad = std::min(best_bad, v);
        mean_bad += v / double(e.bad.size());
    }
    if (!(mean_bad > 1e-300)) return -kInf;
    return (best_bad - good) / mean_bad;
}

namespace {

using Vec9 = Eigen::Matrix<double, kPenaltyTermCount, 1>;

struct Objective {
    std::vector<Eigen::Matrix<double, Eigen::Dynamic, kPenaltyTermCount>> good, bad;
    std::vector<Vec9> mean_bad; // per example: the mean bad penalty vector
    bool worst_good = true;
    int evaluations = 0;

    static Vec9 weights_of(const Vec9& x) {
        Vec9 w = x.cwiseAbs2();
        const double s = w.sum();
        return s > 0 ? Vec9(w / s) : Vec9::Constant(1.0 / kPenaltyTermCount);
    }
    // Margin of the worst example at w (simplex).
    double margin(const Vec9& w) const {
        double m = kInf;
        for (std::size_t e = 0; e < good.size(); ++e) {
            const double scale = mean_bad[e].dot(w);
            if (!(scale > 1e-300)) return -kInf; // weights on terms no bad embedding has
            const Eigen::VectorXd g = good[e] * w;
            m = std::min(m, ((bad[e] * w).minCoeff() - (worst_good ? g.maxCoeff() : g.minCoeff())) / scale);
        }
        return m;
    }
    double operator()(const Vec9& x) {
        ++evaluations;
        return -margin(weights_of(x));
    }
};

// Nelder-Mead downhill simplex from x0, re-started at its best point while that improves.
Vec9 downhill_simplex(Objective& f, Vec9 x0, int max_evaluations, double tolerance, double* best_value) {
    const int n = kPenaltyTermCount;
    const int start_evals = f.evaluations;
    double fbest = f(x0);
    Vec9 xbest = x0;
    double step = 0.5;
    for (int restart = 0; restart < 8 && f.evaluations - start_evals < max_evaluations; ++restart) {
        std::vector<Vec9> p(n + 1, xbest);
        std::vector<double> v(n + 1);
        const double scale = std::max(xbest.cwiseAbs().maxCoeff(), 1e-3);
        for (int i = 0; i < n; ++i) {
            p[i + 1][i] += p[i + 1][i] >= 0 ? step * scale : -step * scale;
        }
        for (int i = 0; i <= n; ++i) v[i] = i == 0 ? fbest : f(p[i]);
        std::vector<int> order(n + 1);
        while (f.evaluations - start_evals < max_evaluations) {
            std::iota(order.begin(), order.end(), 0);
            std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return v[a] < v[b]; });
            const int lo = order[0], hi = order[n], nh = order[n - 1];
            if (std::abs(v[hi] - v[lo]) <= tolerance * (std::abs(v[lo]) + 1e-12) + 1e-15) break;
            Vec9 c = Vec9::Zero();
            for (int i = 0; i <= n; ++i)
                if (i != hi) c += p[i];
            c /= n;
            const Vec9 xr = c + (c - p[hi]);
            const double fr = f(xr);
            if (fr < v[lo]) {
                const Vec9 xe = c + 2.0 * (c - p[hi]);
                const double fe = f(xe);
                if (fe < fr)
                    p[hi] = xe, v[hi] = fe;
                else
                    p[hi] = xr, v[hi] = fr;
            } else if (fr < v[nh]) {
                p[hi] = xr, v[hi] = fr;
            } else {
                const bool outside = fr < v[hi];
                const Vec9 xc = outside ? Vec9(c + 0.5 * (xr - c)) : Vec9(c + 0.5 * (p[hi] - c));
                const double fc = f(xc);
                if (fc < (outside ? fr : v[hi])) {
                    p[hi] = xc, v[hi] = fc;
                } else {
                    for (int i = 0; i <= n; ++i) {
                        if (i == lo) continue;
                        p[i] = p[lo] + 0.5 * (p[i] - p[lo]);
                        v[i] = f(p[i]);
                    }
                }
            }
        }
        int lo = 0;
        for (int i = 1; i <= n; ++i)
            if (v[i] < v[lo]) lo = i;
        const bool improved = v[lo] < fbest - 1e-12 * (std::abs(fbest) + 1.0);
        if (v[lo] < fbest) fbest = v[lo], xbest = p[lo];
        if (!improved && restart > 0) break;
        step *= 0.5;
    }
    *best_value = fbest;
    return xbest;
}

Vec9 to_vec(const PenaltyVector& w) {
    Vec9 v;
    for (int k = 0; k < kPenaltyTermCount; ++k) v[k] = w[k];
    return v;
}
PenaltyVector from_vec(const Vec9& v) {
    PenaltyVector w;
    for (int k = 0; k < kPenaltyTermCount; ++k) w[k] = v[k];
    return w;
}

} // namespace

LearnResult learn_weights(const std::vector<LearningExample>& examples, const LearnOptions& options,
                          const Progress* progress) {
    Objective f;
    for (const LearningExample& e : examples) {
        if (e.good.empty() || e.bad.empty()) continue;
        Eigen::Matrix<double, Eigen::Dynamic, kPenaltyTermCount> G(e.good.size(), kPenaltyTermCount),
            B(e.bad.size(), kPenaltyTermCount);
        for (std::size_t i = 0; i < e.good.size(); ++i) G.row(Eigen::Index(i)) = to_vec(e.good[i]).transpose();
        for (std::size_t i = 0; i < e.bad.size(); ++i) B.row(Eigen::Index(i)) = to_vec(e.bad[i]).transpose();
        f.mean_bad.push_back(B.colwise().mean().transpose());
        f.good.push_back(std::move(G));
        f.bad.push_back(std::move(B));
    }
    if (f.good.empty()) throw InputError("learn: no example has both good and bad embeddings");
    f.worst_good = options.worst_good;
    std::mt19937_64 rng(options.seed);
    const int starts = std::max(1, options.restarts);
    double best = kInf;
    Vec9 best_x = Vec9::Constant(1.0);
    for (int s = 0; s < starts + (options.include_defaults ? 1 : 0); ++s) {
        check_cancel(progress);
        PenaltyVector w0 =
            (options.include_defaults && s == 0) ? normalized(EmbeddingOptions{}.weights) : random_simplex(rng);
        Vec9 x0 = to_vec(w0).cwiseSqrt();
        double value = kInf;
        Vec9 x = downhill_simplex(f, x0, options.max_evaluations, options.tolerance, &value);
        if (value < best) best = value, best_x = x; // strict: the earliest start wins ties
        report_progress(progress, "learning", double(s + 1) / double(starts + (options.include_defaults ? 1 : 0)));
    }
    LearnResult r;
    r.weights = from_vec(Objective::weights_of(best_x));
    r.evaluations = f.evaluations;
    const PenaltyVector d = normalized(EmbeddingOptions{}.weights);
    r.margin = kInf;
    r.default_margin = kInf;
    for (const LearningExample& e : examples) {
        r.example_margins.push_back(example_margin(e, r.weights, options.worst_good));
        r.default_example_margins.push_back(example_margin(e, d, options.worst_good));
        if (e.good.empty() || e.bad.empty()) continue;
        r.margin = std::min(r.margin, r.example_margins.back());
        r.default_margin = std::min(r.default_margin, r.default_example_margins.back());
    }
    return r;
}

// ---------------------------------------------------------------------------------------
// Examples.

namespace {

json read_json_file(const std::string& path) {
    const std::string text = read_file(path, 64u << 20);
    check_json_nesting(path, text.data(), text.size(), 64);
    try {
        return json::parse(text);
    } catch (const std::exception& e) {
        throw InputError(json_error_message(path, e.what()));
    }
}

// NAME.joints.json: {"joints": [{"name", "parent", "position": [x, y, z]}, ...]}, parents first.
Skeleton read_artist_joints(const std::string& path) {
    const json j = read_json_file(path);
    if (!j.is_object() || !j.contains("joints") || !j["joints"].is_array())
        throw InputError(path + ": expected {\"joints\": [...]}");
    Skeleton s;
    s.space = SkeletonSpace::Mesh;
    for (const json& e : j["joints"]) {
        if (!e.is_object() || !e.contains("name") || !e["name"].is_string() || !e.contains("position") ||
            !e["position"].is_array() || e["position"].size() != 3)
            throw InputError(path + ": each joint needs \"name\" and \"position\": [x, y, z]");
        Joint jt;
        jt.name = e["name"].get<std::string>();
        jt.parent = e.contains("parent") && e["parent"].is_number_integer() ? e["parent"].get<int>() : -1;
        for (int c = 0; c < 3; ++c) {
            if (!e["position"][c].is_number())
                throw InputError(path + ": joint \"" + jt.name + "\": non-numeric position");
            jt.position[c] = e["position"][c].get<double>();
        }
        if (!jt.position.allFinite()) throw InputError(path + ": joint \"" + jt.name + "\": non-finite position");
        if (jt.parent >= static_cast<int>(s.joints.size()))
            throw InputError(path + ": joint \"" + jt.name + "\": parent must come first");
        s.joints.push_back(jt);
    }
    if (s.joints.empty()) throw InputError(path + ": no joints");
    return s;
}

std::string lower_ext(const std::string& path) {
    std::string e = fs::path(path).extension().string();
    for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return e;
}

} // namespace

std::unique_ptr<PreparedExample> prepare_example(const std::string& path, const ExampleOptions& options,
                                                 const Progress* progress) {
    auto ex = std::make_unique<PreparedExample>();
    ex->source = path;
    ex->name = fs::path(path).stem().string();
    Reference ref;
    ref.name = ex->name;
    const std::string ext = lower_ext(path);
    const fs::path stem = fs::path(path).parent_path() / ex->name;
    const std::string map_path = stem.string() + ".map.json", joints_path = stem.string() + ".joints.json";
    std::error_code ec;
    const bool has_files = fs::exists(map_path, ec) && fs::exists(joints_path, ec);
    if (has_files) {
        ref.mesh = load_mesh(path);
        ref.skeleton = read_artist_joints(joints_path);
        const json m = read_json_file(map_path);
        if (!m.is_object() || !m.contains("joints") || !m["joints"].is_object())
            throw InputError(map_path +
                             ": expected {\"template\": ..., \"joints\": {template joint: artist joint or null}}");
        ref.template_name =
            m.contains("template") && m["template"].is_string() ? m["template"].get<std::string>() : options.skeleton;
        for (auto it = m["joints"].begin(); it != m["joints"].end(); ++it) {
            if (!it.value().is_null() && !it.value().is_string())
                throw InputError(map_path + ": \"" + it.key() + "\" must name an artist joint or be null");
            const std::string a = it.value().is_string() ? it.value().get<std::string>() : "";
            if (!a.empty() && ref.skeleton.find(a) < 0)
                throw InputError(map_path + ": \"" + it.key() + "\" names \"" + a + "\", not in " + joints_path);
            ref.joint_map.emplace_back(it.key(), a);
        }
    } else if (ext == ".glb" || ext == ".gltf") {
        Rig rig = load_rigged_gltf(path);
        ref.mesh = std::move(rig.mesh);
        ref.skeleton = std::move(rig.skeleton);
        ref.template_name = options.skeleton;
    } else {
        throw InputError(path + ": an example needs " + joints_path + " and " + map_path +
                         " beside it, or is a rigged .glb/.gltf");
    }
    ex->templ = skeleton_from_argument(ref.template_name);
    if (ref.joint_map.empty()) // glTF: joints named like the template's
        for (const Joint& j : ex->templ.joints)
            if (ref.skeleton.find(j.name) >= 0) ref.joint_map.emplace_back(j.name, j.name);
    ex->mapped.assign(ex->templ.joints.size(), false);
    int mapped = 0;
    for (std::size_t j = 0; j < ex->templ.joints.size(); ++j)
        if (ref.artist_joint(ex->templ.joints[j].name) >= 0) ex->mapped[j] = true, ++mapped;
    if (mapped == 0)
        throw InputError(path + ": no joint of template '" + ex->templ.name + "' matches the reference rig");
    if (ref.artist_joint(ex->templ.joints[0].name) < 0)
        throw InputError(path + ": the reference rig has no joint for the template's root '" +
                         ex->templ.joints[0].name + "'");

    Mesh mesh = ref.mesh;
    mesh.source = path;
    PrepareOptions po;
    po.up = options.up;
    po.forward = options.forward;
    PreparedMesh prep = prepare_mesh(std::move(mesh), po, options.threads, progress);
    ex->mesh = std::move(prep.repaired);
    ex->frame = prep.frame;
    const Points U = ex->frame.to_unit(ex->mesh.V);
    DiscretizeOptions dopt;
    dopt.threads = options.threads;
    dopt.source = path;
    ex->disc = discretize(U, ex->mesh.F, dopt, progress);
    ex->bounds = Eigen::AlignedBox3d(U.colwise().minCoeff().transpose(), U.colwise().maxCoeff().transpose());
    ex->height = std::max(ex->bounds.sizes().y(), 1e-9);
    const Skeleton placed = template_on_reference(ref, ex->templ);
    ex->reference.resize(Eigen::Index(placed.joints.size()), 3);
    for (std::size_t j = 0; j < placed.joints.size(); ++j)
        ex->reference.row(Eigen::Index(j)) = ex->frame.to_unit(placed.joints[j].position).transpose();
    return ex;
}

double joint_error(const PreparedExample& ex, const Points& joints) {
    double sum = 0;
    int n = 0;
    for (std::size_t j = 0; j < ex.mapped.size(); ++j) {
        if (!ex.mapped[j]) continue;
        sum += (joints.row(Eigen::Index(j)) - ex.reference.row(Eigen::Index(j))).norm() / ex.height;
        ++n;
    }
    return n > 0 ? sum / n : 0.0;
}

Points embed_example(const PreparedExample& ex, const PenaltyVector& weights, bool refine,
                     const RefinementOptions& refinement, const Progress* progress) {
    EmbeddingOptions eo;
    eo.weights = weights;
    Embedding e = embed_skeleton(ex.disc, ex.templ, ex.bounds, eo, progress);
    if (!refine) return e.joints;
    return refine_embedding(ex.disc, ex.templ, e, refinement, progress);
}

LearningExample collect_example(const PreparedExample& ex, const CollectOptions& options,
                                const std::vector<PenaltyVector>& extra_weights, CollectReport* report,
                                const Progress* progress) {
    CollectReport local;
    CollectReport& rep = report ? *report : local;
    rep = CollectReport{};
    LearningExample out;
    out.name = ex.name;
    EmbeddingOptions base;
    base.threads = options.threads;
    base.max_expansions = options.max_expansions;
    EmbeddingProblem problem(ex.disc.graph, ex.templ, ex.bounds, base);
    const ReducedSkeleton& red = problem.reduced();
    const std::vector<std::vector<int>>& cands = problem.candidates();
    const int R = static_cast<int>(red.joint.size());
    rep.reduced_joints = R;
    const SphereGraph& g = ex.disc.graph;
    auto center = [&](int s) { return Vec3(g.centers.row(s).transpose()); };
    auto ref = [&](int r) { return Vec3(ex.reference.row(red.joint[r]).transpose()); };
    // Candidates of each reduced joint by distance to its reference joint.
    std::vector<std::vector<std::pair<double, int>>> sorted(R);
    std::vector<std::vector<int>> near(R), far(R);
    for (int r = 0; r < R; ++r) {
        for (int s : cands[r]) sorted[r].emplace_back((center(s) - ref(r)).norm() / ex.height, s);
        std::sort(sorted[r].begin(), sorted[r].end());
        const double limit = sorted[r].front().first + options.good_slack;
        for (const auto& [d, s] : sorted[r]) {
            if (d <= limit && near[r].size() < 8) near[r].push_back(s);
            if (d >= sorted[r].front().first + options.bad_distance) far[r].push_back(s);
        }
    }
    // Largest reduced-joint error of an embedding beyond that joint's nearest candidate
    // (fraction of the height).
    auto worst = [&](const std::vector<int>& sp) {
        double w = 0;
        for (int r = 0; r < R; ++r)
            w = std::max(w, (center(sp[r]) - ref(r)).norm() / ex.height - sorted[r].front().first);
        return w;
    };
    std::set<std::vector<int>> seen_good, seen_bad;
    auto add_good = [&](const std::vector<int>& sp) {
        if (!seen_good.insert(sp).second) return;
        PenaltyVector p = problem.penalty_vector(sp);
        if (feasible(p)) out.good.push_back(p);
    };
    auto add_bad = [&](const std::vector<int>& sp) {
        if (worst(sp) < options.bad_distance || !seen_bad.insert(sp).second) return false;
        PenaltyVector p = problem.penalty_vector(sp);
        if (!feasible(p)) return false;
        out.bad.push_back(p);
        return true;
    };
    std::mt19937_64 rng(options.seed ^ fnv1a64(ex.name));

    std::vector<int> nearest(R);
    for (int r = 0; r < R; ++r) nearest[r] = near[r].front();
    rep.nearest_error = joint_error(ex, problem.place_joints(nearest));
    add_good(nearest);
    for (int k = 0; k < options.good_perturbations; ++k) {
        std::vector<int> sp = nearest;
        for (int r = 0; r < R; ++r)
            if (near[r].size() > 1 && uniform01(rng) < 0.5) sp[r] = near[r][pick(rng, near[r].size())];
        add_good(sp);
    }
    report_progress(progress, "collect " + ex.name, 0.05);

    // Bad: the nearest embedding with one or two joints moved far, or a mirror pair swapped.
    for (int k = 0; k < options.bad_perturbations; ++k) {
        std::vector<int> sp = nearest;
        const int moves = 1 + static_cast<int>(pick(rng, 2));
        for (int m = 0; m < moves; ++m) {
            const int r = static_cast<int>(pick(rng, std::size_t(R)));
            if (!far[r].empty()) sp[r] = far[r][pick(rng, far[r].size())];
        }
        add_bad(sp);
    }
    for (int r = 0; r < R; ++r) {
        const int s = red.symmetric[r];
        if (s <= r) continue;
        std::vector<int> sp = nearest;
        std::swap(sp[r], sp[s]);
        add_bad(sp);
    }

    // Bad: A* solutions far from the reference, under the defaults and random weights.
    std::vector<PenaltyVector> weights{base.weights};
    for (const PenaltyVector& w : extra_weights) weights.push_back(w);
    for (int k = 0; k < options.random_searches; ++k) {
        PenaltyVector w;
        if (k % 2 == 0) {
            w = scale_like_defaults(random_simplex(rng));
        } else { // log-normal perturbation of the defaults
            w = base.weights;
            for (double& v : w) v *= std::exp(normal01(rng));
            w = scale_like_defaults(w);
        }
        weights.push_back(w);
    }
    for (std::size_t k = 0; k < weights.size(); ++k) {
        check_cancel(progress);
        EmbeddingOptions eo = base;
        eo.weights = weights[k];
        ++rep.searches;
        try {
            EmbeddingProblem pk(ex.disc.graph, ex.templ, ex.bounds, eo);
            const std::vector<int> sp = pk.search();
            if (k == 0) rep.default_error = joint_error(ex, problem.place_joints(sp));
            if (worst(sp) <= options.good_slack)
                add_good(sp); // the A* found a good one: it must stay better than the bad ones
            else if (add_bad(sp))
                ++rep.searches_bad;
        } catch (const RigError&) {
            ++rep.searches_failed;
            if (k == 0) rep.default_error = kInf;
        }
        report_progress(progress, "collect " + ex.name, 0.05 + 0.95 * double(k + 1) / double(weights.size()));
    }
    return out;
}

LearnRun learn_from_examples(const std::vector<const PreparedExample*>& examples, const LearnRunOptions& options,
                             const Progress* progress, const std::vector<LearningExample>* collected,
                             const std::vector<CollectReport>* collected_reports) {
    LearnRun run;
    run.seed = options.learn.seed;
    run.worst_good = options.learn.worst_good;
    const std::size_t E = examples.size();
    if (E == 0) throw InputError("learn: no examples");
    run.examples.resize(E);
    run.diagnostics.resize(E);
    CollectOptions co = options.collect;
    co.seed = options.learn.seed;
    for (std::size_t e = 0; e < E; ++e) {
        const PreparedExample& ex = *examples[e];
        ExampleDiagnostics& d = run.diagnostics[e];
        d.name = ex.name;
        d.source = ex.source;
        d.template_name = ex.templ.name;
        if (collected && e < collected->size()) {
            run.examples[e] = (*collected)[e];
            if (collected_reports && e < collected_reports->size()) d.collect = (*collected_reports)[e];
        } else {
            run.examples[e] = collect_example(ex, co, {}, &d.collect, progress);
        }
    }
    const int rounds = std::max(1, options.rounds);
    for (int round = 0; round < rounds; ++round) {
        run.result = learn_weights(run.examples, options.learn, progress);
        run.weights = scale_like_defaults(run.result.weights);
        run.rounds = round + 1;
        if (round + 1 == rounds) break;
        // Hard negatives: what the A* finds with these weights, when it is far off.
        CollectOptions mine = co;
        mine.random_searches = 0;
        mine.good_perturbations = 0;
        mine.bad_perturbations = 0;
        std::size_t added = 0;
        for (std::size_t e = 0; e < E; ++e) {
            CollectReport r;
            LearningExample more = collect_example(*examples[e], mine, {run.weights}, &r, progress);
            for (const PenaltyVector& b : more.bad) {
                auto& bad = run.examples[e].bad;
                if (std::find(bad.begin(), bad.end(), b) == bad.end()) bad.push_back(b), ++added;
            }
            for (const PenaltyVector& g : more.good) {
                auto& good = run.examples[e].good;
                if (std::find(good.begin(), good.end(), g) == good.end()) good.push_back(g), ++added;
            }
        }
        if (added == 0) break;
    }
    for (std::size_t e = 0; e < E; ++e) {
        ExampleDiagnostics& d = run.diagnostics[e];
        d.good = static_cast<int>(run.examples[e].good.size());
        d.bad = static_cast<int>(run.examples[e].bad.size());
        d.margin = run.result.example_margins[e];
        d.default_margin = run.result.default_example_margins[e];
        d.learned_error = d.default_error = std::numeric_limits<double>::quiet_NaN();
        for (int which = 0; which < 2 && options.measure; ++which) {
            double err = kInf;
            try {
                err = joint_error(*examples[e],
                                  embed_example(*examples[e], which == 0 ? run.weights : EmbeddingOptions{}.weights));
            } catch (const RigError&) {}
            (which == 0 ? d.learned_error : d.default_error) = err;
        }
    }
    return run;
}

bool learn_cannot_separate(const LearnRun& run) {
    // A margin this small is the optimizer's noise, not a separation.
    constexpr double kMarginEpsilon = 1e-4;
    // All weight on one term: the others, which every embedding has, no longer count.
    constexpr double kCollapsed = 0.999;
    if (!std::isfinite(run.result.margin) || run.result.margin <= kMarginEpsilon) return true;
    double sum = 0, top = 0;
    for (int k = 0; k < kPenaltyTermCount; ++k) {
        if (!std::isfinite(run.result.weights[k])) return true;
        sum += run.result.weights[k];
        top = std::max(top, run.result.weights[k]);
    }
    return !(sum > 0) || top >= kCollapsed * sum;
}

void keep_default_weights(LearnRun& run) {
    run.weights = EmbeddingOptions{}.weights;
    run.result.margin = run.result.default_margin;
    run.result.example_margins = run.result.default_example_margins;
    for (ExampleDiagnostics& d : run.diagnostics) {
        d.margin = d.default_margin;
        d.learned_error = d.default_error;
    }
    run.kept_defaults = true;
}

std::string learn_run_to_json(const LearnRun& run) {
    auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
    json j;
    j["format"] = "autorig-penalty-weights";
    j["version"] = 1;
    json w = json::object();
    for (int k = 0; k < kPenaltyTermCount; ++k) w[penalty_term_names()[k]] = run.weights[k];
    j["weights"] = w;
    j["margin_against"] = run.worst_good ? "worst good" : "best good";
    j["margin"] = num(run.result.margin);
    j["default_margin"] = num(run.result.default_margin);
    if (run.kept_defaults) j["kept_defaults"] = true;
    j["rounds"] = run.rounds;
    j["seed"] = run.seed;
    j["evaluations"] = run.result.evaluations;
    json ex = json::array();
    for (const ExampleDiagnostics& d : run.diagnostics) {
        ex.push_back({{"name", d.name},
                      {"source", d.source},
                      {"template", d.template_name},
                      {"good", d.good},
                      {"bad", d.bad},
                      {"margin", num(d.margin)},
                      {"default_margin", num(d.default_margin)},
                      {"joint_error", num(d.learned_error)},
                      {"default_joint_error", num(d.default_error)},
                      {"nearest_joint_error", num(d.collect.nearest_error)},
                      {"searches", d.collect.searches},
                      {"searches_failed", d.collect.searches_failed},
                      {"searches_bad", d.collect.searches_bad}});
    }
    j["examples"] = ex;
    return j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

} // namespace autorig
