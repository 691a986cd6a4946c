#include "autorig/embed/skeletonize.h"

#include "autorig/core/bvh.h"
#include "autorig/core/errors.h"
#include "autorig/core/skeleton.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numeric>
#include <set>
#include <string>

namespace autorig {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// A branch of the join tree: spheres between a junction (or tip) and the junction below.
struct Segment {
    std::vector<int> spheres;  ///< in sweep order (decreasing distance from the root)
    std::vector<int> children; ///< segments whose junction is this segment's top
    int parent = -1;
    bool alive = true;
    Vec3 junction{0, 0, 0}; ///< where the children meet (segments with children)
    double junction_r = 0.0;
};

/// A point of a branch's centre curve.
struct CurvePoint {
    Vec3 p{0, 0, 0};
    double r = 0.0;
};

/// A joint while the skeleton is being built.
struct Node {
    enum Kind { Root, Junction, Inner, Tip };
    Vec3 p{0, 0, 0};
    double r = 0.0;
    int parent = -1;
    Kind kind = Inner;
    double significance = kInf; ///< Douglas-Peucker ratio of an inner joint (inf: a branch end)
    bool removed = false;
};

struct UnionFind {
    std::vector<int> parent;
    explicit UnionFind(int n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
    int find(int x) {
        while (parent[x] != x) x = parent[x] = parent[parent[x]];
        return x;
    }
};

/// Groups a segment's spheres into bands of geodesic distance; returns the curve from the
/// band nearest the root to the farthest.
std::vector<CurvePoint> segment_curve(const Segment& seg, const SphereGraph& g, const Eigen::VectorXd& dist,
                                      double band) {
    std::vector<CurvePoint> out;
    std::size_t k = 0;
    const auto& s = seg.spheres; // decreasing distance already
    while (k < s.size()) {
        const double d0 = dist[s[k]];
        double rmax = g.radii[s[k]];
        Vec3 sum = Vec3::Zero();
        double wsum = 0.0;
        std::size_t e = k;
        while (e < s.size()) {
            const double r = g.radii[s[e]];
            const double m = std::max(rmax, r);
            if (e > k && d0 - dist[s[e]] >= band * m) break;
            rmax = m;
            const double w = r * r * r;
            sum += w * g.centers.row(s[e]).transpose();
            wsum += w;
            ++e;
        }
        out.push_back({sum / wsum, rmax});
        k = e;
    }
    std::reverse(out.begin(), out.end());
    return out;
}

/// Radius-aware Douglas-Peucker on curve[a..b]: marks kept points and their ratio.
void simplify(const std::vector<CurvePoint>& c, int a, int b, double tol, std::vector<double>& kept) {
    if (b - a < 2) return;
    int best = -1;
    double worst = -1.0;
    const Vec3 pa = c[a].p, pb = c[b].p;
    const Vec3 ab = pb - pa;
    const double len2 = ab.squaredNorm();
    for (int i = a + 1; i < b; ++i) {
        const double t = len2 > 0 ? std::clamp((c[i].p - pa).dot(ab) / len2, 0.0, 1.0) : 0.0;
        const Vec3 q = pa + t * ab;
        const double rc = c[a].r + t * (c[b].r - c[a].r);
        const double dev = (c[i].p - q).norm() + std::abs(c[i].r - rc);
        const double ratio = dev / std::max(c[i].r, 1e-12);
        if (ratio > worst) {
            worst = ratio;
            best = i;
        }
    }
    if (worst <= tol) return;
    kept[best] = worst;
    simplify(c, a, best, tol, kept);
    simplify(c, best, b, tol, kept);
}

/// Distance along u from p to the surface (first crossing of the field's zero level), or
/// -1 when p is not inside.
double to_surface(const DistanceField& field, const Vec3& p, const Vec3& u, double step) {
    if (field.distance(p) >= 0.0) return -1.0;
    double lo = 0.0, hi = -1.0;
    for (double t = step; t <= 2.0; t += step) {
        if (field.distance(p + t * u) >= 0.0) {
            hi = t;
            break;
        }
        lo = t;
    }
    if (hi < 0) return -1.0;
    for (int it = 0; it < 30; ++it) {
        const double m = 0.5 * (lo + hi);
        (field.distance(p + m * u) >= 0.0 ? hi : lo) = m;
    }
    return lo;
}

void check_options(const SkeletonizeOptions& o) {
    auto bad = [](const std::string& what) { throw InputError("skeletonize: " + what); };
    if (!(o.tolerance > 0) || !std::isfinite(o.tolerance)) bad("--tolerance must be a positive number");
    if (!(o.min_bone >= 0) || !std::isfinite(o.min_bone)) bad("--min-bone must be zero or positive");
    if (o.max_joints != 0 && o.max_joints < 2) bad("--max-joints must be 0 (no limit) or at least 2");
    if (!(o.spur >= 0) || !std::isfinite(o.spur)) bad("spur factor must be zero or positive");
    if (!(o.band > 0) || !std::isfinite(o.band)) bad("band factor must be positive");
    if (!(o.tip_reach > 0 && o.tip_reach <= 1)) bad("tip reach must be in (0, 1]");
    if (o.smoothing < 0) bad("smoothing passes must be zero or more");
}

} // namespace

Skeleton skeletonize(const Discretization& disc, const SkeletonizeOptions& options, const Progress* progress,
                     SkeletonizeReport* report) {
    check_options(options);
    SkeletonizeReport rep;
    const SphereGraph& g = disc.graph;
    const int n = static_cast<int>(g.centers.rows());
    std::vector<int> main;
    for (int s = 0; s < n; ++s)
        if (g.component[s] == 0) main.push_back(s);
    if (main.empty()) throw RigError("skeletonize: no spheres in the main body");
    rep.spheres = main.size();

    // Root: the most central sphere (least geodesic eccentricity); of those within 5% of the
    // least, the largest (ties: lower index).
    std::vector<double> ecc(main.size(), 0.0);
    for (std::size_t a = 0; a < main.size(); ++a)
        for (int t : main) ecc[a] = std::max(ecc[a], g.path(main[a], t));
    const double least = *std::min_element(ecc.begin(), ecc.end());
    int root = -1;
    for (std::size_t a = 0; a < main.size(); ++a)
        if (ecc[a] <= 1.05 * least && (root < 0 || g.radii[main[a]] > g.radii[root])) root = main[a];
    rep.root_sphere = root;
    Eigen::VectorXd dist = Eigen::VectorXd::Constant(n, kInf);
    for (int s : main) dist[s] = g.path(root, s);

    // 1. Join tree of the distance from the root: sweep from the farthest sphere inwards;
    //    a sphere without a farther neighbour starts a branch (a tip), one joining two
    //    branches is a junction unless the younger one is a spur.
    std::vector<int> order = main;
    std::sort(order.begin(), order.end(), [&](int a, int b) { return dist[a] != dist[b] ? dist[a] > dist[b] : a < b; });
    UnionFind uf(n);
    std::vector<char> done(n, 0);
    std::vector<Segment> segs;
    std::vector<int> comp_seg(n, -1), comp_tip(n, -1); // per union-find root
    auto drop_subtree = [&](int s) {
        std::vector<int> stack{s};
        while (!stack.empty()) {
            const int x = stack.back();
            stack.pop_back();
            segs[x].alive = false;
            for (int c : segs[x].children) stack.push_back(c);
        }
    };
    for (int v : order) {
        std::vector<int> comps;
        double local = g.radii[v];
        for (int w : g.adjacency[v]) {
            local = std::max(local, g.radii[w]);
            if (done[w]) comps.push_back(uf.find(w));
        }
        std::sort(comps.begin(), comps.end());
        comps.erase(std::unique(comps.begin(), comps.end()), comps.end());
        done[v] = 1;
        if (comps.empty()) {
            comp_seg[v] = static_cast<int>(segs.size());
            comp_tip[v] = v;
            segs.push_back({{v}, {}, -1, true});
            continue;
        }
        // Elder first: the branch reaching farthest (ties: lower sphere index).
        std::sort(comps.begin(), comps.end(), [&](int a, int b) {
            const int ta = comp_tip[a], tb = comp_tip[b];
            return dist[ta] != dist[tb] ? dist[ta] > dist[tb] : ta < tb;
        });
        const int elder = comps.front();
        std::vector<int> significant;
        for (std::size_t k = 1; k < comps.size(); ++k) {
            const int tip = comp_tip[comps[k]];
            const double reach = dist[tip] - dist[v] + g.radii[tip];
            if (reach >= options.spur * local) {
                significant.push_back(comps[k]);
            } else {
                drop_subtree(comp_seg[comps[k]]);
                ++rep.spurs;
            }
        }
        int seg = comp_seg[elder];
        if (!significant.empty()) {
            const int p = static_cast<int>(segs.size());
            segs.push_back({{v}, {}, -1, true});
            // The junction: the centre of the largest sphere where the branches meet.
            int big = v;
            for (int w : g.adjacency[v])
                if (g.radii[w] > g.radii[big] || (g.radii[w] == g.radii[big] && w < big)) big = w;
            segs[p].junction = g.centers.row(big).transpose();
            segs[p].junction_r = g.radii[big];
            significant.insert(significant.begin(), elder);
            for (int c : significant) {
                segs[comp_seg[c]].parent = p;
                segs[p].children.push_back(comp_seg[c]);
            }
            seg = p;
        } else {
            segs[seg].spheres.push_back(v);
        }
        const int tip = comp_tip[elder];
        for (int c : comps) uf.parent[c] = v;
        uf.parent[v] = v;
        comp_seg[v] = seg;
        comp_tip[v] = tip;
    }
    const int root_seg = comp_seg[uf.find(root)];
    report_progress(progress, "skeletonize", 0.5);

    // 2. Centre curves: each segment from its junction below (the parent's top point) up.
    std::vector<std::vector<CurvePoint>> curve(segs.size());
    std::function<void(int)> make_curve = [&](int s) {
        curve[s] = segment_curve(segs[s], g, dist, options.band);
        if (!segs[s].children.empty()) curve[s].back() = {segs[s].junction, segs[s].junction_r};
        if (segs[s].parent >= 0) curve[s].insert(curve[s].begin(), curve[segs[s].parent].back());
        for (int c : segs[s].children)
            if (segs[c].alive) make_curve(c);
    };
    make_curve(root_seg);
    auto alive_children = [&](int s) {
        std::vector<int> out;
        for (int c : segs[s].children)
            if (segs[c].alive) out.push_back(c);
        return out;
    };

    // A junction whose branches all died is no junction: merge the segment with its one
    // remaining child (or make it an end).
    std::function<void(int)> splice = [&](int s) {
        for (;;) {
            const std::vector<int> kids = alive_children(s);
            if (kids.size() != 1) break;
            const int c = kids.front();
            curve[s].insert(curve[s].end(), curve[c].begin() + 1, curve[c].end());
            segs[s].children = segs[c].children;
            for (int cc : segs[s].children) segs[cc].parent = s;
            segs[c].alive = false;
        }
        for (int c : alive_children(s)) splice(c);
    };
    splice(root_seg);

    // The root's own segment is a stub when, seen from the junction above it, it would be a
    // spur: the root then sits at that junction. A stub under two end branches is a single
    // chain (the root in its middle): one curve from end to end, rooted at the thicker end
    // (ties: the lower, then the one at smaller x, z).
    {
        const std::vector<int> kids = alive_children(root_seg);
        bool stub = false;
        if (!kids.empty()) {
            const auto& c = curve[root_seg];
            double len = 0.0, local = 0.0;
            for (std::size_t i = 0; i < c.size(); ++i) {
                if (i > 0) len += (c[i].p - c[i - 1].p).norm();
                local = std::max(local, c[i].r);
            }
            stub = len + c.front().r < options.spur * local;
            if (stub) curve[root_seg].erase(curve[root_seg].begin(), curve[root_seg].end() - 1);
        }
        const bool chain =
            stub && kids.size() == 2 && alive_children(kids[0]).empty() && alive_children(kids[1]).empty();
        if (chain) {
            std::vector<CurvePoint> a = curve[kids[0]], b = curve[kids[1]];
            std::reverse(a.begin(), a.end());
            a.insert(a.end(), b.begin() + 1, b.end());
            curve[root_seg] = a;
            segs[root_seg].children.clear();
            segs[kids[0]].alive = segs[kids[1]].alive = false;
        }
        if (alive_children(root_seg).empty()) {
            auto& c = curve[root_seg];
            auto end_radius = [&](bool front) {
                double len = 0, total = 0;
                for (std::size_t i = 1; i < c.size(); ++i) total += (c[i].p - c[i - 1].p).norm();
                double sum = 0;
                int cnt = 0;
                for (std::size_t k = 0; k < c.size(); ++k) {
                    const std::size_t i = front ? k : c.size() - 1 - k;
                    if (k > 0) {
                        const std::size_t j = front ? i - 1 : i + 1;
                        len += (c[i].p - c[j].p).norm();
                    }
                    if (k > 0 && len > 0.25 * total) break;
                    sum += c[i].r;
                    ++cnt;
                }
                return sum / std::max(cnt, 1);
            };
            const double rf = end_radius(true), rb = end_radius(false);
            const Vec3 pf = c.front().p, pb = c.back().p;
            bool flip = false;
            if (std::abs(rf - rb) > 0.05 * std::max(rf, rb)) {
                flip = rb > rf;
            } else {
                for (int k : {1, 0, 2}) {
                    if (std::abs(pf[k] - pb[k]) > 1e-9) {
                        flip = pb[k] < pf[k];
                        break;
                    }
                }
            }
            if (flip) std::reverse(c.begin(), c.end());
        }
    }

    // 3. Douglas-Peucker per segment; joints: root, kept points, segment tops, tips.
    std::vector<Node> nodes;
    const CurvePoint& r0 = curve[root_seg].front();
    nodes.push_back({r0.p, r0.r, -1, Node::Root, kInf, false});
    std::function<void(int, int)> emit = [&](int s, int base) {
        // Light smoothing of the band centroids (ends fixed) against zig-zags in sheets.
        std::vector<CurvePoint> c = curve[s];
        for (int pass = 0; pass < options.smoothing; ++pass) {
            const std::vector<CurvePoint> prev = c;
            for (std::size_t i = 1; i + 1 < c.size(); ++i) {
                c[i].p = 0.25 * prev[i - 1].p + 0.5 * prev[i].p + 0.25 * prev[i + 1].p;
                c[i].r = 0.25 * prev[i - 1].r + 0.5 * prev[i].r + 0.25 * prev[i + 1].r;
            }
        }
        const int m = static_cast<int>(c.size()) - 1;
        if (m >= 1) {
            std::vector<double> kept(c.size(), -1.0);
            simplify(c, 0, m, options.tolerance, kept);
            for (int i = 1; i < m; ++i)
                if (kept[i] >= 0) {
                    nodes.push_back({c[i].p, c[i].r, base, Node::Inner, kept[i], false});
                    base = static_cast<int>(nodes.size()) - 1;
                }
        }
        const std::vector<int> kids = alive_children(s);
        int top = base;
        if (m >= 1) {
            nodes.push_back({c[m].p, c[m].r, base, kids.empty() ? Node::Inner : Node::Junction, kInf, false});
            top = static_cast<int>(nodes.size()) - 1;
        } else if (!kids.empty() && nodes[top].kind != Node::Root) {
            nodes[top].kind = Node::Junction;
        }
        if (kids.empty()) {
            // Tip: on along the branch's last direction, near the surface.
            const Vec3 e = c[m].p;
            Vec3 u = Vec3::Zero();
            for (int i = m - 1; i >= 0; --i) {
                u = e - c[i].p;
                if (u.norm() >= c[m].r) break;
            }
            if (u.norm() < 1e-12) u = Vec3(0, 1, 0);
            u.normalize();
            const double step = std::max(0.25 * c[m].r, 1e-3);
            const double t = to_surface(disc.field, e, u, step);
            const double reach = t > 0 ? options.tip_reach * t : 0.5 * std::max(c[m].r, 1e-3);
            nodes.push_back({e + std::max(reach, 1e-4) * u, 0.0, top, Node::Tip, kInf, false});
            return;
        }
        std::vector<int> sorted = kids;
        for (int k : sorted) emit(k, top);
    };
    emit(root_seg, 0);
    report_progress(progress, "skeletonize", 0.8);

    // 4. Merge bones shorter than min_bone, shortest first: an inner joint goes (its child
    //    hangs from its parent); two junctions become one (the parent keeps its place unless
    //    the child was its only child).
    auto children_of = [&](int x) {
        std::vector<int> out;
        for (int k = 0; k < static_cast<int>(nodes.size()); ++k)
            if (!nodes[k].removed && nodes[k].parent == x) out.push_back(k);
        return out;
    };
    auto remove_node = [&](int x) {
        for (int c : children_of(x)) nodes[c].parent = nodes[x].parent;
        nodes[x].removed = true;
    };
    for (;;) {
        double best = kInf;
        int bx = -1, bmode = 0;
        for (int k = 1; k < static_cast<int>(nodes.size()); ++k) {
            const Node& nd = nodes[k];
            if (nd.removed) continue;
            const double up = (nd.p - nodes[nd.parent].p).norm();
            if (nd.kind == Node::Inner) {
                double len = up;
                for (int c : children_of(k)) len = std::min(len, (nodes[c].p - nd.p).norm());
                if (len < options.min_bone && len < best) {
                    best = len;
                    bx = k;
                    bmode = 0;
                }
            } else if (nd.kind == Node::Junction && nodes[nd.parent].kind != Node::Inner) {
                // Two junctions closer than min_bone, or one inside the other's sphere, are one.
                const double limit = std::max(options.min_bone, std::max(nd.r, nodes[nd.parent].r));
                if (up < limit && up < best) {
                    best = up;
                    bx = k;
                    bmode = 1;
                }
            }
        }
        if (bx < 0) break;
        if (bmode == 1) {
            const int p = nodes[bx].parent;
            if (children_of(p).size() == 1) {
                nodes[p].p = nodes[bx].p;
                nodes[p].r = nodes[bx].r;
            }
            if (nodes[p].kind != Node::Root) nodes[p].kind = Node::Junction;
        }
        remove_node(bx);
        ++rep.merged;
    }

    // 5. At most max_joints: least significant inner joints first, then shortest end branches.
    auto count_alive = [&]() {
        int c = 0;
        for (const Node& nd : nodes) c += nd.removed ? 0 : 1;
        return c;
    };
    while (options.max_joints > 0 && count_alive() > options.max_joints) {
        int bx = -1;
        for (int k = 1; k < static_cast<int>(nodes.size()); ++k) {
            const Node& nd = nodes[k];
            if (nd.removed || nd.kind != Node::Inner) continue;
            if (bx < 0 || nd.significance < nodes[bx].significance) bx = k;
        }
        if (bx >= 0) {
            remove_node(bx);
            ++rep.dropped;
            continue;
        }
        // Only junctions and tips are left: drop the tip closest to its junction.
        int bt = -1;
        double bl = kInf;
        for (int k = 1; k < static_cast<int>(nodes.size()); ++k) {
            const Node& nd = nodes[k];
            if (nd.removed || nd.kind != Node::Tip) continue;
            const double len = (nd.p - nodes[nd.parent].p).norm();
            if (len < bl) {
                bl = len;
                bt = k;
            }
        }
        if (bt < 0) break;
        const int p = nodes[bt].parent;
        nodes[bt].removed = true;
        ++rep.dropped;
        if (nodes[p].kind == Node::Junction && children_of(p).size() == 1) nodes[p].kind = Node::Inner;
        if (nodes[p].kind != Node::Root && children_of(p).empty()) nodes[p].kind = Node::Tip;
    }

    // 6. Order and names: depth first from the root, longer subtrees first; a branch runs
    //    from a child of the root or of a junction to the next junction or tip.
    const int nn = static_cast<int>(nodes.size());
    std::vector<std::vector<int>> kids(nn);
    for (int k = 1; k < nn; ++k)
        if (!nodes[k].removed) kids[nodes[k].parent].push_back(k);
    std::vector<double> subtree(nn, 0.0);
    for (int k = nn - 1; k >= 1; --k) { // children come after parents in `nodes`
        if (nodes[k].removed) continue;
        subtree[k] += (nodes[k].p - nodes[nodes[k].parent].p).norm();
        subtree[nodes[k].parent] += subtree[k];
    }
    for (auto& list : kids)
        std::sort(list.begin(), list.end(),
                  [&](int a, int b) { return subtree[a] != subtree[b] ? subtree[a] > subtree[b] : a < b; });
    Skeleton sk;
    sk.name = "auto";
    sk.space = SkeletonSpace::Mesh;
    std::vector<int> out_index(nn, -1);
    int branch_count = 0;
    std::function<void(int, int, int)> visit = [&](int k, int branch, int pos) {
        Joint j;
        j.name = k == 0 ? std::string("root") : "branch" + std::to_string(branch) + "_" + std::to_string(pos);
        j.parent = k == 0 ? -1 : out_index[nodes[k].parent];
        j.position = nodes[k].p;
        j.tip = nodes[k].kind == Node::Tip;
        out_index[k] = static_cast<int>(sk.joints.size());
        sk.joints.push_back(j);
        if (kids[k].size() == 1 && k != 0) {
            visit(kids[k][0], branch, pos + 1);
        } else {
            for (int c : kids[k]) visit(c, ++branch_count, 1);
        }
    };
    visit(0, 0, 0);
    if (sk.joints.size() < 2)
        throw RigError("skeletonize: the main body gives a single joint (too small or too round)");

    // Flags: thick joints, mirror pairs about the box's centre plane, feet.
    double rmax = 0.0;
    for (const Node& nd : nodes)
        if (!nd.removed) rmax = std::max(rmax, nd.r);
    for (int k = 0; k < nn; ++k)
        if (out_index[k] >= 0 && nodes[k].kind != Node::Tip && nodes[k].r >= 0.6 * rmax)
            sk.joints[out_index[k]].fat = true;
    for (Joint& j : sk.joints) j.position.x() -= 0.5;
    infer_symmetry(sk);
    for (Joint& j : sk.joints) j.position.x() += 0.5;
    infer_feet(sk);
    validate_skeleton(sk, "skeletonize");
    for (const Joint& j : sk.joints) {
        rep.tips += j.tip ? 1 : 0;
        rep.junctions += sk.children(&j - sk.joints.data()).size() >= 2 ? 1 : 0;
    }
    report_progress(progress, "skeletonize", 1.0);
    if (report) *report = rep;
    return sk;
}

Skeleton skeleton_to_input(const Skeleton& unit, const Frame& frame) {
    Skeleton out = unit;
    out.space = SkeletonSpace::Mesh;
    for (Joint& j : out.joints) j.position = frame.to_input(j.position);
    return out;
}

Skeleton skeletonize_mesh(const RepairedMesh& mesh, const Frame& frame, const SkeletonizeOptions& options, int threads,
                          const Progress* progress, StageTimes* times, const std::string& source,
                          SkeletonizeReport* report) {
    check_options(options);
    const Points U = frame.to_unit(mesh.V);
    DiscretizeOptions dopt;
    dopt.threads = threads;
    dopt.source = source;
    const Discretization disc = discretize(U, mesh.F, dopt, progress, times);
    check_cancel(progress);
    ScopedTimer t(times, "skeletonize");
    return skeleton_to_input(skeletonize(disc, options, progress, report), frame);
}

namespace {

// Joints placed afresh where old joints were lost take those joints' names, so a template
// rig keeps `head` rather than an automatic `branch4_1`: closest pairs first, one to one, tips
// with tips. A new joint farther from the old one than the old one was from its nearest kept
// ancestor lies beyond the part the edit changed and stands for something else.
// New joints are out.joints[first_new..].
void inherit_old_names(const Skeleton& old, const std::vector<char>& kept, Skeleton& out, int first_new) {
    struct Pair {
        double d;
        int fresh, old;
    };
    std::vector<Pair> pairs;
    for (int j = 0; j < static_cast<int>(old.joints.size()); ++j) {
        if (kept[j]) continue;
        int a = old.joints[j].parent;
        while (a >= 0 && !kept[a]) a = old.joints[a].parent;
        if (a < 0) continue;
        const double reach = (old.joints[j].position - old.joints[a].position).norm();
        for (int k = first_new; k < static_cast<int>(out.joints.size()); ++k) {
            const double d = (out.joints[k].position - old.joints[j].position).norm();
            if (out.joints[k].tip == old.joints[j].tip && d <= reach) pairs.push_back({d, k, j});
        }
    }
    std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
        if (a.d != b.d) return a.d < b.d;
        return a.fresh != b.fresh ? a.fresh < b.fresh : a.old < b.old;
    });
    std::vector<char> named(out.joints.size(), 0), used(old.joints.size(), 0);
    std::vector<std::string> names(out.joints.size());
    for (const Pair& p : pairs)
        if (!named[p.fresh] && !used[p.old]) {
            named[p.fresh] = used[p.old] = 1;
            names[p.fresh] = old.joints[p.old].name;
        }
    // A fresh name equal to an inherited one moves aside (old names are unique among themselves).
    std::set<std::string> taken;
    for (std::size_t k = 0; k < out.joints.size(); ++k) taken.insert(named[k] ? names[k] : out.joints[k].name);
    for (std::size_t k = 0; k < out.joints.size(); ++k) {
        if (named[k]) {
            out.joints[k].name = names[k];
            continue;
        }
        const std::string base = out.joints[k].name;
        bool clash = false;
        for (std::size_t o = 0; o < out.joints.size(); ++o) clash = clash || (named[o] && names[o] == base);
        if (!clash) continue;
        std::string name = base;
        for (int s = 2; taken.count(name); ++s) name = base + "_" + std::to_string(s);
        out.joints[k].name = name;
        taken.insert(name);
    }
}

} // namespace

Skeleton reuse_skeleton(const Rig& old_rig, const Points& V, const Triangles& F, const Skeleton& fresh,
                        const ReuseOptions& options, ReuseReport* report) {
    ReuseReport rep;
    const Points& V0 = old_rig.mesh.V;
    const Triangles& F0 = old_rig.mesh.F;
    const Skeleton& old = old_rig.skeleton;
    if (V0.rows() == 0 || F0.rows() == 0) throw InputError("--reuse: the old rig has no mesh");
    if (V.rows() == 0 || F.rows() == 0) throw InputError("--reuse: the new mesh has no faces");
    validate_skeleton(old, "--reuse (old rig)");
    const TriangleBVH b0(V0, F0), b1(V, F);
    auto diag = [](const Points& P) { return (P.colwise().maxCoeff() - P.colwise().minCoeff()).norm(); };
    const double eps = options.surface_tolerance * std::max(diag(V0), diag(V));
    const double eps2 = eps * eps;
    // Surface vertices that are not on the other mesh.
    std::vector<char> moved0(V0.rows()), moved1(V.rows());
    for (Eigen::Index i = 0; i < V0.rows(); ++i) moved0[i] = b1.closest_point(V0.row(i).transpose()).distance_sq > eps2;
    for (Eigen::Index i = 0; i < V.rows(); ++i) moved1[i] = b0.closest_point(V.row(i).transpose()).distance_sq > eps2;
    auto unchanged_ball = [&](const Vec3& c, double radius) {
        const double rho2 = std::pow(std::max(radius, 10 * eps), 2);
        for (Eigen::Index i = 0; i < V0.rows(); ++i)
            if (moved0[i] && (Vec3(V0.row(i).transpose()) - c).squaredNorm() <= rho2) return false;
        for (Eigen::Index i = 0; i < V.rows(); ++i)
            if (moved1[i] && (Vec3(V.row(i).transpose()) - c).squaredNorm() <= rho2) return false;
        return true;
    };
    // Local radius: distance to the surface (a tip: at least its parent's).
    auto local_radii = [](const Skeleton& s, const TriangleBVH& b) {
        std::vector<double> r(s.joints.size());
        for (std::size_t j = 0; j < s.joints.size(); ++j)
            r[j] = std::sqrt(b.closest_point(s.joints[j].position).distance_sq);
        for (std::size_t j = 0; j < s.joints.size(); ++j)
            if (s.joints[j].tip && s.joints[j].parent >= 0) r[j] = std::max(r[j], r[s.joints[j].parent]);
        return r;
    };
    const int no = static_cast<int>(old.joints.size()), nf = static_cast<int>(fresh.joints.size());
    const std::vector<double> r0 = local_radii(old, b0), r1 = local_radii(fresh, b1);

    // Kept: old joints whose surroundings, and their ancestors', did not change.
    std::vector<char> kept(no, 0);
    for (int j = 0; j < no; ++j) {
        const bool same = unchanged_ball(old.joints[j].position, options.region * r0[j]);
        rep.unchanged_old += same ? 1 : 0;
        kept[j] = same && (old.joints[j].parent < 0 || kept[old.joints[j].parent]);
    }
    if (!kept[0]) {
        // Nothing is kept, so no joint re-places one: a whole new tree keeps its own names.
        rep.recomputed = fresh.joints.size();
        for (const Joint& j : fresh.joints) rep.new_names.push_back(j.name);
        if (report) *report = rep;
        return fresh;
    }

    // Fresh joints standing for kept old ones: closest pairs first, one to one.
    struct Pair {
        double d;
        int fresh, old;
    };
    std::vector<Pair> pairs;
    for (int k = 0; k < nf; ++k)
        for (int j = 0; j < no; ++j) {
            if (!kept[j] || fresh.joints[k].tip != old.joints[j].tip) continue;
            const double d = (fresh.joints[k].position - old.joints[j].position).norm();
            if (d <= options.match * std::max(r0[j], eps)) pairs.push_back({d, k, j});
        }
    std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
        if (a.d != b.d) return a.d < b.d;
        return a.fresh != b.fresh ? a.fresh < b.fresh : a.old < b.old;
    });
    std::vector<int> match(nf, -1);
    std::vector<char> used(no, 0);
    for (const Pair& p : pairs)
        if (match[p.fresh] < 0 && !used[p.old]) {
            match[p.fresh] = p.old;
            used[p.old] = 1;
        }
    if (match[0] < 0 && !used[0]) {
        match[0] = 0;
        used[0] = 1;
    }

    // Output: the kept old joints as they were, then fresh subtrees for what changed.
    Skeleton out;
    out.name = old.name.empty() ? fresh.name : old.name;
    out.space = SkeletonSpace::Mesh;
    std::vector<int> from_old(no, -1);
    std::set<std::string> taken;
    for (const Joint& j : old.joints) taken.insert(j.name);
    for (int j = 0; j < no; ++j) {
        if (!kept[j]) continue;
        Joint jt = old.joints[j];
        jt.parent = jt.parent >= 0 ? from_old[jt.parent] : -1;
        from_old[j] = static_cast<int>(out.joints.size());
        out.joints.push_back(jt);
        rep.kept_names.push_back(jt.name);
    }
    for (Joint& jt : out.joints) {
        const int s = jt.symmetric;
        jt.symmetric = s >= 0 && kept[s] ? from_old[s] : -1;
    }
    rep.kept = out.joints.size();
    // Kept joints that lost children (their subtree changed): where new parts attach.
    std::vector<int> orphaned;
    for (int j = 1; j < no; ++j) {
        const int p = old.joints[j].parent;
        if (!kept[j] && kept[p] && (orphaned.empty() || orphaned.back() != from_old[p]))
            orphaned.push_back(from_old[p]);
    }
    std::sort(orphaned.begin(), orphaned.end());
    orphaned.erase(std::unique(orphaned.begin(), orphaned.end()), orphaned.end());
    std::vector<std::vector<int>> fkids(nf);
    for (int k = 1; k < nf; ++k) fkids[fresh.joints[k].parent].push_back(k);
    std::vector<int> from_fresh(nf, -1);
    for (int k = 1; k < nf; ++k) {
        const int p = fresh.joints[k].parent;
        if (match[k] >= 0 || match[p] < 0) continue;
        // Skip fresh joints in unchanged surroundings at the start of the branch.
        int f = k;
        while (f >= 0 && unchanged_ball(fresh.joints[f].position, options.region * r1[f]))
            f = fkids[f].size() == 1 && match[fkids[f][0]] < 0 ? fkids[f][0] : -1;
        if (f < 0) continue;
        int target = from_old[match[p]];
        double best = (fresh.joints[f].position - out.joints[target].position).norm();
        for (int o : orphaned) {
            const double d = (fresh.joints[f].position - out.joints[o].position).norm();
            if (d < best) {
                best = d;
                target = o;
            }
        }
        out.joints[target].tip = false;
        std::vector<int> stack{f};
        std::vector<int> sub;
        while (!stack.empty()) {
            const int x = stack.back();
            stack.pop_back();
            sub.push_back(x);
            for (auto it = fkids[x].rbegin(); it != fkids[x].rend(); ++it)
                if (match[*it] < 0) stack.push_back(*it);
        }
        std::sort(sub.begin(), sub.end()); // fresh order is parents first
        for (int x : sub) {
            Joint jt = fresh.joints[x];
            jt.parent = x == f ? target : from_fresh[jt.parent];
            jt.symmetric = -1;
            std::string name = jt.name;
            for (int s = 2; taken.count(name); ++s) name = fresh.joints[x].name + "_" + std::to_string(s);
            jt.name = name;
            taken.insert(name);
            from_fresh[x] = static_cast<int>(out.joints.size());
            out.joints.push_back(jt);
        }
    }
    {
        inherit_old_names(old, kept, out, static_cast<int>(rep.kept));
        for (std::size_t j = rep.kept; j < out.joints.size(); ++j) rep.new_names.push_back(out.joints[j].name);
    }
    rep.recomputed = out.joints.size() - rep.kept;
    // A kept joint left without children ends its chain.
    for (int j = 0; j < static_cast<int>(out.joints.size()); ++j)
        if (out.children(j).empty()) out.joints[j].tip = true;
    validate_skeleton(out, "--reuse");
    if (report) *report = rep;
    return out;
}

} // namespace autorig
