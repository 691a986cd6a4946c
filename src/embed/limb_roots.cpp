#include "autorig/embed/limb_roots.h"

#include "autorig/core/bvh.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace autorig {

namespace {

bool lex_less(const Vec3& p, const Vec3& q) {
    return std::lexicographical_compare(p.data(), p.data() + 3, q.data(), q.data() + 3);
}

// Intervals along axis `a` covered by the parts of triangles `faces` within the slab
// b0 <= coordinate b <= b1: each clipped triangle is convex, so its range along `a` is
// the range of its clipped vertices. Sorted.
std::vector<std::pair<double, double>> slab_intervals(const Points& V, const Triangles& F,
                                                      const std::vector<Eigen::Index>& faces, int a, int b, double b0,
                                                      double b1) {
    std::vector<std::pair<double, double>> out;
    for (Eigen::Index f : faces) {
        const Vec3 p[3] = {V.row(F(f, 0)).transpose(), V.row(F(f, 1)).transpose(), V.row(F(f, 2)).transpose()};
        double lo = std::numeric_limits<double>::infinity(), hi = -lo;
        auto take = [&](const Vec3& q) {
            lo = std::min(lo, q[a]);
            hi = std::max(hi, q[a]);
        };
        for (int e = 0; e < 3; ++e) {
            const Vec3& u = p[e];
            const Vec3& w = p[(e + 1) % 3];
            if (u[b] >= b0 && u[b] <= b1) take(u);
            // Where the edge crosses either slab plane.
            for (double t : {b0, b1})
                if ((u[b] - t) * (w[b] - t) < 0.0) take(u + (w - u) * ((t - u[b]) / (w[b] - u[b])));
        }
        if (lo <= hi) out.emplace_back(lo, hi);
    }
    std::sort(out.begin(), out.end());
    return out;
}

// The covered run through `from` (gaps up to `gap` bridged) as [lo, hi]; false when
// nothing lies within `gap` of `from`.
bool run_through(const std::vector<std::pair<double, double>>& iv, double from, double gap, double* lo, double* hi) {
    double a = from, b = from;
    bool any = false;
    for (bool grew = true; grew;) {
        grew = false;
        for (const auto& [l, h] : iv)
            if (l <= b + gap && h >= a - gap && (!any || l < a || h > b)) {
                a = std::min(a, l);
                b = std::max(b, h);
                any = grew = true;
            }
    }
    *lo = a;
    *hi = b;
    return any;
}

// Triangles by one coordinate: bin k holds those whose range along `axis` meets
// [x0 + k step, x0 + (k+1) step].
struct Bins {
    double x0 = 0, step = 1;
    std::vector<std::vector<Eigen::Index>> bins;
    /// `subset`: only these triangles (all when null).
    Bins(const Points& V, const Triangles& F, int axis, double lo, double hi, double width,
         const std::vector<Eigen::Index>* subset = nullptr)
        : x0(lo), step(width) {
        const auto n = static_cast<std::ptrdiff_t>(std::ceil((hi - lo) / width)) + 1;
        bins.resize(static_cast<std::size_t>(n));
        const Eigen::Index count = subset ? static_cast<Eigen::Index>(subset->size()) : F.rows();
        for (Eigen::Index i = 0; i < count; ++i) {
            const Eigen::Index f = subset ? (*subset)[static_cast<std::size_t>(i)] : i;
            const double a = V(F(f, 0), axis), b = V(F(f, 1), axis), c = V(F(f, 2), axis);
            const double mn = std::min({a, b, c}), mx = std::max({a, b, c});
            if (mx < lo || mn > hi) continue;
            const std::ptrdiff_t k0 = std::max<std::ptrdiff_t>(0, static_cast<std::ptrdiff_t>((mn - lo) / width));
            const std::ptrdiff_t k1 = std::min<std::ptrdiff_t>(n - 1, static_cast<std::ptrdiff_t>((mx - lo) / width));
            for (std::ptrdiff_t k = k0; k <= k1; ++k) bins[static_cast<std::size_t>(k)].push_back(f);
        }
    }
    /// Triangles that may meet [a, b] (a column at most one bin wide; repeats possible).
    std::vector<Eigen::Index> near(double a, double b) const {
        std::vector<Eigen::Index> out;
        const auto n = static_cast<std::ptrdiff_t>(bins.size());
        const std::ptrdiff_t k0 =
            std::clamp<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(std::floor((a - x0) / step)), 0, n - 1);
        const std::ptrdiff_t k1 =
            std::clamp<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(std::floor((b - x0) / step)), 0, n - 1);
        for (std::ptrdiff_t k = k0; k <= k1; ++k) {
            const auto& bin = bins[static_cast<std::size_t>(k)];
            out.insert(out.end(), bin.begin(), bin.end());
        }
        return out;
    }
};

} // namespace

std::vector<LimbRoot> find_limb_roots(const Points& V, const Triangles& F, const Skeleton& templ, const Points& joints,
                                      const LimbRootOptions& options) {
    std::vector<LimbRoot> out;
    const int J = static_cast<int>(templ.joints.size());
    if (joints.rows() != J || F.rows() == 0) return out;
    std::vector<std::vector<int>> children(J);
    for (int j = 0; j < J; ++j)
        if (templ.joints[j].parent >= 0) children[templ.joints[j].parent].push_back(j);
    const double vertical = std::sqrt(0.5); // |cos| of 45 degrees from +Y
    auto bone = [&](int child) -> Vec3 {
        const Vec3 d = templ.joints[child].position - templ.joints[templ.joints[child].parent].position;
        return d.norm() > 0.0 ? Vec3(d.normalized()) : Vec3::Zero();
    };
    for (int j = 0; j < J; ++j) {
        const Joint& jt = templ.joints[j];
        if (jt.parent < 0 || jt.symmetric < 0 || children[j].size() != 1) continue;
        const Joint& pt = templ.joints[jt.parent];
        if (!pt.fat || children[jt.parent].size() < 3) continue;
        const Vec3 dir = bone(children[j][0]);
        if (dir.isZero()) continue;
        // An arm leaves the body sideways; a leg goes down from a body that goes up (a
        // biped's hips, not a quadruped's, whose legs join a horizontal body).
        const bool arm = std::abs(dir.y()) <= vertical;
        if (!arm) {
            // Legs from the root only: a centaur's front legs hang from a chest that has a
            // torso above it, but they join a horse's body, not a crotch.
            if (dir.y() > -vertical || pt.parent >= 0) continue;
            bool upright = false;
            for (int sib : children[jt.parent]) upright = upright || bone(sib).y() > vertical;
            if (!upright) continue;
        }
        // The path from the chain's last skinned joint of the same kind (the hand; the
        // ankle, not the toes) through the chain to the parent.
        std::vector<int> chain{j};
        while (children[chain.back()].size() == 1) {
            const int next = children[chain.back()][0];
            if (templ.joints[next].tip || (std::abs(bone(next).y()) <= vertical) != arm) break;
            chain.push_back(next);
        }
        if (chain.size() < 2) continue;
        std::vector<Vec3> corners;
        for (auto it = chain.rbegin(); it != chain.rend(); ++it) corners.push_back(joints.row(*it).transpose());
        corners.push_back(joints.row(jt.parent).transpose());
        std::vector<Vec3> pts;
        std::vector<double> arc;
        double length = 0.0;
        for (std::size_t e = 0; e + 1 < corners.size(); ++e) {
            const double len = (corners[e + 1] - corners[e]).norm();
            const int n = std::max(1, static_cast<int>(std::ceil(len / options.step)));
            for (int k = 0; k < n; ++k) {
                pts.push_back(corners[e] + (corners[e + 1] - corners[e]) * (double(k) / n));
                arc.push_back(length + len * double(k) / n);
            }
            length += len;
        }
        pts.push_back(corners.back());
        arc.push_back(length);
        if (!(length > 0.0)) continue;
        // Arms: vertical columns (slabs across x), probed downwards. Legs: horizontal slices
        // (slabs across y), probed towards the body's middle.
        const int slab = arm ? 0 : 1, probe = arm ? 1 : 0;
        const double middle = joints(jt.parent, 0);
        const double inwards = arm ? -1.0 : (pts.front().x() >= middle ? -1.0 : 1.0);
        double s0 = std::numeric_limits<double>::infinity(), s1 = -s0;
        for (const Vec3& q : pts) {
            s0 = std::min(s0, q[slab] - options.step);
            s1 = std::max(s1, q[slab] + options.step);
        }
        const Bins bins(V, F, slab, s0, s1, options.step);
        // Per sample: how far the surface covering the axis runs inwards without a gap.
        std::vector<double> depth(pts.size(), 0.0);
        std::vector<bool> covered(pts.size(), false);
        for (std::size_t k = 0; k < pts.size(); ++k) {
            double lo = 0, hi = 0;
            const double c0 = pts[k][slab] - 0.5 * options.step, c1 = pts[k][slab] + 0.5 * options.step;
            const auto iv = slab_intervals(V, F, bins.near(c0, c1), probe, slab, c0, c1);
            if (run_through(iv, pts[k][probe], options.step, &lo, &hi)) {
                covered[k] = true;
                depth[k] = inwards < 0 ? pts[k][probe] - lo : hi - pts[k][probe];
            }
        }
        // The limb's half-thickness: the median depth from 10 to 50 % of the way in.
        std::vector<double> own;
        for (std::size_t k = 0; k < pts.size(); ++k)
            if (covered[k] && arc[k] >= 0.1 * length && arc[k] <= 0.5 * length) own.push_back(depth[k]);
        if (own.size() < 3) continue;
        std::nth_element(own.begin(), own.begin() + own.size() / 2, own.end());
        const double r = std::max(own[own.size() / 2], options.step);
        const double limit = std::max(options.depth_ratio * r, r + options.min_gain);
        // The body: the first three samples in a row that reach deep (one alone may be a
        // strap or a fold).
        std::size_t hit = 0;
        for (std::size_t k = 1; k + 2 < pts.size() && hit == 0; ++k)
            if (covered[k] && covered[k + 1] && covered[k + 2] &&
                std::min({depth[k], depth[k + 1], depth[k + 2]}) > limit)
                hit = k;
        if (hit == 0) continue;
        // An arm's pivot sits over the humerus's head, out from the armpit; a leg's at the
        // crotch, where artists put the upper-leg joint give or take a little either way.
        const double want = arc[hit] - (arm ? options.pivot_offset * r : 0.0);
        std::size_t k = hit;
        while (k > 0 && arc[k] > want) --k;
        // The body reaching the forearm or the knee: not a limb in the air (arms down,
        // thighs together); left to the template.
        if (arc[k] < (arm ? options.min_fraction : options.min_fraction_leg) * length) continue;
        Vec3 at = pts[k];
        if (arm) {
            // An arm hanging more than 45 degrees meets the body at an armpit far below its
            // shoulder, so its pivot also sits one half-thickness under the top of the
            // surface above it. Half-thickness across the arm: the columns are vertical, and a
            // lowered arm's vertical chord is longer by 1 / cos of its angle.
            Vec3 along = Vec3::Zero();
            for (std::size_t q = 1; q < pts.size(); ++q)
                if (arc[q] >= 0.1 * length && arc[q] <= 0.5 * length) along += pts[q] - pts[q - 1];
            const double flat = along.norm() > 0.0 ? std::hypot(along.x(), along.z()) / along.norm() : 1.0;
            const double c0 = at.x() - 0.5 * options.step, c1 = at.x() + 0.5 * options.step;
            double lo = 0, hi = 0;
            if (flat < vertical &&
                run_through(slab_intervals(V, F, bins.near(c0, c1), probe, slab, c0, c1), at.y(), options.step, &lo,
                            &hi) &&
                hi - r * flat > at.y())
                at.y() = hi - r * flat;
        }
        // A leg's root sits between the body's front and back: the path's z is the first
        // pass's, which the large spheres of the belly or buttocks pull either way. The
        // middle of the chord along z through the root, in a thin horizontal slab of the
        // triangles crossing its x.
        if (!arm) {
            // The leg's bins index the triangles by y already: only those near the slab.
            std::vector<Eigen::Index> band;
            for (Eigen::Index f : bins.near(at.y() - 0.5 * options.step, at.y() + 0.5 * options.step)) {
                const double x0 = V(F(f, 0), 0), x1 = V(F(f, 1), 0), x2 = V(F(f, 2), 0);
                if (std::max({x0, x1, x2}) >= at.x() - 0.5 * options.step &&
                    std::min({x0, x1, x2}) <= at.x() + 0.5 * options.step)
                    band.push_back(f);
            }
            double back = -std::numeric_limits<double>::infinity(), front = -back;
            for (const auto& [lo, hi] :
                 slab_intervals(V, F, band, 2, 1, at.y() - 0.5 * options.step, at.y() + 0.5 * options.step)) {
                if (hi <= at.z()) back = std::max(back, hi);
                if (lo >= at.z()) front = std::min(front, lo);
            }
            if (std::isfinite(back) && std::isfinite(front)) at.z() = 0.5 * (back + front);
        }
        out.push_back({j, at, !arm});
    }
    return out;
}

namespace {

// WristOptions and HeadOptions alike (`from`: forearm_from, neck_from).
struct Widening {
    double step, reach, cap, from, min_widening, fraction;
};

// Where a limb widens: along base -> tip (and reach beyond, until the surface ends), the
// size profile falls to its narrowest (sought from `from` of x_ref, the first pass's
// joint along the axis, to half way from it to the tip), then rises to its widest; the
// point is where it has risen `fraction` of the way. False when it does not widen enough.
bool widening_point(const Points& V, const Triangles& F, const Vec3& base, const Vec3& tip, const Vec3& joint,
                    const Widening& options, Vec3* out) {
    // The frame: x from base to tip, y as near +Y as it can be.
    const Vec3 axis = tip - base;
    const double L = axis.norm();
    if (!(L > 4.0 * options.step)) return false;
    const Vec3 d = axis / L;
    Vec3 u = Vec3::UnitY() - d * d.y();
    if (u.norm() < 0.1) u = Vec3::UnitZ() - d * d.z();
    u.normalize();
    const Vec3 w = d.cross(u);
    Points P(V.rows(), 3);
    for (Eigen::Index v = 0; v < V.rows(); ++v) {
        const Vec3 q = V.row(v).transpose() - base;
        P.row(v) << q.dot(d), q.dot(u), q.dot(w);
    }
    const double end = L * (1.0 + options.reach), cap = options.cap * L;
    std::vector<Eigen::Index> near;
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
        Eigen::AlignedBox3d b;
        for (int c = 0; c < 3; ++c) b.extend(Vec3(P.row(F(f, c)).transpose()));
        if (b.max().x() < 0.0 || b.min().x() > end) continue;
        if (b.min().y() > cap || b.max().y() < -cap || b.min().z() > cap || b.max().z() < -cap) continue;
        near.push_back(f);
    }
    const Bins bins(P, F, 0, 0.0, end, options.step, &near);
    const double x_ref = (joint - base).dot(d);
    // Size per sample, -1 where the axis is off the surface; past the first-pass joint the
    // first such sample is the end of the limb.
    const int n = static_cast<int>(std::ceil(end / options.step));
    std::vector<double> size(static_cast<std::size_t>(n), -1.0);
    auto at = [&](int k) { return (k + 0.5) * options.step; };
    for (int k = 0; k < n; ++k) {
        const double c0 = at(k) - 0.5 * options.step, c1 = at(k) + 0.5 * options.step;
        const std::vector<Eigen::Index> faces = bins.near(c0, c1);
        double s = -1.0;
        for (int a : {1, 2}) {
            double lo = 0, hi = 0;
            if (run_through(slab_intervals(P, F, faces, a, 0, c0, c1), 0.0, options.step, &lo, &hi))
                s = std::max(s, std::min(hi - lo, 2.0 * cap));
        }
        if (s < 0.0 && at(k) > x_ref) break;
        size[static_cast<std::size_t>(k)] = s;
    }
    int kmin = -1;
    for (int k = 0; k < n; ++k) {
        if (at(k) > x_ref + 0.5 * (L - x_ref)) break;
        if (at(k) < options.from * x_ref || size[k] < 0.0) continue;
        if (kmin < 0 || size[k] < size[kmin]) kmin = k;
    }
    if (kmin < 0) return false;
    int kmax = kmin;
    for (int k = kmin; k < n && size[k] >= 0.0; ++k)
        if (size[k] > size[kmax]) kmax = k;
    if (kmax == kmin || !(size[kmax] > 0.0) || !(size[kmax] >= options.min_widening * size[kmin])) return false;
    const double want = size[kmin] + options.fraction * (size[kmax] - size[kmin]);
    int kw = kmin;
    while (kw < kmax && size[kw] < want) ++kw;
    *out = base + d * at(kw);
    return true;
}

} // namespace

std::vector<ShapeJoint> find_wrists(const Points& V, const Triangles& F, const Skeleton& templ, const Points& joints,
                                    const std::vector<LimbRoot>& roots, const WristOptions& options) {
    std::vector<ShapeJoint> out;
    const int J = static_cast<int>(templ.joints.size());
    if (joints.rows() != J || F.rows() == 0) return out;
    auto row = [&](int j) -> Vec3 { return joints.row(j).transpose(); };
    for (const LimbRoot& root : roots) {
        if (root.leg || root.joint < 0 || root.joint >= J) continue;
        std::vector<int> chain{root.joint};
        for (std::vector<int> kids = templ.children(chain.back()); kids.size() == 1;
             kids = templ.children(chain.back()))
            chain.push_back(kids[0]);
        if (chain.size() < 4 || !templ.joints[chain.back()].tip) continue;
        const int tip = chain.back(), wrist = chain[chain.size() - 2], elbow = chain[chain.size() - 3];
        Vec3 at;
        const Widening wo{options.step,         options.reach,        options.cap,
                          options.forearm_from, options.min_widening, options.fraction};
        if (widening_point(V, F, row(elbow), row(tip), row(wrist), wo, &at)) out.push_back({wrist, at});
    }
    return out;
}

std::vector<ShapeJoint> find_limb_loops(const Points& V, const Triangles& F, const Skeleton& templ,
                                        const Points& joints, const std::vector<LimbRoot>& roots,
                                        const std::vector<ShapeJoint>& ends, const LoopOptions& options) {
    std::vector<ShapeJoint> out;
    const int J = static_cast<int>(templ.joints.size());
    if (joints.rows() != J || F.rows() == 0) return out;
    std::vector<char> used(static_cast<std::size_t>(V.rows()), 0);
    for (Eigen::Index f = 0; f < F.rows(); ++f)
        for (int c = 0; c < 3; ++c) used[static_cast<std::size_t>(F(f, c))] = 1;
    // Built for the first few-vertex window (low-poly meshes only): the BVH, and each
    // triangle corner's position with its triangle, sorted, to find a vertex's triangles.
    TriangleBVH bvh;
    std::vector<std::pair<Vec3, int>> corner_faces;
    for (const LimbRoot& root : roots) {
        if (root.joint < 0 || root.joint >= J) continue;
        const std::vector<int> below = templ.children(root.joint);
        if (below.size() != 1 || templ.children(below[0]).size() != 1) continue;
        const int middle = below[0], end = templ.children(middle)[0];
        Vec3 end_at = joints.row(end).transpose();
        for (const ShapeJoint& s : ends)
            if (s.joint == end) end_at = s.position;
        const Vec3 a = root.position, axis = end_at - a;
        const double L = axis.norm();
        if (!(L > 0.0)) continue;
        const Vec3 d = axis / L;
        Vec3 u = Vec3::UnitZ() - d * d.z();
        if (u.norm() < 0.1) u = Vec3::UnitY() - d * d.y();
        u.normalize();
        const Vec3 w = d.cross(u);
        // Distinct positions (split vertices count once) in the window, in axis coordinates.
        // Those outside it keep their distance along the axis, to see that the loop stands alone.
        std::vector<std::pair<Vec3, Vec3>> window; // (axis coordinates, position)
        std::vector<double> beside;
        for (Eigen::Index v = 0; v < V.rows(); ++v) {
            if (!used[static_cast<std::size_t>(v)]) continue;
            const Vec3 p = V.row(v).transpose(), r = p - a;
            const Vec3 q(r.dot(d), r.dot(u), r.dot(w));
            if (std::hypot(q.y(), q.z()) > options.cap * L) continue;
            if (q.x() < options.from * L || q.x() > options.to * L)
                beside.push_back(q.x());
            else
                window.emplace_back(q, p);
        }
        std::sort(window.begin(), window.end(),
                  [](const auto& x, const auto& y) { return lex_less(x.first, y.first); });
        window.erase(
            std::unique(window.begin(), window.end(), [](const auto& x, const auto& y) { return x.first == y.first; }),
            window.end());
        if (window.size() > static_cast<std::size_t>(options.max_vertices)) continue; // a dense limb
        // The limb's own vertices: those seen from the first pass's joint (inside the limb)
        // without crossing the surface. The other leg's loop at the knee's height, or a torso
        // loop beside a hanging arm's, is not; with it the two loops' middle is in the air.
        if (bvh.empty()) {
            bvh = TriangleBVH(V, F);
            for (Eigen::Index f = 0; f < F.rows(); ++f)
                for (int c = 0; c < 3; ++c) corner_faces.emplace_back(V.row(F(f, c)).transpose(), static_cast<int>(f));
            std::sort(corner_faces.begin(), corner_faces.end(), [](const auto& x, const auto& y) {
                return lex_less(x.first, y.first) || (x.first == y.first && x.second < y.second);
            });
        }
        const Vec3 from = joints.row(middle).transpose();
        std::vector<Vec3> ring;
        for (const auto& [q, p] : window) {
            std::vector<int> at_p; // the triangles with a corner there (split vertices too)
            const auto first = std::lower_bound(corner_faces.begin(), corner_faces.end(), p,
                                                [](const auto& x, const Vec3& y) { return lex_less(x.first, y); });
            for (auto it = first; it != corner_faces.end() && it->first == p; ++it) at_p.push_back(it->second);
            if (!bvh.segment_hits(from, p, 1e-9, 1.0 - 1e-9, at_p)) ring.push_back(q);
        }
        if (static_cast<int>(ring.size()) < options.min_vertices) continue;
        double t_lo = std::numeric_limits<double>::infinity(), t_hi = -t_lo, t_sum = 0.0;
        Eigen::Vector2d lo(t_lo, t_lo), hi(t_hi, t_hi);
        for (const Vec3& q : ring) {
            t_lo = std::min(t_lo, q.x());
            t_hi = std::max(t_hi, q.x());
            t_sum += q.x();
            lo = lo.cwiseMin(q.tail<2>());
            hi = hi.cwiseMax(q.tail<2>());
        }
        const Eigen::Vector2d mid = 0.5 * (lo + hi);
        // Around the first pass's joint: the axis itself can pass outside a loop (an
        // elbow's, when the root is pinned high at the shoulder).
        const Vec3 e = from - a;
        const Eigen::Vector2d inside(e.dot(u), e.dot(w));
        double radius = 0.0;
        std::vector<double> angle;
        for (const Vec3& q : ring) {
            radius += (q.tail<2>() - mid).norm();
            const Eigen::Vector2d r = q.tail<2>() - inside;
            angle.push_back(std::atan2(r.y(), r.x()));
        }
        radius /= static_cast<double>(ring.size());
        if (!(t_hi - t_lo <= radius)) continue; // vertices along the limb, not one loop
        // Bare limb for at least the loop's radius on either side: on a short axis (a hand
        // bent back to the elbow) the window of a dense arm can hold one slice of it.
        if (std::any_of(beside.begin(), beside.end(), [&](double t) { return t > t_lo - radius && t < t_hi + radius; }))
            continue;
        std::sort(angle.begin(), angle.end());
        double gap = angle.front() + 2.0 * 3.14159265358979323846 - angle.back();
        for (std::size_t k = 1; k < angle.size(); ++k) gap = std::max(gap, angle[k] - angle[k - 1]);
        if (!(gap < 3.14159265358979323846)) continue; // not around the limb
        out.push_back({middle, a + d * (t_sum / static_cast<double>(ring.size())) + u * mid.x() + w * mid.y()});
    }
    return out;
}

std::vector<ShapeJoint> find_heads(const Points& V, const Triangles& F, const Skeleton& templ, const Points& joints,
                                   const HeadOptions& options) {
    std::vector<ShapeJoint> out;
    const int J = static_cast<int>(templ.joints.size());
    if (joints.rows() != J || F.rows() == 0) return out;
    // Limb joints: those with a mirror partner and everything below them (parents come first).
    std::vector<char> limb(templ.joints.size(), 0);
    for (int j = 0; j < J; ++j) {
        const int p = templ.joints[j].parent;
        if ((p >= 0 && limb[p]) || (p >= 0 && templ.joints[j].symmetric >= 0)) limb[j] = 1;
    }
    const Widening wo{options.step,      options.reach,        options.cap,
                      options.neck_from, options.min_widening, options.fraction};
    for (int j = 0; j < J; ++j) {
        const std::vector<int> kids = templ.children(j);
        const int parent = templ.joints[j].parent;
        if (limb[j] || parent < 0 || kids.size() != 1 || !templ.joints[kids[0]].tip) continue;
        const Vec3 bone = templ.joints[kids[0]].position - templ.joints[parent].position;
        if (!(bone.y() > std::cos(25.0 * 3.14159265358979323846 / 180.0) * bone.norm())) continue;
        // Vertical through the joint: a box head's flat underside is then one slab, not
        // a slope that a tilted slab meets early at its far edge.
        const Vec3 at_joint = joints.row(j).transpose();
        Vec3 base = at_joint, tip = at_joint;
        base.y() = joints(parent, 1);
        tip.y() = joints(kids[0], 1);
        Vec3 at;
        if (widening_point(V, F, base, tip, at_joint, wo, &at)) out.push_back({j, at});
    }
    return out;
}

std::vector<ShapeJoint> find_knees(const Points& V, const Triangles& F, const Skeleton& templ, const Points& joints,
                                   const std::vector<LimbRoot>& roots, const KneeOptions& options) {
    std::vector<ShapeJoint> out;
    const int J = static_cast<int>(templ.joints.size());
    if (joints.rows() != J || F.rows() == 0) return out;
    auto row = [&](int j) -> Vec3 { return joints.row(j).transpose(); };
    for (const LimbRoot& root : roots) {
        if (!root.leg || root.joint < 0 || root.joint >= J) continue;
        const std::vector<int> below = templ.children(root.joint);
        if (below.size() != 1 || templ.children(below[0]).size() != 1) continue;
        const int knee = below[0], ankle = templ.children(knee)[0];
        const Vec3 a = row(root.joint), k = row(knee), b = row(ankle);
        const Vec3 axis = b - a;
        const double L = axis.norm();
        if (!(L > 20.0 * options.step)) continue;
        const Vec3 d = axis / L;
        Vec3 u = Vec3::UnitZ() - d * d.z(); // front to back, where a standing leg bends
        if (u.norm() < 0.1) u = Vec3::UnitY() - d * d.y();
        u.normalize();
        const Vec3 w = d.cross(u);
        // The slabs' triangles, by distance along the leg.
        std::vector<double> along(static_cast<std::size_t>(V.rows()));
        for (Eigen::Index v = 0; v < V.rows(); ++v)
            along[static_cast<std::size_t>(v)] = (V.row(v).transpose() - a).dot(d);
        Points P(V.rows(), 3);
        for (Eigen::Index v = 0; v < V.rows(); ++v) P.row(v) << along[static_cast<std::size_t>(v)], 0.0, 0.0;
        const Bins bins(P, F, 0, options.from * L, options.to * L, options.step);
        // The first pass's leg, hip -> knee -> ankle, at a distance along the leg.
        const double tk = std::clamp((k - a).dot(d), 1e-9, L - 1e-9);
        auto first_pass = [&](double t) {
            return t < tk ? a + (k - a) * (t / tk) : k + (b - k) * ((t - tk) / (L - tk));
        };
        std::vector<Vec3> centre;
        bool gap = false;
        for (double t = options.from * L; t <= options.to * L + 1e-12; t += options.step) {
            const Vec3 q = first_pass(t);
            const std::vector<Eigen::Index> faces = bins.near(t - 0.5 * options.step, t + 0.5 * options.step);
            // Slab coordinates relative to q: along the leg, across (u), sideways (w).
            for (Eigen::Index f : faces)
                for (int c = 0; c < 3; ++c) {
                    const Vec3 r = V.row(F(f, c)).transpose() - q;
                    P.row(F(f, c)) << along[static_cast<std::size_t>(F(f, c))], r.dot(u), r.dot(w);
                }
            Vec3 mid = q;
            for (int ax : {1, 2}) {
                double lo = 0, hi = 0;
                if (!run_through(slab_intervals(P, F, faces, ax, 0, t - 0.5 * options.step, t + 0.5 * options.step),
                                 0.0, options.step, &lo, &hi)) {
                    gap = true;
                    break;
                }
                mid += (ax == 1 ? u : w) * (0.5 * (lo + hi));
            }
            if (gap) break;
            centre.push_back(mid);
        }
        const int n = static_cast<int>(centre.size());
        if (gap || n < 10) continue;
        // Mean squared distance of the centre points to the polyline centre[0] -> centre[m] -> centre[n-1].
        auto seg_d2 = [](const Vec3& p, const Vec3& s0, const Vec3& s1) {
            const Vec3 e = s1 - s0;
            const double l2 = e.squaredNorm();
            const double t = l2 > 0.0 ? std::clamp((p - s0).dot(e) / l2, 0.0, 1.0) : 0.0;
            return (p - (s0 + t * e)).squaredNorm();
        };
        auto fit = [&](int m) {
            double sum = 0.0;
            for (int i = 0; i < n; ++i)
                sum += i <= m ? seg_d2(centre[i], centre[0], centre[m]) : seg_d2(centre[i], centre[m], centre[n - 1]);
            return sum / n;
        };
        const double straight = fit(n - 1);
        int best = -1;
        double best_fit = std::numeric_limits<double>::infinity();
        for (int m = n / 5; m < n - n / 5; ++m) {
            const double e = fit(m);
            if (e < best_fit) {
                best_fit = e;
                best = m;
            }
        }
        if (best < 0 || !(straight > 0.0)) continue;
        const Vec3 e0 = (centre[best] - centre[0]).normalized(), e1 = (centre[n - 1] - centre[best]).normalized();
        const double bend = std::acos(std::clamp(e0.dot(e1), -1.0, 1.0)) * 180.0 / 3.14159265358979323846;
        if (bend < options.min_bend || std::sqrt(best_fit / straight) > options.max_residual) continue;
        out.push_back({knee, centre[best]});
    }
    return out;
}

} // namespace autorig
