#include "autorig/embed/embedding.h"

#include "autorig/core/errors.h"
#include "autorig/core/parallel.h"
#include "autorig/core/skeleton.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <queue>
#include <unordered_map>

namespace autorig {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNoMatch = 1e10;    // an impossible bone, in penalty_vector
constexpr double kDistPlay = 0.7;    // share of the end spheres' radii a bone may use
constexpr double kThinSphere = 0.02; // spheres thinner than this hold one chain only

double cube(double x) { return x * x * x; }
double sqr(double x) { return x * x; }

// Linear from (low, at_low) to (high, at_high), constant outside.
double ramp(double v, double low, double at_low, double high, double at_high) {
    if (v <= low) return at_low;
    if (v >= high) return at_high;
    double w = (v - low) / (high - low);
    return (1 - w) * at_low + w * at_high;
}

Vec3 unit(const Vec3& v) {
    double n = v.norm();
    return n > 0 ? Vec3(v / n) : Vec3::Zero();
}

} // namespace

const std::array<const char*, kPenaltyTermCount>& penalty_term_names() {
    static const std::array<const char*, kPenaltyTermCount> names{
        "short_bones", "wrong_direction",           "length_asymmetry", "vertex_sharing", "feet",
        "zero_length", "wrong_direction_unreduced", "extremity",        "short_distance"};
    return names;
}

ReducedSkeleton reduce_skeleton(const Skeleton& sk, const std::vector<int>& keep) {
    const int n = static_cast<int>(sk.joints.size());
    std::vector<int> kids(n, 0);
    for (const Joint& j : sk.joints)
        if (j.parent >= 0) ++kids[j.parent];
    std::vector<bool> kept(n, false);
    for (int i = 0; i < n; ++i) kept[i] = i == 0 || kids[i] != 1;
    for (int k : keep)
        if (k >= 0 && k < n) kept[k] = true;
    ReducedSkeleton r;
    r.reduced_of.assign(n, -1);
    for (int i = 0; i < n; ++i) {
        if (!kept[i]) continue;
        int ri = static_cast<int>(r.joint.size());
        r.reduced_of[i] = ri;
        r.joint.push_back(i);
        std::vector<int> chain{i};
        int p = sk.joints[i].parent;
        while (p >= 0 && !kept[p]) {
            chain.push_back(p);
            p = sk.joints[p].parent;
        }
        std::reverse(chain.begin(), chain.end());
        r.parent.push_back(p < 0 ? -1 : r.reduced_of[p]);
        r.chain.push_back(i == 0 ? std::vector<int>{} : chain);
    }
    const int m = static_cast<int>(r.joint.size());
    r.symmetric.assign(m, -1);
    r.leaf.assign(m, true);
    for (int a = 0; a < m; ++a) {
        int s = sk.joints[r.joint[a]].symmetric;
        if (s >= 0 && r.reduced_of[s] >= 0) r.symmetric[a] = r.reduced_of[s];
        if (r.parent[a] >= 0) r.leaf[r.parent[a]] = false;
    }
    return r;
}

struct EmbeddingProblem::Impl {
    const SphereGraph& graph;
    const Skeleton& skeleton;
    EmbeddingOptions options;
    ReducedSkeleton red;
    Points templ;                     // #J scaled template positions
    std::vector<double> chain_length; // #R template length of each reduced bone
    std::vector<std::vector<int>> cands;
    std::vector<int> pin_of; // #J index into options.pins or -1
    std::vector<int> main;   // spheres of component 0
    double foot_base = 0;
    int R = 0;

    // Cached weighted pair penalties: key (reduced joint, parent sphere) -> per-candidate.
    struct Block {
        std::vector<double> cost;            // per candidate of the joint; +inf if impossible
        std::vector<std::vector<int>> paths; // graph path candidate -> parent sphere
        double min = kInf;
    };
    std::unordered_map<long long, Block> blocks;

    Impl(const SphereGraph& g, const Skeleton& s, const EmbeddingOptions& o) : graph(g), skeleton(s), options(o) {}

    Vec3 center(int s) const { return graph.centers.row(s).transpose(); }
    double radius(int s) const { return graph.radii[s]; }
    double dist(int a, int b) const { return graph.path(a, b); }

    // Spheres on the shortest path from a to b, a first.
    std::vector<int> path(int a, int b) const {
        std::vector<int> out{a};
        int cur = a;
        const int S = static_cast<int>(graph.centers.rows());
        while (cur != b && static_cast<int>(out.size()) <= S) {
            int best = -1;
            double best_d = kInf;
            for (int w : graph.adjacency[cur]) {
                double d = (center(w) - center(cur)).norm() + dist(w, b);
                if (d < best_d) {
                    best_d = d;
                    best = w;
                }
            }
            if (best < 0) break;
            cur = best;
            out.push_back(cur);
        }
        return out;
    }

    // Joint positions along the graph path from sphere `from` (the reduced parent)
    // to `to` for chain r: one point per chain joint, the last at `to`.
    std::vector<Vec3> split_path(int r, int from, int to) const {
        const std::vector<int>& chain = red.chain[r];
        std::vector<Vec3> out(chain.size(), center(to));
        if (from == to) {
            std::fill(out.begin(), out.end(), center(from));
            return out;
        }
        std::vector<int> p = path(from, to);
        std::vector<Vec3> pts;
        for (int s : p) pts.push_back(center(s));
        std::vector<double> arc(pts.size(), 0.0);
        for (std::size_t i = 1; i < pts.size(); ++i) arc[i] = arc[i - 1] + (pts[i] - pts[i - 1]).norm();
        const double total = arc.back();
        const double L = chain_length[r];
        double acc = 0;
        int prev_joint = skeleton.joints[chain[0]].parent;
        std::size_t seg = 1;
        for (std::size_t k = 0; k + 1 < chain.size(); ++k) {
            int j = chain[k];
            acc += (templ.row(j) - templ.row(prev_joint)).norm();
            prev_joint = j;
            double target = L > 0 ? total * acc / L : total * double(k + 1) / double(chain.size());
            while (seg + 1 < pts.size() && arc[seg] < target) ++seg;
            double len = arc[seg] - arc[seg - 1];
            double t = len > 0 ? std::clamp((target - arc[seg - 1]) / len, 0.0, 1.0) : 1.0;
            out[k] = pts[seg - 1] + t * (pts[seg] - pts[seg - 1]);
        }
        return out;
    }

    bool is_foot(int r) const { return skeleton.joints[red.joint[r]].foot; }
    Vec3 tpos(int r) const { return templ.row(red.joint[r]).transpose(); }

    // Terms that depend only on the joint, its sphere and its parent's sphere.
    // Returns false when the bone is impossible.
    bool pair_terms(int r, int c, int p, PenaltyVector& t) const {
        t.fill(0.0);
        const double d = dist(c, p);
        if (!std::isfinite(d)) return false;
        const double play = kDistPlay * (radius(c) + radius(p));
        const double L = chain_length[r];
        if (d + play < 0.5 * L) return false;
        t[kShortBones] = cube(ramp(L / (d + play), 0.5, 0.0, 2.0, 3.0));

        const Vec3 tdir = unit(tpos(r) - tpos(red.parent[r]));
        const Vec3 v = center(c) - center(p);
        if (v.squaredNorm() > 1e-16) {
            double dot = unit(v).dot(tdir);
            if (dot < 0.0) return false;
            t[kWrongDirection] += 0.5 * std::max(0.0, sqr((1.0 - dot) * 4.0) - 0.1);
        }
        if (is_foot(r)) t[kFeet] = center(c).y() - foot_base;
        if (c == p) {
            t[kZeroLength] = 1.0;
            return true;
        }
        // Directions of the full skeleton's bones along the path.
        const std::vector<int>& chain = red.chain[r];
        if (chain.size() == 1) {
            Vec3 s = tpos(r) - tpos(red.parent[r]);
            double dot = unit(v).dot(unit(s));
            double pen = (1.0 - dot) * ramp(dot, -0.5, 6.0, 0.0, 1.0);
            t[kWrongDirectionUnreduced] = s.squaredNorm() * 50.0 * sqr(pen);
        } else {
            std::vector<Vec3> pts = split_path(r, p, c);
            Vec3 prev = center(p);
            int prev_joint = skeleton.joints[chain[0]].parent;
            for (std::size_t k = 0; k < chain.size(); ++k) {
                Vec3 s = (templ.row(chain[k]) - templ.row(prev_joint)).transpose();
                Vec3 seg = pts[k] - prev;
                prev = pts[k];
                prev_joint = chain[k];
                if (seg.squaredNorm() < 1e-24) continue;
                double dot = unit(seg).dot(unit(s));
                double pen = (1.0 - dot) * ramp(dot, -0.5, 6.0, 0.0, 1.0);
                t[kWrongDirectionUnreduced] += s.squaredNorm() * 50.0 * sqr(pen);
            }
        }
        // A chain end must not stop short of where the graph goes on.
        if (red.leaf[r] && pin_of[red.joint[r]] < 0) {
            const Vec3 big = unit(v);
            for (int o : graph.adjacency[c]) {
                if (radius(c) > 2.0 * radius(o)) continue;
                if (unit(center(o) - center(p)).dot(big) > 0.95 && unit(center(o) - center(c)).dot(big) > 0.8) {
                    t[kExtremity] = 1.0;
                    break;
                }
            }
        }
        return true;
    }

    // Lowest common ancestor in the reduced tree (parents have lower indices).
    int lca(int a, int b) const {
        while (a != b) {
            if (a < b)
                b = red.parent[b];
            else
                a = red.parent[a];
        }
        return a;
    }

    // Terms that depend on the other placed joints: match[0..r-1] are placed.
    // cpath: the graph path from c to the parent's sphere, when already known.
    bool context_terms(int r, int c, const std::vector<int>& match, const std::vector<char>& taken, PenaltyVector& t,
                       const std::vector<int>* cpath = nullptr) const {
        t.fill(0.0);
        const int pr = red.parent[r];
        const int p = match[pr];
        for (int i = 0; i < r; ++i) {
            if (i == r || red.parent[i] != pr) continue;
            Vec3 v = center(c) - center(match[i]);
            if (v.squaredNorm() < 1e-16) continue;
            double dot = unit(v).dot(unit(tpos(r) - tpos(i)));
            if (dot < -0.5) return false;
            t[kWrongDirection] += 0.5 * std::max(0.0, sqr((1.0 - dot) * 2.0) - 0.5);
        }
        const int v1 = red.symmetric[r];
        if (v1 >= 0 && v1 < r) {
            const int v2 = red.parent[v1];
            double d = dist(c, p);
            double dc = d + kDistPlay * (radius(c) + radius(p));
            double sd = dist(match[v1], match[v2]);
            double sdc = sd + kDistPlay * (radius(match[v1]) + radius(match[v2]));
            double noc = std::min(2.0, std::max(d / (sd + 1e-8), sd / (d + 1e-8)));
            double ratio = std::max(sd / dc, d / sdc);
            t[kLengthAsymmetry] = std::max(0.0, cube(noc * 0.2 + ratio * 0.8) - 1.2);
        }
        if (c != p) {
            std::vector<int> own;
            if (!cpath) own = path(c, p);
            const std::vector<int>& pp = cpath ? *cpath : own;
            double out = 0;
            for (int i = static_cast<int>(pp.size()) - 2; i >= 0; --i) {
                if (!taken[pp[i]]) continue;
                if (radius(pp[i]) < kThinSphere) return false;
                out += 0.5 / sqr(double(i + 1));
            }
            t[kVertexSharing] = out == 0.0 ? 0.0 : out + 0.5;
        }
        for (int i = 0; i < r; ++i) {
            if (i == pr) continue;
            int a = lca(r, i);
            double size = radius(c) + radius(match[i]);
            double g = dist(c, match[i]);
            double b = (a == r ? 0.0 : dist(c, match[a])) + dist(match[a], match[i]);
            if ((b + size) / (g + size) > 2.0) t[kShortDistance] += 1.0;
        }
        return true;
    }

    double weigh(const PenaltyVector& t, bool* too_big) const {
        double s = 0;
        for (int k = 0; k < kPenaltyTermCount; ++k) {
            double w = t[k] * options.weights[k];
            if (w > options.max_penalty) *too_big = true;
            s += w;
        }
        return s;
    }

    Block& block(int r, int p) {
        long long key = static_cast<long long>(r) * (graph.centers.rows() + 1) + p;
        auto it = blocks.find(key);
        if (it != blocks.end()) return it->second;
        Block b;
        const std::vector<int>& cs = cands[r];
        b.cost.assign(cs.size(), kInf);
        b.paths.resize(cs.size());
        auto eval = [&](std::size_t k) {
            PenaltyVector t;
            if (!pair_terms(r, cs[k], p, t)) return;
            b.paths[k] = path(cs[k], p);
            bool big = false;
            double w = weigh(t, &big);
            if (!big) b.cost[k] = w;
        };
        if (cs.size() >= 64)
            parallel_for(cs.size(), options.threads, eval);
        else
            for (std::size_t k = 0; k < cs.size(); ++k) eval(k);
        for (double c : b.cost) b.min = std::min(b.min, c);
        return blocks.emplace(key, std::move(b)).first->second;
    }

    // Spheres on the paths of the placed bones.
    void mark_taken(const std::vector<int>& match, int placed, std::vector<char>& taken) const {
        std::fill(taken.begin(), taken.end(), 0);
        if (placed > 0) taken[match[0]] = 1;
        for (int i = 1; i < placed; ++i)
            for (int s : path(match[i], match[red.parent[i]])) taken[s] = 1;
    }
    // The same from cached paths: cand[i] is the candidate index of joint i.
    void mark_taken_cached(const std::vector<int>& match, const std::vector<int>& cand, int placed,
                           std::vector<char>& taken) {
        std::fill(taken.begin(), taken.end(), 0);
        if (placed > 0) taken[match[0]] = 1;
        for (int i = 1; i < placed; ++i)
            for (int s : block(i, match[red.parent[i]]).paths[cand[i]]) taken[s] = 1;
    }
};

EmbeddingProblem::EmbeddingProblem(const SphereGraph& graph, const Skeleton& skeleton,
                                   const Eigen::AlignedBox3d& bounds, const EmbeddingOptions& options)
    : impl_(std::make_unique<Impl>(graph, skeleton, options)) {
    Impl& m = *impl_;
    validate_skeleton(skeleton, "skeleton '" + skeleton.name + "'");
    const int J = static_cast<int>(skeleton.joints.size());
    const int S = static_cast<int>(graph.centers.rows());
    for (int s = 0; s < S; ++s)
        if (graph.component.empty() || graph.component[s] == 0) m.main.push_back(s);
    if (m.main.empty()) throw RigError("the sphere graph is empty: nothing to embed the skeleton in");

    // The search prunes partial sums, which is only sound for non-negative terms.
    for (double w : options.weights)
        if (!(w >= 0.0) || !std::isfinite(w)) throw InputError("embedding: penalty weights must be finite and >= 0");
    m.pin_of.assign(J, -1);
    std::vector<int> keep;
    for (std::size_t k = 0; k < options.pins.size(); ++k) {
        int j = skeleton.find(options.pins[k].joint);
        if (j < 0)
            throw InputError("--pin: skeleton '" + skeleton.name + "' has no joint '" + options.pins[k].joint + "'");
        if (!options.pins[k].position.allFinite())
            throw InputError("--pin: non-finite position for joint '" + options.pins[k].joint + "'");
        m.pin_of[j] = static_cast<int>(k);
        keep.push_back(j);
    }
    m.red = reduce_skeleton(skeleton, keep);
    m.R = static_cast<int>(m.red.joint.size());

    // Scale the template to the character's height (the up axis is +Y here).
    double lo = kInf, hi = -kInf;
    for (const Joint& j : skeleton.joints) {
        lo = std::min(lo, j.position.y());
        hi = std::max(hi, j.position.y());
    }
    const double t_height = hi - lo;
    const double m_height = std::max(bounds.sizes().y(), 1e-9);
    double scale = t_height > 1e-12 ? options.template_scale * m_height / t_height : 1.0;
    if (t_height <= 1e-12) {
        // A flat template: use its overall size instead.
        Eigen::AlignedBox3d tb;
        for (const Joint& j : skeleton.joints) tb.extend(j.position);
        double size = tb.sizes().maxCoeff();
        scale = size > 1e-12 ? options.template_scale * bounds.sizes().maxCoeff() / size : 1.0;
    }
    m.templ.resize(J, 3);
    for (int i = 0; i < J; ++i) m.templ.row(i) = (skeleton.joints[i].position * scale).transpose();
    m.chain_length.assign(m.R, 0.0);
    for (int r = 1; r < m.R; ++r)
        for (int j : m.red.chain[r])
            m.chain_length[r] += (m.templ.row(j) - m.templ.row(skeleton.joints[j].parent)).norm();

    m.foot_base = kInf;
    for (int s : m.main) m.foot_base = std::min(m.foot_base, m.center(s).y());

    // Candidate spheres: fat joints in the largest spheres, chain ends at extremities.
    std::vector<int> by_radius = m.main;
    std::stable_sort(by_radius.begin(), by_radius.end(), [&](int a, int b) { return graph.radii[a] > graph.radii[b]; });
    std::vector<int> fat(by_radius.begin(),
                         by_radius.begin() +
                             std::min<std::size_t>(by_radius.size(), std::max(1, options.fat_candidates)));
    std::sort(fat.begin(), fat.end());
    std::vector<int> limbs;
    for (int s : m.main) {
        const Vec3 c = m.center(s);
        for (int e1 : graph.adjacency[s]) {
            bool continues = false;
            for (int e2 : graph.adjacency[s]) {
                if (m.radius(s) > 2.0 * m.radius(e2)) continue;
                if (unit(m.center(e2) - c).dot(unit(c - m.center(e1))) > 0.8) {
                    continues = true;
                    break;
                }
            }
            if (!continues) {
                limbs.push_back(s);
                break;
            }
        }
        if (graph.adjacency[s].empty()) limbs.push_back(s);
    }
    if (limbs.empty()) limbs = m.main;
    m.cands.resize(m.R);
    for (int r = 0; r < m.R; ++r) {
        const int j = m.red.joint[r];
        if (m.pin_of[j] >= 0) {
            const Vec3 target = options.pins[m.pin_of[j]].position;
            std::vector<std::pair<double, int>> near;
            for (int s : m.main) near.push_back({(m.center(s) - target).norm(), s});
            const std::size_t k = std::min(near.size(), std::size_t(std::max(1, options.pin_candidates)));
            std::partial_sort(near.begin(), near.begin() + std::ptrdiff_t(k), near.end()); // ties: lower index
            m.cands[r].clear();
            for (std::size_t i = 0; i < k; ++i) m.cands[r].push_back(near[i].second);
        } else if (skeleton.joints[j].fat) {
            m.cands[r] = fat;
        } else if (m.red.leaf[r]) {
            m.cands[r] = limbs;
        } else {
            m.cands[r] = m.main;
        }
    }
}

EmbeddingProblem::~EmbeddingProblem() = default;

const ReducedSkeleton& EmbeddingProblem::reduced() const { return impl_->red; }
const std::vector<std::vector<int>>& EmbeddingProblem::candidates() const { return impl_->cands; }
const Points& EmbeddingProblem::template_positions() const { return impl_->templ; }

double EmbeddingProblem::weighted(const PenaltyVector& t) const {
    double s = 0;
    for (int k = 0; k < kPenaltyTermCount; ++k) s += t[k] * impl_->options.weights[k];
    return s;
}

PenaltyVector EmbeddingProblem::penalty_vector(const std::vector<int>& spheres) const {
    const Impl& m = *impl_;
    if (static_cast<int>(spheres.size()) != m.R)
        throw InputError("penalty_vector: expected one sphere per reduced joint (" + std::to_string(m.R) + ")");
    const int S = static_cast<int>(m.graph.centers.rows());
    for (int s : spheres)
        if (s < 0 || s >= S) throw InputError("penalty_vector: sphere index out of range");
    PenaltyVector sum{};
    std::vector<char> taken(S, 0);
    for (int r = 1; r < m.R; ++r) {
        PenaltyVector a, b;
        const int p = spheres[m.red.parent[r]];
        m.mark_taken(spheres, r, taken);
        bool ok_pair = m.pair_terms(r, spheres[r], p, a);
        bool ok_ctx = m.context_terms(r, spheres[r], spheres, taken, b);
        if (!ok_pair || !ok_ctx) {
            // Which term failed is not tracked per term; charge the bone-length term.
            if (!ok_pair) a[kShortBones] = kNoMatch;
            if (!ok_ctx) b[kVertexSharing] = kNoMatch;
        }
        for (int k = 0; k < kPenaltyTermCount; ++k) sum[k] += a[k] + b[k];
    }
    return sum;
}

std::vector<int> EmbeddingProblem::search(std::size_t* expansions_out, bool* exhaustive_out, const Progress* progress,
                                          double bound_weight, bool greedy) {
    if (!(bound_weight >= 1.0)) throw InputError("embedding: the search's bound weight must be at least 1");
    Impl& m = *impl_;
    const int R = m.R;
    const int S = static_cast<int>(m.graph.centers.rows());
    struct Node {
        int up;     // parent node, -1 for the empty embedding
        int sphere; // sphere of joint depth-1
        int cand;   // its index in the joint's candidates
        int depth;  // joints placed
        double g, f;
    };
    std::vector<Node> nodes;
    nodes.push_back({-1, -1, -1, 0, 0.0, 0.0});
    // Smallest f first; ties: deeper first, then older (deterministic).
    auto worse = [&](int a, int b) {
        const Node& x = nodes[a];
        const Node& y = nodes[b];
        if (x.f != y.f) return x.f > y.f;
        if (x.depth != y.depth) return x.depth < y.depth;
        return a > b;
    };
    std::priority_queue<int, std::vector<int>, decltype(worse)> open(worse);
    open.push(0);
    std::vector<int> match(R, -1), cand(R, -1);
    std::vector<char> taken(S, 0);
    auto reconstruct = [&](int node) {
        for (int k = node; k >= 0 && nodes[k].depth > 0; k = nodes[k].up) {
            match[nodes[k].depth - 1] = nodes[k].sphere;
            cand[nodes[k].depth - 1] = nodes[k].cand;
        }
    };
    // Lower bound of the joints not placed whose parent is placed (placed = 0..depth-1), or
    // has a single candidate (a pin): that parent's sphere is known already.
    auto bound = [&](int depth) {
        double h = 0;
        for (int j = depth; j < R; ++j) {
            const int p = m.red.parent[j];
            if (p < 0) continue;
            if (p < depth)
                h += m.block(j, match[p]).min;
            else if (m.cands[p].size() == 1)
                h += m.block(j, m.cands[p][0]).min;
            else
                continue;
            if (h > m.options.max_penalty) break;
        }
        return h;
    };

    std::size_t expanded = 0;
    int best_partial = 0;
    int goal = -1;
    bool exhaustive = true;
    while (!open.empty()) {
        int cur = open.top();
        open.pop();
        const Node node = nodes[cur];
        if (node.depth == R) {
            goal = cur;
            break;
        }
        if (node.depth > nodes[best_partial].depth ||
            (node.depth == nodes[best_partial].depth && node.f < nodes[best_partial].f))
            best_partial = cur;
        if (++expanded > m.options.max_expansions) {
            exhaustive = false;
            break;
        }
        if ((expanded & 1023) == 0) check_cancel(progress);
        const int r = node.depth;
        reconstruct(cur);
        if (r == 0) {
            for (std::size_t k = 0; k < m.cands[0].size(); ++k) {
                const int c = m.cands[0][k];
                match[0] = c;
                double h = bound(1);
                if (h > m.options.max_penalty) continue;
                nodes.push_back({cur, c, static_cast<int>(k), 1, 0.0, bound_weight * h});
                open.push(static_cast<int>(nodes.size()) - 1);
            }
            continue;
        }
        m.mark_taken_cached(match, cand, r, taken);
        const int p = match[m.red.parent[r]];
        Impl::Block& blk = m.block(r, p);
        const std::vector<int>& cs = m.cands[r];
        for (std::size_t k = 0; k < cs.size(); ++k) {
            if (!std::isfinite(blk.cost[k])) continue;
            const int c = cs[k];
            PenaltyVector t;
            if (!m.context_terms(r, c, match, taken, t, &blk.paths[k])) continue;
            bool big = false;
            double g = node.g + blk.cost[k] + m.weigh(t, &big);
            if (big || g > m.options.max_penalty) continue;
            match[r] = c;
            double h = bound(r + 1);
            if (g + h > m.options.max_penalty) continue;
            nodes.push_back({cur, c, static_cast<int>(k), r + 1, g, g + bound_weight * h});
            open.push(static_cast<int>(nodes.size()) - 1);
        }
        match[r] = -1;
    }
    if (expansions_out) *expansions_out = expanded;
    if (goal >= 0) {
        if (exhaustive_out) *exhaustive_out = exhaustive;
        std::fill(match.begin(), match.end(), -1);
        reconstruct(goal);
        return match;
    }
    if (exhaustive) {
        throw RigError("skeleton '" + m.skeleton.name +
                       "' does not fit the character: no placement of its limbs fits inside the shape (a template "
                       "of another kind, or parts not where the template expects them; pick another with -s)");
    }
    // Budget exhausted: nothing, or the best partial embedding completed greedily.
    if (exhaustive_out) *exhaustive_out = false;
    if (!greedy) return {};
    std::fill(match.begin(), match.end(), -1);
    reconstruct(best_partial);
    std::fill(cand.begin(), cand.end(), -1);
    for (int r = nodes[best_partial].depth; r < R; ++r) {
        if (r == 0) {
            match[0] = m.cands[0][0];
            continue;
        }
        m.mark_taken(match, r, taken);
        Impl::Block& blk = m.block(r, match[m.red.parent[r]]);
        double best = kInf;
        int pick = -1;
        for (std::size_t k = 0; k < m.cands[r].size(); ++k) {
            PenaltyVector t;
            double c = blk.cost[k];
            if (!std::isfinite(c)) c = 1e6;
            if (m.context_terms(r, m.cands[r][k], match, taken, t)) {
                bool big = false;
                c += m.weigh(t, &big);
            } else {
                c += 1e6;
            }
            if (c < best) {
                best = c;
                pick = m.cands[r][k];
            }
        }
        match[r] = pick >= 0 ? pick : m.cands[r][0];
    }
    return match;
}

Points EmbeddingProblem::place_joints(const std::vector<int>& spheres) const {
    const Impl& m = *impl_;
    const int J = static_cast<int>(m.skeleton.joints.size());
    Points out(J, 3);
    out.row(m.red.joint[0]) = m.center(spheres[0]).transpose();
    for (int r = 1; r < m.R; ++r) {
        std::vector<Vec3> pts = m.split_path(r, spheres[m.red.parent[r]], spheres[r]);
        for (std::size_t k = 0; k < pts.size(); ++k) out.row(m.red.chain[r][k]) = pts[k].transpose();
    }
    for (int j = 0; j < J; ++j)
        if (m.pin_of[j] >= 0) out.row(j) = m.options.pins[m.pin_of[j]].position.transpose();
    return out;
}

Embedding embed_skeleton(const Discretization& disc, const Skeleton& skeleton, const Eigen::AlignedBox3d& bounds,
                         const EmbeddingOptions& options, const Progress* progress) {
    report_progress(progress, "embedding", 0.0);
    EmbeddingProblem problem(disc.graph, skeleton, bounds, options);
    Embedding e;
    // The optimal search; should it run out of budget, weighted searches (bounded
    // suboptimal), and only then a greedy completion.
    e.expansions = 0;
    for (const double w : {1.0, 2.0, 4.0}) {
        std::size_t n = 0;
        bool reached = true;
        e.spheres = problem.search(&n, &reached, progress, w, w == 4.0);
        e.expansions += n;
        if (e.spheres.empty()) continue;
        e.bound_weight = reached ? w : 0.0;
        // What happened and what to do first; the search's own terms last, for a bug report.
        const std::string budget = "search stopped after " + std::to_string(options.max_expansions) + " expansions";
        if (!reached)
            log_warning(progress, "the search for where the skeleton fits gave up, and the rig was finished from its "
                                  "best partial fit: check the limbs, and pin a hand or foot with --pin JOINT=x,y,z "
                                  "to narrow the search (" +
                                      budget +
                                      ", and so did those with the lower bound weighted by 2 and 4; the "
                                      "best partial embedding was completed greedily)");
        else if (w > 1.0)
            log_warning(progress, "the search for where the skeleton fits gave up before the best fit, and the rig "
                                  "uses a close one: check the limbs; pinning a hand or foot with --pin narrows the "
                                  "search (" +
                                      budget + "; with the lower bound weighted by " + std::to_string(int(w)) +
                                      " it found an embedding within " + std::to_string(int(w)) +
                                      " times the optimal penalty)");
        break;
    }
    e.reduced = problem.reduced();
    e.joints = problem.place_joints(e.spheres);
    e.template_positions = problem.template_positions();
    e.terms = problem.penalty_vector(e.spheres);
    e.penalty = problem.weighted(e.terms);
    e.pinned.assign(skeleton.joints.size(), false);
    for (const JointPin& p : options.pins) e.pinned[skeleton.find(p.joint)] = true;
    report_progress(progress, "embedding", 1.0);
    return e;
}

} // namespace autorig
