#include "autorig/embed/refinement.h"

#include "autorig/core/errors.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace autorig {

namespace {

constexpr int kBoneSamples = 10;

double sqr(double x) { return x * x; }
double cube(double x) { return x * x * x; }

// Nearest of a fixed point set, through a uniform grid over the points' box.
class NearestPoint {
public:
    explicit NearestPoint(const Points& P) : P_(P) {
        const int n = static_cast<int>(P.rows());
        if (n == 0) return;
        lo_ = P.colwise().minCoeff().transpose();
        Vec3 hi = P.colwise().maxCoeff().transpose();
        Vec3 size = (hi - lo_).cwiseMax(1e-9);
        // About two points per cell.
        double volume = size.prod();
        h_ = std::max(std::cbrt(volume * 2.0 / n), 1e-3);
        for (int k = 0; k < 3; ++k) dims_[k] = std::max(1, static_cast<int>(std::ceil(size[k] / h_)));
        cells_.assign(static_cast<std::size_t>(dims_[0]) * dims_[1] * dims_[2], {});
        for (int i = 0; i < n; ++i) cells_[index(cell_of(P.row(i).transpose()))].push_back(i);
    }

    /// q minus the nearest point to q; false (and `offset` untouched) when no point is nearer
    /// than sqrt(max_sq): a search capped at the radius that matters reads a few cells.
    /// Precondition: !empty().
    bool offset_to_nearest(const Vec3& q, double max_sq, Vec3& offset) const {
        const Eigen::Vector3i c = cell_of(q);
        double best = max_sq;
        int best_i = -1;
        const int max_ring = std::max({dims_[0], dims_[1], dims_[2]});
        for (int ring = 0; ring <= max_ring; ++ring) {
            // Points in ring k are at least (k - 1) h away (q may lie outside the grid).
            if ((best_i >= 0 || std::isfinite(best)) && (ring - 1) * h_ > std::sqrt(best)) break;
            for (int x = std::max(0, c[0] - ring); x <= std::min(dims_[0] - 1, c[0] + ring); ++x)
                for (int y = std::max(0, c[1] - ring); y <= std::min(dims_[1] - 1, c[1] + ring); ++y) {
                    // Only the ring's shell: inside the x-y shell every z, else its two z caps.
                    const bool shell = std::abs(x - c[0]) == ring || std::abs(y - c[1]) == ring;
                    const int step = shell || ring == 0 ? 1 : 2 * ring;
                    for (int z = c[2] - ring; z <= c[2] + ring; z += step) {
                        if (z < 0 || z >= dims_[2]) continue;
                        // A cell farther than the best so far holds nothing nearer (a small
                        // margin for rounding: pruning must never drop the nearest).
                        if (cell_distance_sq(x, y, z, q) > best * (1.0 + 1e-6) + 1e-20) continue;
                        for (int i : cells_[index({x, y, z})]) {
                            double d = (P_.row(i).transpose() - q).squaredNorm();
                            if (d < best || (d == best && i < best_i)) {
                                best = d;
                                best_i = i;
                            }
                        }
                    }
                }
        }
        if (best_i < 0) return false;
        offset = q - P_.row(best_i).transpose();
        return true;
    }
    bool empty() const { return P_.rows() == 0; }

private:
    double cell_distance_sq(int x, int y, int z, const Vec3& q) const {
        const int cell[3] = {x, y, z};
        double d2 = 0.0;
        for (int k = 0; k < 3; ++k) {
            const double lo = lo_[k] + cell[k] * h_, hi = lo + h_;
            const double g = q[k] < lo ? lo - q[k] : (q[k] > hi ? q[k] - hi : 0.0);
            d2 += g * g;
        }
        return d2;
    }
    Eigen::Vector3i cell_of(const Vec3& p) const {
        Eigen::Vector3i c;
        for (int k = 0; k < 3; ++k)
            c[k] = std::clamp(static_cast<int>(std::floor((p[k] - lo_[k]) / h_)), 0, dims_[k] - 1);
        return c;
    }
    std::size_t index(const Eigen::Vector3i& c) const {
        return (static_cast<std::size_t>(c[2]) * dims_[1] + c[1]) * dims_[0] + c[0];
    }
    const Points& P_;
    Vec3 lo_{0, 0, 0};
    double h_ = 1.0;
    int dims_[3] = {1, 1, 1};
    std::vector<std::vector<int>> cells_;
};

struct Refiner {
    const Discretization& disc;
    const Skeleton& sk;
    const Points& templ;
    const RefinementOptions& opt;
    NearestPoint medial;
    int J;

    Refiner(const Discretization& d, const Skeleton& s, const Points& t, const RefinementOptions& o)
        : disc(d), sk(s), templ(t), opt(o), medial(d.samples.points.rows() > 0 ? d.samples.points : d.graph.centers),
          J(static_cast<int>(s.joints.size())) {}

    Vec3 tvec(int i) const { return (templ.row(i) - templ.row(sk.joints[i].parent)).transpose(); }

    // Bone of joint i (from its parent): surface term.
    double surface(const Points& X, int i) const {
        const int p = sk.joints[i].parent;
        double out = 0;
        for (int k = 0; k < kBoneSamples; ++k) {
            double f = double(k) / kBoneSamples;
            Vec3 c = (X.row(i) * (1 - f) + X.row(p) * f).transpose();
            double depth = -disc.field.distance(c);
            const double a = 0.001 + std::max(0.0, opt.surface_depth - depth);
            if (a <= 0.003) continue; // min(med, a)^2 cannot pass the threshold below
            // Only min(med, a) matters: look for medial points nearer than a.
            Vec3 mv(0, 0, 0);
            const double med = medial.empty() ? 0.0 : medial.offset_to_nearest(c, a * a, mv) ? mv.norm() : a;
            double pen = sqr(std::min(med, a));
            if (pen > sqr(0.003)) out += pen / kBoneSamples;
        }
        return out;
    }

    // Squared length of bone i projected on the template's direction.
    double proj_sq(const Points& X, int i) const {
        Vec3 t = tvec(i);
        double tl = t.squaredNorm();
        Vec3 b = (X.row(i) - X.row(sk.joints[i].parent)).transpose();
        return sqr(std::max(-10.0, b.dot(t))) / std::max(tl, 1e-300);
    }

    double length(const Points& X, int i) const {
        double opt_sq = tvec(i).squaredNorm();
        return std::max(0.5, (1e-4 + opt_sq) / (1e-4 + proj_sq(X, i)));
    }

    double symmetry(const Points& X, int i) const {
        const int s = sk.joints[i].symmetric;
        if (s < 0 || sk.joints[s].parent < 0) return 0.0;
        double d = proj_sq(X, i);
        double sd = (X.row(s) - X.row(sk.joints[s].parent)).squaredNorm();
        return std::max(1.05, std::max(d / (0.001 + sd), sd / (0.001 + d)));
    }

    double angle(const Points& X, int i) const {
        Vec3 b = (X.row(i) - X.row(sk.joints[i].parent)).transpose();
        if (proj_sq(X, i) <= 1e-16 || b.squaredNorm() <= 1e-24) return 0.0;
        Vec3 t = tvec(i);
        if (t.squaredNorm() <= 1e-24) return 0.0;
        double dot = std::clamp(b.normalized().dot(t.normalized()), -1.0, 1.0);
        double a = dot < 1.0 - 1e-8 ? 0.5 * std::acos(dot) : 0.0;
        double pen = cube(0.3 + a);
        return dot < 0 ? pen * 10.0 : pen;
    }

    double mirror(const Points& X, int i) const {
        const int s = sk.joints[i].symmetric;
        if (s < 0 || s < i) return 0.0; // each pair once
        Vec3 m = X.row(s).transpose();
        m.x() = 2.0 * X(0, 0) - m.x();
        return (X.row(i).transpose() - m).squaredNorm();
    }

    double bone_cheap(const Points& X, int i) const {
        return opt.length_weight * length(X, i) + opt.angle_weight * angle(X, i) + opt.symmetry_weight * symmetry(X, i);
    }

    double total(const Points& X) const {
        double e = 0;
        for (int i = 1; i < J; ++i) e += opt.surface_weight * surface(X, i) + bone_cheap(X, i);
        for (int i = 0; i < J; ++i) e += opt.mirror_weight * mirror(X, i);
        return e;
    }

    // What moving joint j changes: surface of its bones, the cheap terms of those and
    // of their mirrors, mirror terms of its pair (all pairs for the root).
    struct Local {
        std::vector<int> surf, cheap, mirror;
    };
    Local local_of(const std::vector<int>& moved) const {
        std::vector<char> s(J, 0), c(J, 0), m(J, 0);
        for (int j : moved) {
            for (int i = 1; i < J; ++i) {
                const int p = sk.joints[i].parent;
                if (i == j || p == j) s[i] = c[i] = 1;
                const int q = sk.joints[i].symmetric;
                if (q >= 0 && (q == j || sk.joints[q].parent == j)) c[i] = 1;
            }
            for (int i = 0; i < J; ++i) {
                const int q = sk.joints[i].symmetric;
                if (q >= 0 && (i == j || q == j || j == 0)) m[std::min(i, q)] = 1;
            }
        }
        Local l;
        for (int i = 0; i < J; ++i) {
            if (s[i]) l.surf.push_back(i);
            if (c[i]) l.cheap.push_back(i);
            if (m[i]) l.mirror.push_back(i);
        }
        return l;
    }
    double cheap_energy(const Points& X, const Local& l) const {
        double e = 0;
        for (int i : l.cheap) e += bone_cheap(X, i);
        for (int i : l.mirror) e += opt.mirror_weight * mirror(X, i);
        return e;
    }
    double local_energy(const Points& X, const Local& l) const {
        double e = 0;
        for (int i : l.surf) e += opt.surface_weight * surface(X, i);
        for (int i : l.cheap) e += bone_cheap(X, i);
        for (int i : l.mirror) e += opt.mirror_weight * mirror(X, i);
        return e;
    }

    // Surface term of bone i and its gradient, added to G rows i and parent(i).
    double surface_grad(const Points& X, int i, Points& G, double w) const {
        const int p = sk.joints[i].parent;
        double out = 0;
        for (int k = 0; k < kBoneSamples; ++k) {
            double f = double(k) / kBoneSamples;
            Vec3 c = (X.row(i) * (1 - f) + X.row(p) * f).transpose();
            double depth = -disc.field.distance(c);
            double a = 0.001 + std::max(0.0, opt.surface_depth - depth);
            if (a <= 0.003) continue; // the penalty, at most a^2, is under the threshold below
            Vec3 mv = Vec3::Zero();
            const double med = medial.empty() ? 0.0 : medial.offset_to_nearest(c, a * a, mv) ? mv.norm() : a;
            Vec3 g = Vec3::Zero();
            double pen;
            if (med < a) {
                pen = med * med;
                g = 2.0 * mv;
            } else {
                pen = a * a;
                if (opt.surface_depth - depth > 0) g = 2.0 * a * disc.field.gradient(c);
            }
            if (pen <= sqr(0.003)) continue;
            out += pen / kBoneSamples;
            g *= w / kBoneSamples;
            G.row(i) += ((1 - f) * g).transpose();
            G.row(p) += (f * g).transpose();
        }
        return out;
    }

    // Gradient with respect to the joints in `moved`: the surface term analytically,
    // the cheap terms by central differences.
    Points gradient(const Points& X, const std::vector<int>& moved, const std::vector<Local>& locals,
                    const std::vector<bool>& fixed) const {
        Points G = Points::Zero(J, 3);
        std::vector<char> is_moved(J, 0), done(J, 0);
        for (int j : moved) is_moved[j] = 1;
        Points Gs = Points::Zero(J, 3);
        for (std::size_t k = 0; k < moved.size(); ++k)
            for (int i : locals[k].surf)
                if (!done[i]) {
                    done[i] = 1;
                    surface_grad(X, i, Gs, opt.surface_weight);
                }
        const double h = 1e-6;
        Points Y = X;
        for (std::size_t k = 0; k < moved.size(); ++k) {
            const int j = moved[k];
            if (!fixed.empty() && fixed[j]) continue;
            G.row(j) = Gs.row(j);
            for (int a = 0; a < 3; ++a) {
                const double x0 = Y(j, a);
                Y(j, a) = x0 + h;
                double ep = cheap_energy(Y, locals[k]);
                Y(j, a) = x0 - h;
                double em = cheap_energy(Y, locals[k]);
                Y(j, a) = x0;
                G(j, a) += (ep - em) / (2 * h);
            }
        }
        return G;
    }

    // Step along -G with step doubling; keeps the best point found.
    void line_search(Points& X, const Points& G, const Local& l) const {
        double gmax = 0;
        for (int j = 0; j < J; ++j) gmax = std::max(gmax, G.row(j).norm());
        if (gmax <= 1e-12) return;
        double step = 0.0005 / gmax; // first move of at most 0.0005 (unit box)
        const double e0 = local_energy(X, l);
        double best_e = e0, best_t = 0;
        for (int k = 0; k < 12; ++k, step *= 2.0) {
            Points Y = X - step * G;
            double e = local_energy(Y, l);
            if (e < best_e) {
                best_e = e;
                best_t = step;
            } else {
                break;
            }
        }
        if (best_t > 0) X -= best_t * G;
    }

    void push_inside(Points& X, const std::vector<bool>& fixed) const {
        for (int j = 0; j < J; ++j) {
            if (!fixed.empty() && fixed[j]) continue;
            X.row(j) = step_inside(disc.field, X.row(j).transpose(), -1e-4, 0.002, 20).transpose();
            // On thin or hollow shells the gradient can circle without getting in: fall
            // back to the farthest inside point towards the parent (parents come first, so
            // it was handled), or the nearest sphere centre for the root.
            const Vec3 p = X.row(j).transpose();
            if (disc.field.distance(p) < 0.0) continue;
            const int parent = sk.joints[static_cast<std::size_t>(j)].parent;
            const Vec3 q = parent >= 0 ? Vec3(X.row(parent).transpose()) : p;
            if (parent >= 0 && disc.field.distance(q) < 0.0) {
                double in = 0.0, out = 1.0; // fractions from q towards p
                for (int it = 0; it < 30; ++it) {
                    const double mid = 0.5 * (in + out);
                    (disc.field.distance(q + (p - q) * mid) < 0.0 ? in : out) = mid;
                }
                X.row(j) = (q + (p - q) * in).transpose();
            } else if (disc.graph.centers.rows() > 0) {
                Eigen::Index best = 0;
                (disc.graph.centers.rowwise() - p.transpose()).rowwise().squaredNorm().minCoeff(&best);
                X.row(j) = disc.graph.centers.row(best);
            }
        }
    }
};

} // namespace

Points refine_joints(const Discretization& disc, const Skeleton& sk, const Points& joints, const Points& templ,
                     const std::vector<bool>& fixed, const RefinementOptions& options, const Progress* progress) {
    const int J = static_cast<int>(sk.joints.size());
    if (joints.rows() != J || templ.rows() != J)
        throw InputError("refine_joints: joints and template must have one row per skeleton joint");
    Refiner rf(disc, sk, templ, options);
    Points X = joints;
    std::vector<int> all(J);
    for (int j = 0; j < J; ++j) all[j] = j;
    std::vector<Refiner::Local> single(J);
    for (int j = 0; j < J; ++j) single[j] = rf.local_of({j});
    Refiner::Local everything = rf.local_of(all);
    std::vector<Refiner::Local> bone_locals(J);
    for (int i = 1; i < J; ++i) bone_locals[i] = rf.local_of({i, sk.joints[i].parent});

    for (int iter = 0; iter < options.iterations; ++iter) {
        const Points before = X;
        check_cancel(progress);
        report_progress(progress, "refinement", double(iter) / options.iterations);
        Points G = rf.gradient(X, all, single, fixed);
        rf.line_search(X, G, everything);
        for (int i = 1; i < J; ++i) {
            const int p = sk.joints[i].parent;
            std::vector<int> moved{i, p};
            std::vector<Refiner::Local> locs{single[i], single[p]};
            Points Gb = rf.gradient(X, moved, locs, fixed);
            rf.line_search(X, Gb, bone_locals[i]);
        }
        // A round that moved nothing leaves every later round the same inputs, so it would
        // move nothing again: stop (the result is the same as running all rounds).
        if (X == before) break;
    }
    rf.push_inside(X, fixed);
    report_progress(progress, "refinement", 1.0);
    return X;
}

Points refine_embedding(const Discretization& disc, const Skeleton& sk, const Embedding& e,
                        const RefinementOptions& options, const Progress* progress) {
    return refine_joints(disc, sk, e.joints, e.template_positions, e.pinned, options, progress);
}

RefinementTerms refinement_terms(const Discretization& disc, const Skeleton& sk, const Points& X, const Points& templ,
                                 const RefinementOptions& options) {
    Refiner rf(disc, sk, templ, options);
    RefinementTerms t;
    for (int i = 1; i < static_cast<int>(sk.joints.size()); ++i) {
        t.surface += rf.surface(X, i);
        t.length += rf.length(X, i);
        t.angle += rf.angle(X, i);
        t.symmetry += rf.symmetry(X, i);
    }
    return t;
}

} // namespace autorig
