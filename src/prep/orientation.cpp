#include "autorig/prep/orientation.h"

#include "autorig/core/parallel.h"

#include "autorig/core/bvh.h"
#include "autorig/core/errors.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <sstream>

namespace autorig {

namespace {

Axis make_axis(int k, bool positive) {
    static const Axis pos[3] = {Axis::PosX, Axis::PosY, Axis::PosZ};
    static const Axis neg[3] = {Axis::NegX, Axis::NegY, Axis::NegZ};
    return positive ? pos[k] : neg[k];
}

int axis_index(Axis a) {
    switch (a) {
    case Axis::PosX:
    case Axis::NegX:
        return 0;
    case Axis::PosY:
    case Axis::NegY:
        return 1;
    default:
        return 2;
    }
}
bool axis_positive(Axis a) { return a == Axis::PosX || a == Axis::PosY || a == Axis::PosZ; }

// Area-weighted surface samples with a fixed seed (portable: no std distributions).
std::vector<Vec3> sample_surface(const Points& V, const Triangles& F, int n, std::vector<Vec3>* normals) {
    std::vector<double> cdf(static_cast<std::size_t>(F.rows()));
    double total = 0;
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
        const Vec3 a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
        total += 0.5 * (b - a).cross(c - a).norm();
        cdf[static_cast<std::size_t>(f)] = total;
    }
    std::vector<Vec3> out;
    if (!(total > 0)) return out;
    std::mt19937_64 rng(0x5eed);
    auto uniform = [&] { return static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0); };
    out.reserve(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
        const double r = uniform() * total;
        const auto f = static_cast<Eigen::Index>(std::lower_bound(cdf.begin(), cdf.end(), r) - cdf.begin());
        const Eigen::Index ff = std::min<Eigen::Index>(f, F.rows() - 1);
        double u = uniform(), v = uniform();
        if (u + v > 1) {
            u = 1 - u;
            v = 1 - v;
        }
        const Vec3 a = V.row(F(ff, 0)), b = V.row(F(ff, 1)), c = V.row(F(ff, 2));
        out.push_back(a + u * (b - a) + v * (c - a));
        const Vec3 nrm = (b - a).cross(c - a);
        normals->push_back(nrm.norm() > 0 ? Vec3(nrm.normalized()) : Vec3::Zero());
    }
    return out;
}

double trimmed_mean(std::vector<double> v, double keep) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    const std::size_t n = std::max<std::size_t>(1, static_cast<std::size_t>(static_cast<double>(v.size()) * keep));
    double s = 0;
    for (std::size_t i = 0; i < n; ++i) s += v[i];
    return s / static_cast<double>(n);
}

double clamp01(double x) { return std::max(0.0, std::min(1.0, x)); }

struct UnionFind {
    std::vector<int> parent;
    explicit UnionFind(std::size_t n) : parent(n) {
        for (std::size_t i = 0; i < n; ++i) parent[i] = static_cast<int>(i);
    }
    int find(int a) {
        while (parent[static_cast<std::size_t>(a)] != a)
            a = parent[static_cast<std::size_t>(a)] =
                parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(a)])];
        return a;
    }
    void join(int a, int b) {
        a = find(a), b = find(b);
        if (a != b) parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
    }
};

// The faces of the largest cluster (by area) of pieces whose bounding boxes come within
// `gap` of each other, when it holds at least half the area and not all of it; else all
// of F. *left_out and *share report the pieces left out and their share of the area.
Triangles standing_together(const Points& V, const Triangles& F, double gap, std::size_t* left_out, double* share) {
    *left_out = 0;
    *share = 0;
    if (!(gap > 0.0)) return F;
    UnionFind verts(static_cast<std::size_t>(V.rows()));
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
        verts.join(F(f, 0), F(f, 1));
        verts.join(F(f, 0), F(f, 2));
    }
    std::vector<int> piece_of_root(static_cast<std::size_t>(V.rows()), -1), piece(static_cast<std::size_t>(F.rows()));
    std::vector<Eigen::AlignedBox3d> box;
    std::vector<double> area;
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
        int& p = piece_of_root[static_cast<std::size_t>(verts.find(F(f, 0)))];
        if (p < 0) {
            p = static_cast<int>(box.size());
            box.emplace_back();
            area.push_back(0.0);
        }
        piece[static_cast<std::size_t>(f)] = p;
        const Vec3 a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
        box[static_cast<std::size_t>(p)].extend(a).extend(b).extend(c);
        area[static_cast<std::size_t>(p)] += 0.5 * (b - a).cross(c - a).norm();
    }
    const std::size_t n = box.size();
    if (n < 2) return F;
    // Sweep along x: only pieces whose x ranges (grown by the gap) overlap are compared.
    std::vector<int> order(n);
    for (std::size_t i = 0; i < n; ++i) order[i] = static_cast<int>(i);
    std::sort(order.begin(), order.end(), [&](int a, int b) {
        const double xa = box[static_cast<std::size_t>(a)].min().x(), xb = box[static_cast<std::size_t>(b)].min().x();
        return xa != xb ? xa < xb : a < b;
    });
    UnionFind pieces(n);
    for (std::size_t i = 0; i < n; ++i) {
        const auto& bi = box[static_cast<std::size_t>(order[i])];
        for (std::size_t k = i + 1; k < n; ++k) {
            const auto& bk = box[static_cast<std::size_t>(order[k])];
            if (bk.min().x() > bi.max().x() + gap) break;
            if (bk.min().y() <= bi.max().y() + gap && bi.min().y() <= bk.max().y() + gap &&
                bk.min().z() <= bi.max().z() + gap && bi.min().z() <= bk.max().z() + gap)
                pieces.join(order[i], order[k]);
        }
    }
    std::vector<double> cluster_area(n, 0.0);
    double total = 0;
    for (std::size_t p = 0; p < n; ++p)
        cluster_area[static_cast<std::size_t>(pieces.find(static_cast<int>(p)))] += area[p], total += area[p];
    const auto best =
        static_cast<int>(std::max_element(cluster_area.begin(), cluster_area.end()) - cluster_area.begin());
    if (!(total > 0.0) || cluster_area[static_cast<std::size_t>(best)] < 0.5 * total ||
        cluster_area[static_cast<std::size_t>(best)] >= total)
        return F;
    for (std::size_t p = 0; p < n; ++p)
        if (pieces.find(static_cast<int>(p)) != best) ++*left_out;
    *share = 1.0 - cluster_area[static_cast<std::size_t>(best)] / total;
    Triangles out(F.rows(), 3);
    Eigen::Index m = 0;
    for (Eigen::Index f = 0; f < F.rows(); ++f)
        if (pieces.find(piece[static_cast<std::size_t>(f)]) == best) out.row(m++) = F.row(f);
    out.conservativeResize(m, 3);
    return out;
}

} // namespace

OrientationResult detect_orientation(const Points& V, const Triangles& F, const OrientationOptions& options) {
    if (F.rows() == 0) throw InputError("orientation: mesh has no faces");
    OrientationResult res;
    std::size_t left_out = 0;
    double apart_share = 0;
    {
        Eigen::AlignedBox3d all;
        for (Eigen::Index v = 0; v < V.rows(); ++v) all.extend(Vec3(V.row(v).transpose()));
        const Triangles T = standing_together(V, F, options.apart * all.diagonal().norm(), &left_out, &apart_share);
        if (left_out > 0) {
            std::ostringstream n;
            n << left_out << " piece(s) standing apart (" << static_cast<int>(100 * apart_share + 0.5)
              << "% of the area) left out";
            res.notes.push_back(n.str());
            OrientationOptions o = options;
            o.apart = 0.0;
            OrientationResult r = detect_orientation(V, T, o);
            r.notes.insert(r.notes.begin(), res.notes.begin(), res.notes.end());
            return r;
        }
    }
    std::vector<Vec3> SN;
    const std::vector<Vec3> S = sample_surface(V, F, options.samples, &SN);
    if (S.empty()) throw InputError("orientation: mesh has no area");
    Vec3 lo = S[0], hi = S[0], centroid = Vec3::Zero();
    for (const auto& p : S) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
        centroid += p;
    }
    centroid /= static_cast<double>(S.size());
    const Vec3 ext = (hi - lo).cwiseMax(1e-12);
    const double diag = ext.norm();
    const TriangleBVH bvh(V, F);

    // 1. Symmetry: left-right axis. Each sample's mirror distance counts up to `cap` and
    //    the worst tenth not at all, so a prop held on one side (a sword, a shield) weighs
    //    little; and the plane is sought near the centroid, which such a prop pulls aside,
    //    by the least error.
    const double cap = 0.03;
    // `raw`, when given, keeps each sample's uncapped distance.
    auto mirror_error = [&](int a, double plane, std::size_t stride, std::vector<double>* raw = nullptr) {
        std::vector<double> d((S.size() + stride - 1) / stride);
        parallel_for(d.size(), options.threads, [&](std::size_t i) {
            Vec3 m = S[stride * i];
            m[a] = 2 * plane - m[a];
            d[i] = std::sqrt(bvh.closest_point(m).distance_sq) / diag;
        });
        if (raw) *raw = d;
        for (double& x : d) x = std::min(cap, x);
        return trimmed_mean(d, 0.9);
    };
    std::array<double, 3> err{};
    std::array<std::vector<double>, 3> mirrored; // every other sample's distance at the chosen plane
    Vec3 plane = centroid;
    for (int a = 0; a < 3; ++a) {
        // Coarse then fine, on every 16th sample, unless the centroid's plane mirrors well
        // already; ties keep the offset nearer the centroid.
        double best_t = 0.0, best = mirror_error(a, centroid[a], 16);
        for (const double step : {0.04, 0.005}) {
            if (best <= 0.1 * cap) break;
            const double around = best_t;
            for (int k = -4; k <= 4; ++k) {
                const double t = around + k * step;
                if (k == 0 || std::abs(t) > 0.16 + 1e-12) continue;
                const double e = mirror_error(a, centroid[a] + t * ext[a], 16);
                if (e < best || (e == best && std::abs(t) < std::abs(best_t))) best = e, best_t = t;
            }
        }
        plane[a] = centroid[a] + best_t * ext[a];
        err[static_cast<std::size_t>(a)] = mirror_error(a, plane[a], 2, &mirrored[static_cast<std::size_t>(a)]);
    }
    int fixed_axes[2] = {-1, -1};
    if (options.fixed_up) fixed_axes[0] = axis_index(options.up);
    if (options.fixed_forward) fixed_axes[1] = axis_index(options.forward);
    int left = -1;
    bool tie_broken = false;
    if (fixed_axes[0] >= 0 && fixed_axes[1] >= 0) {
        left = 3 - fixed_axes[0] - fixed_axes[1];
    } else {
        for (int a = 0; a < 3; ++a) {
            if (a == fixed_axes[0] || a == fixed_axes[1]) continue;
            if (left < 0 || err[static_cast<std::size_t>(a)] < err[static_cast<std::size_t>(left)]) left = a;
        }
        // A robot or a figure can be almost as symmetric front to back as left to right;
        // then the wider axis (arms) is the left-right one.
        for (int a = 0; a < 3; ++a) {
            if (a == left || a == fixed_axes[0] || a == fixed_axes[1]) continue;
            if (err[static_cast<std::size_t>(a)] < 1.5 * err[static_cast<std::size_t>(left)] &&
                ext[a] > 1.5 * ext[left]) {
                res.notes.push_back(std::string("symmetric across ") + "xyz"[left] + " and " + "xyz"[a] +
                                    " alike; the wider one is left-right");
                tie_broken = true;
                left = a;
                break;
            }
        }
    }
    res.symmetry_error = err[static_cast<std::size_t>(left)];
    double second = 1e9;
    for (int a = 0; a < 3; ++a)
        if (a != left && a != fixed_axes[0] && a != fixed_axes[1])
            second = std::min(second, err[static_cast<std::size_t>(a)]);
    double sym_conf = second < 1e8 ? clamp01(1.0 - err[static_cast<std::size_t>(left)] / std::max(second, 1e-12)) : 1.0;
    if (tie_broken) sym_conf = 0.5; // decided by the width, not by the mirror error
    {
        std::ostringstream n;
        n << "symmetry plane across "
          << "xyz"[left] << " (mirror error " << err[0] << ", " << err[1] << ", " << err[2]
          << " of the diagonal for x, y, z)";
        res.notes.push_back(n.str());
    }

    // The body's proportions for the prior below come from the samples that mirror (a
    // one-sided prop does not): a long prop held forward would make a biped look long.
    Vec3 body_ext = ext;
    {
        const std::vector<double>& d = mirrored[static_cast<std::size_t>(left)]; // samples 0, 2, 4, ...
        Vec3 blo = Vec3::Constant(1e300), bhi = Vec3::Constant(-1e300);
        std::size_t count = 0;
        for (std::size_t i = 0; i < d.size(); ++i)
            if (d[i] <= 0.5 * cap) blo = blo.cwiseMin(S[2 * i]), bhi = bhi.cwiseMax(S[2 * i]), ++count;
        if (2 * count >= d.size()) body_ext = (bhi - blo).cwiseMax(1e-12);
    }

    // 2. Up: the lowest slab should stand on feet, away from the symmetry plane.
    const double mid_band = 0.06 * ext[left];
    struct Cand {
        int axis;
        bool positive;
        double midline; // fraction of bottom-slab samples near the symmetry plane
        double score;
    };
    std::vector<Cand> cands;
    for (int b = 0; b < 3; ++b) {
        if (b == left) continue;
        for (int sgn = 0; sgn < 2; ++sgn) {
            const bool positive = sgn == 0;
            if (options.fixed_up && (b != axis_index(options.up) || positive != axis_positive(options.up))) continue;
            const double h = ext[b];
            const int w = 3 - left - b; // the other horizontal axis
            std::size_t n = 0, mid = 0, flat = 0;
            double gap = 1e300; // distance of the slab's nearest sample to the symmetry plane
            double lmin = 1e300, lmax = -1e300;
            std::size_t n_left_side = 0;
            double wmin = 1e300, wmax = -1e300;
            for (std::size_t i = 0; i < S.size(); ++i) {
                const Vec3& p = S[i];
                const double height = positive ? p[b] - lo[b] : hi[b] - p[b];
                if (height > options.slab * h) continue;
                ++n;
                // soles are flat and face the ground; heads, hands, noses and toes are round
                if ((positive ? -SN[i][b] : SN[i][b]) > 0.9) ++flat;
                if (std::abs(p[left] - plane[left]) < mid_band) ++mid;
                gap = std::min(gap, std::abs(p[left] - plane[left]));
                lmin = std::min(lmin, p[left]);
                if (p[left] < plane[left]) ++n_left_side;
                lmax = std::max(lmax, p[left]);
                wmin = std::min(wmin, p[w]);
                wmax = std::max(wmax, p[w]);
            }
            const double m = n ? static_cast<double>(mid) / static_cast<double>(n) : 1.0;
            // A character stands: its centroid is above what it stands on. Standing on the
            // toes of a lying figure puts the centroid far outside the contact.
            const double outside = n ? std::max({0.0, wmin - centroid[w], centroid[w] - wmax}) / ext[w] : 1.0;
            const double stable = clamp01(1.0 - outside / 0.1);
            const double f = n ? static_cast<double>(flat) / static_cast<double>(n) : 0.0;
            // Bodies are thin front to back (bipeds: up is the longer of the two axes) or long
            // and low (quadrupeds: up is the shorter); the ratio tells which kind this is.
            const double ext_b = body_ext[b], ext_w = body_ext[w];
            const double ratio = std::min(ext_b, ext_w) / std::max(ext_b, ext_w);
            const bool b_longer = ext_b >= ext_w;
            const bool prefer_b = ratio < 0.45 ? b_longer : !b_longer;
            const double strength = clamp01(std::abs(ratio - 0.45) / 0.15);
            const double prior = prefer_b ? strength : -strength;
            // Two feet (or four paws) leave a gap at the symmetry plane; a head, a back or a nose does not.
            // (relative to the slab's own spread: arms make the whole width a poor scale)
            const double spread = std::max(lmax - lmin, 1e-12);
            // Feet come in pairs: both sides of the plane hold contact (an antenna does not).
            const double balance =
                n ? 2.0 * static_cast<double>(std::min(n_left_side, n - n_left_side)) / static_cast<double>(n) : 0.0;
            const double gap_score = n ? clamp01(gap / (0.1 * spread)) * balance : 0.0;
            cands.push_back({b, positive, m, 1.5 * prior + (stable + gap_score + f) / 3.0});
        }
    }
    std::sort(cands.begin(), cands.end(), [](const Cand& x, const Cand& y) {
        return x.score > y.score ||
               (x.score == y.score && (x.axis < y.axis || (x.axis == y.axis && x.positive > y.positive)));
    });
    const Cand up = cands.front();
    res.up = make_axis(up.axis, up.positive);
    res.up_confidence = cands.size() > 1 ? clamp01((up.score - cands[1].score) / 0.5) : 1.0;
    {
        std::ostringstream n;
        n << "up " << to_string(res.up) << ": " << static_cast<int>(100 * up.midline + 0.5)
          << "% of the lowest slab on the symmetry plane";
        if (cands.size() > 1)
            n << " (next best " << to_string(make_axis(cands[1].axis, cands[1].positive)) << ": "
              << static_cast<int>(100 * cands[1].midline + 0.5) << "%)";
        res.notes.push_back(n.str());
    }

    // 3. Forward along the remaining axis.
    const int fwd = 3 - left - up.axis;
    auto height_of = [&](const Vec3& p) { return up.positive ? p[up.axis] - lo[up.axis] : hi[up.axis] - p[up.axis]; };
    const double H = ext[up.axis];
    const double L = ext[fwd];
    // (a) toes ahead of the legs above them
    double foot = 0, shin = 0;
    std::size_t nf = 0, ns = 0;
    for (const auto& p : S) {
        const double h = height_of(p);
        if (h < options.slab * H) {
            foot += p[fwd];
            ++nf;
        } else if (h > 0.06 * H && h < 0.14 * H) {
            shin += p[fwd];
            ++ns;
        }
    }
    double toe_signal = 0;
    if (nf && ns) toe_signal = (foot / static_cast<double>(nf) - shin / static_cast<double>(ns)) / L;
    // (b) a long body's head end is higher than its tail end
    const bool long_body = body_ext[fwd] > 0.9 * body_ext[up.axis]; // proportions as in step 2
    double head_signal = 0;
    if (long_body) {
        double top_pos = 0, top_neg = 0;
        for (const auto& p : S) {
            const double t = (p[fwd] - lo[fwd]) / L;
            if (t > 0.8) top_pos = std::max(top_pos, height_of(p));
            if (t < 0.2) top_neg = std::max(top_neg, height_of(p));
        }
        head_signal = (top_pos - top_neg) / H;
    }
    // Toes are decisive for upright characters; the head for long ones. A four-legged
    // body's paws sit nearly under its shins, and a front leg swung forward in a stride
    // puts its paw among the shins and turns the toe cue round: at the upright weight it
    // would outvote a head end well above the tail.
    const double w_head = long_body ? 1.0 : 0.0;
    const double s = toe_signal * (long_body ? 1.0 : 4.0) + w_head * head_signal;
    bool forward_positive = s >= 0;
    if (options.fixed_forward && axis_index(options.forward) == fwd) forward_positive = axis_positive(options.forward);
    res.forward = make_axis(fwd, forward_positive);
    res.forward_confidence = options.fixed_forward ? 1.0 : clamp01(std::abs(s) / 0.15);
    {
        std::ostringstream n;
        n << "forward " << to_string(res.forward) << ": toes " << toe_signal << " of the length ahead of the shins";
        if (w_head > 0) n << ", head end higher by " << head_signal << " of the height";
        res.notes.push_back(n.str());
    }
    if (options.fixed_up) res.up_confidence = 1.0;
    res.confidence = std::min({sym_conf, res.up_confidence, res.forward_confidence});
    return res;
}

} // namespace autorig
