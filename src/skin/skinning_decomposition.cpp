#include "autorig/skin/skinning_decomposition.h"

#include "autorig/core/errors.h"
#include "autorig/core/parallel.h"

#include <Eigen/Dense>
#include <Eigen/SVD>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <queue>
#include <string>

namespace autorig {
namespace {

using Mat3 = Eigen::Matrix3d;
// Small dense systems of the per-vertex weight solve live on the stack.
constexpr int kMaxCandidates = 16;
using SmallMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxCandidates + 1, kMaxCandidates + 1>;
using SmallVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxCandidates + 1, 1>;

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// Rigid (R, T) minimizing sum_i |q_i - w_i (R p_i + T)|^2 from the sums
/// sww = sum w^2, swwp = sum w^2 p, swq = sum w q, swpq = sum w p q^T (Le & Deng 2012).
bool rigid_from_sums(double sww, const Vec3& swwp, const Vec3& swq, const Mat3& swpq, Mat3& R, Vec3& T) {
    if (!(sww > 1e-300)) return false;
    const Vec3 ps = swwp / sww;
    const Vec3 qs = swq / sww;
    const Mat3 H = swpq - ps * swq.transpose();
    Eigen::JacobiSVD<Mat3> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Mat3 U = svd.matrixU();
    const Mat3 Vm = svd.matrixV();
    Mat3 D = Mat3::Identity();
    if ((Vm * U.transpose()).determinant() < 0) D(2, 2) = -1;
    R = Vm * D * U.transpose();
    T = qs - R * ps;
    return true;
}

/// min 1/2 w^T G w - h^T w  subject to w >= 0, sum w = 1 (primal active set).
/// G is n by n symmetric positive semi-definite (a tiny ridge is added), n <= kMaxCandidates.
SmallVec simplex_qp(const SmallMat& Gin, const SmallVec& h) {
    const int n = static_cast<int>(h.size());
    SmallMat G = Gin;
    const double ridge = 1e-12 * std::max(G.diagonal().maxCoeff(), 1e-300);
    for (int k = 0; k < n; ++k) G(k, k) += ridge;
    // Start at the best single vertex of the simplex.
    int best = 0;
    for (int k = 1; k < n; ++k)
        if (0.5 * G(k, k) - h(k) < 0.5 * G(best, best) - h(best)) best = k;
    SmallVec w = SmallVec::Zero(n);
    w(best) = 1.0;
    std::vector<char> free_set(n, 0);
    free_set[best] = 1;
    for (int iter = 0; iter < 4 * n + 8; ++iter) {
        int m = 0;
        int idx[kMaxCandidates];
        for (int k = 0; k < n; ++k)
            if (free_set[k]) idx[m++] = k;
        SmallMat K(m + 1, m + 1);
        SmallVec rhs(m + 1);
        for (int a = 0; a < m; ++a) {
            for (int b = 0; b < m; ++b) K(a, b) = G(idx[a], idx[b]);
            K(a, m) = -1.0;
            K(m, a) = 1.0;
            rhs(a) = h(idx[a]);
        }
        K(m, m) = 0.0;
        rhs(m) = 1.0;
        const SmallVec sol = K.partialPivLu().solve(rhs);
        bool feasible = true;
        for (int a = 0; a < m; ++a)
            if (!(sol(a) > 0.0)) feasible = false;
        if (feasible) {
            for (int a = 0; a < m; ++a) w(idx[a]) = sol(a);
            const double nu = sol(m);
            const SmallVec g = G * w - h;
            int enter = -1;
            double most = -1e-14 * (std::abs(nu) + G.diagonal().maxCoeff());
            for (int k = 0; k < n; ++k)
                if (!free_set[k] && g(k) - nu < most) {
                    most = g(k) - nu;
                    enter = k;
                }
            if (enter < 0) break;
            free_set[enter] = 1;
        } else {
            // Walk from w towards sol until the first weight reaches zero; drop it.
            double alpha = 1.0;
            int leave = -1;
            for (int a = 0; a < m; ++a) {
                const double wk = w(idx[a]), zk = sol(a);
                if (zk <= 0.0 && wk - zk > 0.0) {
                    const double s = wk / (wk - zk);
                    if (s < alpha) {
                        alpha = s;
                        leave = idx[a];
                    }
                }
            }
            for (int a = 0; a < m; ++a) w(idx[a]) += alpha * (sol(a) - w(idx[a]));
            if (leave < 0) break; // numerical corner: keep the feasible point
            w(leave) = 0.0;
            free_set[leave] = 0;
            for (int a = 0; a < m; ++a)
                if (w(idx[a]) <= 0.0) {
                    w(idx[a]) = 0.0;
                    free_set[idx[a]] = 0;
                }
            bool any = false;
            for (int k = 0; k < n; ++k) any = any || free_set[k];
            if (!any) {
                free_set[best] = 1;
                w.setZero();
                w(best) = 1.0;
            }
        }
    }
    for (int k = 0; k < n; ++k) w(k) = std::max(0.0, w(k));
    const double s = w.sum();
    if (s > 0)
        w /= s;
    else
        w(best) = 1.0;
    return w;
}

/// Everything the solver works on: welded rest positions, frames, adjacency.
struct Work {
    int n = 0;  // welded vertices
    int nf = 0; // frames
    int threads = 0;
    Points P;                      // n by 3
    std::vector<Points> V;         // nf of n by 3
    std::vector<int> adj_ptr, adj; // CSR vertex neighbours
    std::vector<int> frame_sample; // evenly spaced frames for clustering and ranking
    std::vector<int> rank_frames;  // fewer frames for candidate ranking
};

std::vector<int> even_sample(int count, int max_count) {
    std::vector<int> s;
    if (count <= max_count) {
        for (int i = 0; i < count; ++i) s.push_back(i);
        return s;
    }
    for (int k = 0; k < max_count; ++k) s.push_back(static_cast<int>((static_cast<long long>(k) * count) / max_count));
    return s;
}

/// About max_count distinct indices of [0, count) spread by the golden-ratio sequence:
/// unlike a fixed stride it does not alias with regular vertex layouts (rings of a tube).
std::vector<int> spread_sample(int count, int max_count) {
    if (count <= max_count) return even_sample(count, max_count);
    std::vector<int> s;
    s.reserve(max_count);
    const double phi = 0.6180339887498949;
    for (int k = 0; k < max_count; ++k) {
        const double f = k * phi - std::floor(k * phi);
        s.push_back(std::min(count - 1, static_cast<int>(f * count)));
    }
    std::sort(s.begin(), s.end());
    s.erase(std::unique(s.begin(), s.end()), s.end());
    return s;
}

void build_adjacency(Work& w, const Triangles& F) {
    std::vector<std::vector<int>> nb(w.n);
    for (int f = 0; f < F.rows(); ++f)
        for (int k = 0; k < 3; ++k) {
            const int a = F(f, k), b = F(f, (k + 1) % 3);
            if (a == b) continue;
            nb[a].push_back(b);
            nb[b].push_back(a);
        }
    w.adj_ptr.assign(w.n + 1, 0);
    for (int i = 0; i < w.n; ++i) {
        std::sort(nb[i].begin(), nb[i].end());
        nb[i].erase(std::unique(nb[i].begin(), nb[i].end()), nb[i].end());
        w.adj_ptr[i + 1] = w.adj_ptr[i] + static_cast<int>(nb[i].size());
    }
    w.adj.reserve(w.adj_ptr[w.n]);
    for (int i = 0; i < w.n; ++i) w.adj.insert(w.adj.end(), nb[i].begin(), nb[i].end());
}

/// Breadth-first neighbourhood of seed with at least `count` vertices (or its whole
/// component); falls back to rest-space nearest vertices when the mesh has no faces.
std::vector<int> neighbourhood(const Work& w, int seed, int count) {
    std::vector<int> out{seed};
    std::vector<char> seen(w.n, 0);
    seen[seed] = 1;
    for (std::size_t head = 0; head < out.size() && static_cast<int>(out.size()) < count; ++head) {
        const int v = out[head];
        for (int k = w.adj_ptr[v]; k < w.adj_ptr[v + 1]; ++k)
            if (!seen[w.adj[k]]) {
                seen[w.adj[k]] = 1;
                out.push_back(w.adj[k]);
            }
    }
    if (static_cast<int>(out.size()) < std::min(count, 4) && w.n > 1) {
        std::vector<std::pair<double, int>> d;
        for (int i = 0; i < w.n; ++i) d.emplace_back((w.P.row(i) - w.P.row(seed)).squaredNorm(), i);
        const int m = std::min(count, w.n);
        std::partial_sort(d.begin(), d.begin() + m, d.end());
        out.clear();
        for (int k = 0; k < m; ++k) out.push_back(d[k].second);
    }
    return out;
}

/// Rigid motion of a vertex set (weights 1) in the listed frames: Rs/Ts [k] for frames[k].
void fit_set(const Work& w, const std::vector<int>& verts, const std::vector<int>& frames, std::vector<Mat3>& Rs,
             std::vector<Vec3>& Ts) {
    Rs.assign(frames.size(), Mat3::Identity());
    Ts.assign(frames.size(), Vec3::Zero());
    for (std::size_t k = 0; k < frames.size(); ++k) {
        const Points& Vt = w.V[frames[k]];
        double sww = 0;
        Vec3 swwp = Vec3::Zero(), swq = Vec3::Zero();
        Mat3 swpq = Mat3::Zero();
        for (int i : verts) {
            const Vec3 p = w.P.row(i).transpose(), q = Vt.row(i).transpose();
            sww += 1;
            swwp += p;
            swq += q;
            swpq += p * q.transpose();
        }
        rigid_from_sums(sww, swwp, swq, swpq, Rs[k], Ts[k]);
    }
}

/// Hard clustering by rigid motion (k-means with per-cluster Procrustes, growing by
/// splitting off the worst-fit vertex's neighbourhood). Works on sampled vertices and
/// frames; returns a label per welded vertex.
std::vector<int> rigid_clustering(const Work& w, int B, const Progress* progress) {
    const std::vector<int>& fr = w.frame_sample;
    const int nfs = static_cast<int>(fr.size());
    // Sampled vertices bound the cost of the growing phase.
    std::vector<int> S = spread_sample(w.n, 4000);
    const int ns = static_cast<int>(S.size());
    std::vector<Mat3> R(nfs, Mat3::Identity());
    std::vector<Vec3> T(nfs, Vec3::Zero());
    fit_set(w, S, fr, R, T); // one cluster: the best global rigid motion
    int nc = 1;
    std::vector<int> label(ns, 0);
    std::vector<double> err(ns, 0.0);

    auto assign = [&](const std::vector<int>& verts, std::vector<int>& lab, std::vector<double>& e) {
        parallel_for(verts.size(), w.threads, [&](std::size_t s) {
            const int i = verts[s];
            const Vec3 p = w.P.row(i).transpose();
            double best = std::numeric_limits<double>::infinity();
            int bl = 0;
            for (int c = 0; c < nc; ++c) {
                double sum = 0;
                for (int k = 0; k < nfs && sum < best; ++k)
                    sum += (R[k * nc + c] * p + T[k * nc + c] - w.V[fr[k]].row(i).transpose()).squaredNorm();
                if (sum < best) {
                    best = sum;
                    bl = c;
                }
            }
            lab[s] = bl;
            e[s] = best;
        });
    };
    auto refit = [&](const std::vector<int>& verts, const std::vector<int>& lab, const std::vector<int>& frames,
                     std::vector<Mat3>& Rout, std::vector<Vec3>& Tout) {
        const int m = static_cast<int>(frames.size());
        parallel_for(m, w.threads, [&](std::size_t k) {
            const Points& Vt = w.V[frames[k]];
            std::vector<double> sww(nc, 0.0);
            std::vector<Vec3> swwp(nc, Vec3::Zero()), swq(nc, Vec3::Zero());
            std::vector<Mat3> swpq(nc, Mat3::Zero());
            for (std::size_t s = 0; s < verts.size(); ++s) {
                const int i = verts[s], c = lab[s];
                const Vec3 p = w.P.row(i).transpose(), q = Vt.row(i).transpose();
                sww[c] += 1;
                swwp[c] += p;
                swq[c] += q;
                swpq[c] += p * q.transpose();
            }
            for (int c = 0; c < nc; ++c)
                rigid_from_sums(sww[c], swwp[c], swq[c], swpq[c], Rout[k * nc + c], Tout[k * nc + c]);
        });
    };

    assign(S, label, err);
    while (nc < B) {
        check_cancel(progress);
        report_progress(progress, "from_animation: clustering", double(nc) / B);
        // Seed: the worst-fit sampled vertex; its mesh neighbourhood gives the new motion.
        int worst = 0;
        for (int s = 1; s < ns; ++s)
            if (err[s] > err[worst]) worst = s;
        const int m = std::clamp(w.n / (4 * B), 8, 400);
        std::vector<Mat3> Rn;
        std::vector<Vec3> Tn;
        fit_set(w, neighbourhood(w, S[worst], m), fr, Rn, Tn);
        std::vector<Mat3> R2(nfs * (nc + 1));
        std::vector<Vec3> T2(nfs * (nc + 1));
        for (int k = 0; k < nfs; ++k) {
            for (int c = 0; c < nc; ++c) {
                R2[k * (nc + 1) + c] = R[k * nc + c];
                T2[k * (nc + 1) + c] = T[k * nc + c];
            }
            R2[k * (nc + 1) + nc] = Rn[k];
            T2[k * (nc + 1) + nc] = Tn[k];
        }
        R.swap(R2);
        T.swap(T2);
        ++nc;
        for (int round = 0; round < 3; ++round) {
            assign(S, label, err);
            refit(S, label, fr, R, T);
        }
        assign(S, label, err);
    }
    std::vector<int> all(w.n);
    std::iota(all.begin(), all.end(), 0);
    std::vector<int> full_label(w.n, 0);
    std::vector<double> full_err(w.n, 0.0);
    assign(all, full_label, full_err);
    return full_label;
}

/// The SSDR state: bone motions for every frame and K-sparse weights per vertex.
struct State {
    int B = 0;
    int K = 4;
    std::vector<Mat3> R; // [t * B + b]
    std::vector<Vec3> T;
    std::vector<int> idx;    // n * K bone of each slot, -1 unused
    std::vector<double> wt;  // n * K weight of each slot
    double error = 0;        // squared reconstruction error (welded vertices)
    double init_seconds = 0; // time spent clustering
};

/// Sets bone b's motion to the rigid fit of the neighbourhood of `seed` (all frames).
void seed_bone(const Work& w, State& s, int b, int seed) {
    const int m = std::clamp(w.n / (4 * std::max(1, s.B)), 8, 400);
    std::vector<int> frames(w.nf);
    std::iota(frames.begin(), frames.end(), 0);
    std::vector<Mat3> Rs;
    std::vector<Vec3> Ts;
    fit_set(w, neighbourhood(w, seed, m), frames, Rs, Ts);
    for (int t = 0; t < w.nf; ++t) {
        s.R[t * s.B + b] = Rs[t];
        s.T[t * s.B + b] = Ts[t];
    }
}

/// Per-vertex weights: non-negative, summing to one, at most K, from candidate bones
/// (current, neighbours', best single-bone fits). Returns the per-vertex squared error.
std::vector<double> solve_weights(const Work& w, State& s) {
    const int B = s.B, K = s.K, nf = w.nf;
    // Pair sums make the Gram matrix of any vertex O(1) per entry (Kavan et al. 2010):
    // sum_t (R_a p + T_a).(R_b p + T_b) = p^T M_ab p + p.(u_ab + u_ba) + s_ab.
    std::vector<Mat3> M(B * B);
    std::vector<Vec3> u(B * B);
    std::vector<double> sc(B * B);
    parallel_for(B, w.threads, [&](std::size_t a) {
        for (int b = 0; b < B; ++b) {
            Mat3 m = Mat3::Zero();
            Vec3 uv = Vec3::Zero();
            double ss = 0;
            for (int t = 0; t < nf; ++t) {
                const Mat3& Ra = s.R[t * B + a];
                m += Ra.transpose() * s.R[t * B + b];
                uv += Ra.transpose() * s.T[t * B + b];
                ss += s.T[t * B + a].dot(s.T[t * B + b]);
            }
            M[a * B + b] = m;
            u[a * B + b] = uv;
            sc[a * B + b] = ss;
        }
    });
    const int cmax = std::min({B, std::max(2 * K, K + 4), kMaxCandidates});
    const int nrank = std::min(B, K + 1);
    const std::vector<int>& rf = w.rank_frames;
    const std::vector<int> old_idx = s.idx;
    std::vector<double> err(w.n, 0.0);
    parallel_for(w.n, w.threads, [&](std::size_t iu) {
        const int i = static_cast<int>(iu);
        const Vec3 p = w.P.row(i).transpose();
        // Approximate single-bone errors on a few frames rank the candidates.
        std::vector<double> single(B);
        for (int b = 0; b < B; ++b) {
            double e = 0;
            for (int t : rf) e += (s.R[t * B + b] * p + s.T[t * B + b] - w.V[t].row(i).transpose()).squaredNorm();
            single[b] = e;
        }
        std::vector<char> mark(B, 0);
        std::vector<int> cand;
        auto add = [&](int b) {
            if (b >= 0 && !mark[b]) {
                mark[b] = 1;
                cand.push_back(b);
            }
        };
        for (int k = 0; k < K; ++k) add(old_idx[i * K + k]);
        for (int e = w.adj_ptr[i]; e < w.adj_ptr[i + 1]; ++e)
            for (int k = 0; k < K; ++k) add(old_idx[w.adj[e] * K + k]);
        std::vector<int> order(B);
        std::iota(order.begin(), order.end(), 0);
        std::partial_sort(order.begin(), order.begin() + nrank, order.end(),
                          [&](int a, int b) { return single[a] < single[b] || (single[a] == single[b] && a < b); });
        for (int k = 0; k < nrank; ++k) add(order[k]);
        if (static_cast<int>(cand.size()) > cmax) {
            std::stable_sort(cand.begin(), cand.end(), [&](int a, int b) { return single[a] < single[b]; });
            cand.resize(cmax);
        }
        std::sort(cand.begin(), cand.end());
        const int c = static_cast<int>(cand.size());
        SmallMat G(c, c);
        SmallVec h(c);
        double vv = 0;
        for (int t = 0; t < nf; ++t) vv += w.V[t].row(i).squaredNorm();
        for (int a = 0; a < c; ++a) {
            const int ba = cand[a];
            Vec3 rv = Vec3::Zero();
            double tv = 0;
            for (int t = 0; t < nf; ++t) {
                const Vec3 v = w.V[t].row(i).transpose();
                rv += s.R[t * B + ba].transpose() * v;
                tv += s.T[t * B + ba].dot(v);
            }
            h(a) = p.dot(rv) + tv;
            for (int b2 = a; b2 < c; ++b2) {
                const int bb = cand[b2];
                const double g = p.dot(M[ba * B + bb] * p) + p.dot(u[ba * B + bb] + u[bb * B + ba]) + sc[ba * B + bb];
                G(a, b2) = g;
                G(b2, a) = g;
            }
        }
        SmallVec x = simplex_qp(G, h);
        // Keep the K largest and solve again on those alone.
        int nnz = 0;
        for (int a = 0; a < c; ++a) nnz += x(a) > 0;
        std::vector<int> keep;
        if (nnz > K) {
            std::vector<int> o(c);
            std::iota(o.begin(), o.end(), 0);
            std::stable_sort(o.begin(), o.end(), [&](int a, int b) { return x(a) > x(b); });
            keep.assign(o.begin(), o.begin() + K);
            std::sort(keep.begin(), keep.end());
            SmallMat G2(K, K);
            SmallVec h2(K);
            for (int a = 0; a < K; ++a) {
                h2(a) = h(keep[a]);
                for (int b2 = 0; b2 < K; ++b2) G2(a, b2) = G(keep[a], keep[b2]);
            }
            const SmallVec x2 = simplex_qp(G2, h2);
            x.setZero();
            for (int a = 0; a < K; ++a) x(keep[a]) = x2(a);
        }
        int slot = 0;
        for (int a = 0; a < c; ++a)
            if (x(a) > 0 && slot < K) {
                s.idx[i * K + slot] = cand[a];
                s.wt[i * K + slot] = x(a);
                ++slot;
            }
        for (; slot < K; ++slot) {
            s.idx[i * K + slot] = -1;
            s.wt[i * K + slot] = 0.0;
        }
        err[i] = std::max(0.0, vv - 2.0 * h.dot(x) + x.dot(G * x));
    });
    return err;
}

/// Sweeps of Le & Deng's per-bone rigid update, each frame independently; returns the
/// squared error per frame after the last sweep.
std::vector<double> solve_transforms(const Work& w, State& s, int passes) {
    const int B = s.B, K = s.K;
    // Bone -> (vertex, weight) lists.
    std::vector<int> ptr(B + 1, 0);
    for (int i = 0; i < w.n; ++i)
        for (int k = 0; k < K; ++k)
            if (s.idx[i * K + k] >= 0) ++ptr[s.idx[i * K + k] + 1];
    for (int b = 0; b < B; ++b) ptr[b + 1] += ptr[b];
    std::vector<int> vi(ptr[B]);
    std::vector<double> vw(ptr[B]);
    {
        std::vector<int> fill(ptr.begin(), ptr.end() - 1);
        for (int i = 0; i < w.n; ++i)
            for (int k = 0; k < K; ++k) {
                const int b = s.idx[i * K + k];
                if (b < 0) continue;
                vi[fill[b]] = i;
                vw[fill[b]] = s.wt[i * K + k];
                ++fill[b];
            }
    }
    // Frame-independent sums of each bone: with r = v - recon, q = r + w (R p + T) gives
    // sum w q = sum w r + R sum w^2 p + T sum w^2 and sum w p q^T = sum w p r^T + (sum w^2 p p^T) R^T + (sum w^2 p)
    // T^T.
    std::vector<double> cww(B, 0.0);
    std::vector<Vec3> cwwp(B, Vec3::Zero());
    std::vector<Mat3> cwwpp(B, Mat3::Zero());
    std::vector<Vec3> wp(ptr[B]);
    for (int b = 0; b < B; ++b)
        for (int e = ptr[b]; e < ptr[b + 1]; ++e) {
            const Vec3 p = w.P.row(vi[e]).transpose();
            const double ww = vw[e] * vw[e];
            cww[b] += ww;
            cwwp[b] += ww * p;
            cwwpp[b] += ww * p * p.transpose();
            wp[e] = vw[e] * p;
        }
    std::vector<double> ferr(w.nf, 0.0);
    parallel_for(w.nf, w.threads, [&](std::size_t tu) {
        const int t = static_cast<int>(tu);
        const Points& Vt = w.V[t];
        // Residual r = v - reconstruction, kept up to date bone by bone.
        Points res = Vt;
        for (int i = 0; i < w.n; ++i) {
            const Vec3 p = w.P.row(i).transpose();
            Vec3 r = Vec3::Zero();
            for (int k = 0; k < K; ++k) {
                const int b = s.idx[i * K + k];
                if (b >= 0) r += s.wt[i * K + k] * (s.R[t * B + b] * p + s.T[t * B + b]);
            }
            res.row(i) -= r.transpose();
        }
        for (int pass = 0; pass < passes; ++pass) {
            for (int b = 0; b < B; ++b) {
                if (ptr[b] == ptr[b + 1]) continue;
                Mat3& Rb = s.R[t * B + b];
                Vec3& Tb = s.T[t * B + b];
                Vec3 swr = Vec3::Zero();
                Mat3 swpr = Mat3::Zero();
                for (int e = ptr[b]; e < ptr[b + 1]; ++e) {
                    const Vec3 r = res.row(vi[e]).transpose();
                    swr += vw[e] * r;
                    swpr.noalias() += wp[e] * r.transpose();
                }
                const Vec3 swq = swr + Rb * cwwp[b] + Tb * cww[b];
                const Mat3 swpq = swpr + cwwpp[b] * Rb.transpose() + cwwp[b] * Tb.transpose();
                Mat3 Rn = Rb;
                Vec3 Tn = Tb;
                if (!rigid_from_sums(cww[b], cwwp[b], swq, swpq, Rn, Tn)) continue;
                const Mat3 dR = Rn - Rb;
                const Vec3 dT = Tn - Tb;
                for (int e = ptr[b]; e < ptr[b + 1]; ++e) res.row(vi[e]) -= (dR * wp[e] + vw[e] * dT).transpose();
                Rb = Rn;
                Tb = Tn;
            }
        }
        ferr[t] = res.squaredNorm();
    });
    return ferr;
}

/// Clustering, then alternating weight and transform solves with B bones.
State solve_fixed(const Work& w, int B, const SkinningDecompositionOptions& o, double diag, const Progress* progress,
                  int& iterations) {
    const auto t0 = std::chrono::steady_clock::now();
    const int nf = w.nf;
    State s;
    s.K = o.max_influences;
    s.B = std::max(1, B);
    {
        const std::vector<int> label = rigid_clustering(w, s.B, progress);
        s.idx.assign(static_cast<std::size_t>(w.n) * s.K, -1);
        s.wt.assign(static_cast<std::size_t>(w.n) * s.K, 0.0);
        for (int i = 0; i < w.n; ++i) {
            s.idx[i * s.K] = label[i];
            s.wt[i * s.K] = 1.0;
        }
        s.R.assign(static_cast<std::size_t>(nf) * s.B, Mat3::Identity());
        s.T.assign(static_cast<std::size_t>(nf) * s.B, Vec3::Zero());
        const std::vector<double> ferr = solve_transforms(w, s, 1); // exact cluster motions, all frames
        s.error = std::accumulate(ferr.begin(), ferr.end(), 0.0);
    }
    s.init_seconds = seconds_since(t0);
    auto erms_of = [&](double sq) { return 1000.0 * std::sqrt(sq / (3.0 * w.n * nf)) / diag; };
    double prev = std::numeric_limits<double>::infinity();
    int since_change = 0, reseeds = 0;
    iterations = 0;
    std::vector<double> verr;
    for (int it = 0; it < o.iterations; ++it) {
        check_cancel(progress);
        report_progress(progress, "from_animation: solving", double(it) / std::max(1, o.iterations));
        const auto tw = std::chrono::steady_clock::now();
        verr = solve_weights(w, s);
        const double t_weights = seconds_since(tw);
        const auto tt = std::chrono::steady_clock::now();
        const std::vector<double> ferr = solve_transforms(w, s, o.transform_passes);
        const double t_transforms = seconds_since(tt);
        const double e = std::accumulate(ferr.begin(), ferr.end(), 0.0);
        s.error = e;
        ++iterations;
        ++since_change;
        log_message(progress, LogLevel::Debug,
                    "from_animation: iteration " + std::to_string(it + 1) + ", bones " + std::to_string(s.B) +
                        ", E_RMS " + std::to_string(erms_of(e)) + ", weights " + std::to_string(t_weights) +
                        " s, transforms " + std::to_string(t_transforms) + " s");
        if (erms_of(e) < o.converged_erms) break;
        const bool stalled = since_change > 2 && prev - e <= o.tolerance * prev;
        prev = e;
        // Bones that lost (almost) all their vertices move to where the error is largest.
        std::vector<double> support(s.B, 0.0);
        for (int i = 0; i < w.n; ++i)
            for (int k = 0; k < s.K; ++k)
                if (s.idx[i * s.K + k] >= 0) support[s.idx[i * s.K + k]] += s.wt[i * s.K + k];
        bool changed = false;
        if (reseeds < 2 * s.B && since_change > 2) {
            std::vector<char> taken(w.n, 0);
            for (int b = 0; b < s.B; ++b) {
                if (support[b] >= 1.0) continue;
                int worst = -1;
                for (int i = 0; i < w.n; ++i)
                    if (!taken[i] && (worst < 0 || verr[i] > verr[worst])) worst = i;
                if (worst < 0) break;
                for (int v : neighbourhood(w, worst, 16)) taken[v] = 1;
                seed_bone(w, s, b, worst);
                ++reseeds;
                changed = true;
            }
        }
        if (changed) {
            since_change = 0;
            prev = std::numeric_limits<double>::infinity();
        } else if (stalled) {
            break;
        }
    }
    return s;
}

double bbox_diagonal(const Points& P) {
    if (P.rows() == 0) return 1.0;
    const double d = (P.colwise().maxCoeff() - P.colwise().minCoeff()).norm();
    return d > 0 ? d : 1.0;
}

void validate(const Points& rest, const Triangles& F, const std::vector<Points>& frames,
              const SkinningDecompositionOptions& o) {
    if (rest.rows() == 0) throw InputError("from-animation: the rest pose has no vertices");
    if (frames.empty()) throw InputError("from-animation: no frames");
    if (!rest.allFinite()) throw InputError("from-animation: the rest pose has a non-finite coordinate");
    for (std::size_t t = 0; t < frames.size(); ++t) {
        if (frames[t].rows() != rest.rows())
            throw InputError("from-animation: frame " + std::to_string(t) + " has " + std::to_string(frames[t].rows()) +
                             " vertices, the rest pose has " + std::to_string(rest.rows()));
        if (!frames[t].allFinite())
            throw InputError("from-animation: frame " + std::to_string(t) + " has a non-finite coordinate");
    }
    for (int f = 0; f < F.rows(); ++f)
        for (int k = 0; k < 3; ++k)
            if (F(f, k) < 0 || F(f, k) >= rest.rows())
                throw InputError("from-animation: triangle " + std::to_string(f) + " has an out-of-range vertex index");
    if (o.bones < 0 || o.max_influences < 1 || o.iterations < 0 || o.transform_passes < 1 || o.max_bones < 1)
        throw InputError("from-animation: bones, max_influences, iterations, transform_passes out of range");
}

} // namespace

std::vector<Points> skin_frames(const Points& rest, const Weights& W,
                                const std::vector<std::vector<Eigen::Matrix3d>>& rotations,
                                const std::vector<std::vector<Vec3>>& translations, int threads) {
    std::vector<Points> out(rotations.size());
    parallel_for(rotations.size(), threads, [&](std::size_t t) {
        Points P = Points::Zero(rest.rows(), 3);
        for (int i = 0; i < W.outerSize(); ++i) {
            const Vec3 p = rest.row(i).transpose();
            Vec3 r = Vec3::Zero();
            for (Weights::InnerIterator it(W, i); it; ++it)
                r += it.value() * (rotations[t][it.col()] * p + translations[t][it.col()]);
            P.row(i) = r.transpose();
        }
        out[t] = std::move(P);
    });
    return out;
}

SkinningMetrics animation_error(const Points& rest, const std::vector<Points>& frames,
                                const std::vector<Points>& recon) {
    SkinningMetrics m;
    const double n = static_cast<double>(rest.rows()), nf = static_cast<double>(frames.size());
    double err = 0, spread = 0;
    for (std::size_t t = 0; t < frames.size(); ++t) {
        err += (frames[t] - recon[t]).squaredNorm();
        const Eigen::RowVector3d c = frames[t].colwise().mean();
        spread += (frames[t].rowwise() - c).squaredNorm();
    }
    m.rmse = std::sqrt(err / (n * nf));
    m.e_rms = 1000.0 * std::sqrt(err / (3.0 * n * nf)) / bbox_diagonal(rest);
    m.distortion_percent = spread > 0 ? 100.0 * std::sqrt(err / spread) : 0.0;
    return m;
}

SkinningDecomposition decompose_animation(const Points& rest_in, const Triangles& F_in,
                                          const std::vector<Points>& frames, const SkinningDecompositionOptions& o,
                                          const Progress* progress) {
    const auto t0 = std::chrono::steady_clock::now();
    validate(rest_in, F_in, frames, o);
    const int nin = static_cast<int>(rest_in.rows());
    const int nf = static_cast<int>(frames.size());
    const double diag = bbox_diagonal(rest_in);

    // Weld rest-coincident vertices that move together (UV seams), so that split copies
    // count once and stay together; results map back to every input vertex.
    std::vector<int> to_work(nin);
    std::vector<int> reps;
    {
        std::vector<int> order(nin);
        std::iota(order.begin(), order.end(), 0);
        if (o.weld) {
            std::sort(order.begin(), order.end(), [&](int a, int b) {
                for (int k = 0; k < 3; ++k)
                    if (rest_in(a, k) != rest_in(b, k)) return rest_in(a, k) < rest_in(b, k);
                return a < b;
            });
        }
        std::vector<int> group_rep(nin, -1);
        const double tol = 1e-7 * diag;
        for (int s = 0; s < nin;) {
            int e = s + 1;
            while (o.weld && e < nin && (rest_in.row(order[e]) - rest_in.row(order[s])).cwiseAbs().maxCoeff() <= 0.0)
                ++e;
            // Within a group of identical rest positions, merge those with the same motion.
            std::vector<int> heads;
            for (int k = s; k < e; ++k) {
                const int v = order[k];
                int found = -1;
                for (int hd : heads) {
                    bool same = true;
                    for (int t = 0; t < nf && same; ++t)
                        same = (frames[t].row(v) - frames[t].row(hd)).cwiseAbs().maxCoeff() <= tol;
                    if (same) {
                        found = hd;
                        break;
                    }
                }
                if (found < 0) heads.push_back(v);
                group_rep[v] = found < 0 ? v : found;
            }
            s = e;
        }
        // Work vertices numbered by their lowest input index, to keep input order.
        std::vector<int> id(nin, -1);
        for (int v = 0; v < nin; ++v) {
            const int r = group_rep[v];
            int low = r;
            (void)low;
            if (id[r] < 0) {
                id[r] = static_cast<int>(reps.size());
                reps.push_back(v);
            }
            to_work[v] = id[r];
        }
    }
    Work w;
    w.n = static_cast<int>(reps.size());
    w.nf = nf;
    w.threads = o.threads;
    w.P.resize(w.n, 3);
    for (int j = 0; j < w.n; ++j) w.P.row(j) = rest_in.row(reps[j]);
    w.V.resize(nf);
    for (int t = 0; t < nf; ++t) {
        w.V[t].resize(w.n, 3);
        for (int j = 0; j < w.n; ++j) w.V[t].row(j) = frames[t].row(reps[j]);
    }
    Triangles F(F_in.rows(), 3);
    for (int f = 0; f < F_in.rows(); ++f)
        for (int k = 0; k < 3; ++k) F(f, k) = to_work[F_in(f, k)];
    build_adjacency(w, F);
    w.frame_sample = even_sample(nf, 24);
    w.rank_frames = even_sample(nf, 12);

    int iterations = 0;
    auto erms_of = [&](double sq) { return 1000.0 * std::sqrt(sq / (3.0 * w.n * nf)) / diag; };
    State s;
    if (o.bones > 0) {
        s = solve_fixed(w, std::min(o.bones, w.n), o, diag, progress, iterations);
    } else {
        // Automatic count: grow by doubling until E_RMS <= target, then bisect; each count
        // gets its own clustering (a fresh start avoids inheriting a poor local minimum).
        const int cap = std::max(1, std::min(o.max_bones, w.n));
        std::vector<std::pair<int, State>> tried;
        auto attempt = [&](int B) -> double {
            int its = 0;
            State st = solve_fixed(w, B, o, diag, progress, its);
            iterations += its;
            const double e = erms_of(st.error);
            log_message(progress, LogLevel::Info,
                        "from_animation: " + std::to_string(B) + " bones, E_RMS " + std::to_string(e));
            tried.emplace_back(B, std::move(st));
            return e;
        };
        int lo = 0, hi = -1; // lo fails the target, hi meets it
        for (int B = 1;; B = std::min(cap, 2 * B)) {
            if (attempt(B) <= o.target_erms) {
                hi = B;
                break;
            }
            lo = B;
            if (B == cap) break;
        }
        if (hi < 0) hi = cap; // target not reached: use the most bones allowed
        while (hi - lo > 1) {
            const int mid = (lo + hi) / 2;
            if (attempt(mid) <= o.target_erms)
                hi = mid;
            else
                lo = mid;
        }
        for (auto& [B, st] : tried)
            if (B == hi) s = std::move(st);
    }

    // Drop bones without weight, then build the result on input vertices.
    std::vector<double> support(s.B, 0.0);
    for (int i = 0; i < w.n; ++i)
        for (int k = 0; k < s.K; ++k)
            if (s.idx[i * s.K + k] >= 0) support[s.idx[i * s.K + k]] += s.wt[i * s.K + k];
    std::vector<int> alive;
    for (int b = 0; b < s.B; ++b)
        if (support[b] > 0) alive.push_back(b);
    const int B = static_cast<int>(alive.size());
    std::vector<int> new_id(s.B, -1);
    for (int k = 0; k < B; ++k) new_id[alive[k]] = k;

    // Bone-to-bone weight overlap -> maximum spanning tree -> parents-first order.
    std::vector<int> order(B), parent_old(B, -1);
    std::iota(order.begin(), order.end(), 0);
    Points centroid = Points::Zero(B, 3);
    {
        std::vector<double> mass(B, 0.0);
        Eigen::MatrixXd overlap = Eigen::MatrixXd::Zero(B, B);
        for (int i = 0; i < w.n; ++i) {
            for (int k = 0; k < s.K; ++k) {
                const int b = s.idx[i * s.K + k] >= 0 ? new_id[s.idx[i * s.K + k]] : -1;
                if (b < 0) continue;
                const double wi = s.wt[i * s.K + k];
                mass[b] += wi;
                centroid.row(b) += wi * w.P.row(i);
                for (int k2 = 0; k2 < s.K; ++k2) {
                    const int b2 = s.idx[i * s.K + k2] >= 0 ? new_id[s.idx[i * s.K + k2]] : -1;
                    if (b2 >= 0 && b2 != b) overlap(b, b2) += std::min(wi, s.wt[i * s.K + k2]);
                }
            }
        }
        for (int b = 0; b < B; ++b) centroid.row(b) /= mass[b];
        if (o.hierarchy && B > 1) {
            // Overlap first; rest distance breaks ties and links separate pieces.
            auto score = [&](int a, int b) {
                return overlap(a, b) + 1e-9 / (1.0 + (centroid.row(a) - centroid.row(b)).norm() / diag);
            };
            int root = 0;
            for (int b = 1; b < B; ++b)
                if (mass[b] > mass[root]) root = b;
            std::vector<char> in(B, 0);
            std::vector<double> best(B, -1.0);
            std::vector<int> from(B, -1);
            int cur = root;
            in[root] = 1;
            std::vector<int> prim{root};
            for (int step = 1; step < B; ++step) {
                for (int b = 0; b < B; ++b)
                    if (!in[b] && score(cur, b) > best[b]) {
                        best[b] = score(cur, b);
                        from[b] = cur;
                    }
                int next = -1;
                for (int b = 0; b < B; ++b)
                    if (!in[b] && (next < 0 || best[b] > best[next])) next = b;
                in[next] = 1;
                parent_old[next] = from[next];
                cur = next;
            }
            // Breadth-first order from the root, children by index: parents come first.
            order.clear();
            order.push_back(root);
            for (std::size_t h = 0; h < order.size(); ++h)
                for (int b = 0; b < B; ++b)
                    if (parent_old[b] == order[h]) order.push_back(b);
        }
    }
    std::vector<int> pos(B);
    for (int k = 0; k < B; ++k) pos[order[k]] = k;

    SkinningDecomposition d;
    d.rest = rest_in;
    d.bone_positions.resize(B, 3);
    d.parents.assign(B, -1);
    for (int k = 0; k < B; ++k) {
        d.bone_positions.row(k) = centroid.row(order[k]);
        d.parents[k] = parent_old[order[k]] >= 0 ? pos[parent_old[order[k]]] : -1;
    }
    d.rotations.assign(nf, std::vector<Mat3>(B));
    d.translations.assign(nf, std::vector<Vec3>(B));
    for (int t = 0; t < nf; ++t)
        for (int k = 0; k < B; ++k) {
            const int b = alive[order[k]];
            d.rotations[t][k] = s.R[t * s.B + b];
            d.translations[t][k] = s.T[t * s.B + b];
        }
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(static_cast<std::size_t>(nin) * s.K);
    int maxinf = 0;
    for (int v = 0; v < nin; ++v) {
        const int i = to_work[v];
        int cnt = 0;
        for (int k = 0; k < s.K; ++k) {
            const int b = s.idx[i * s.K + k];
            if (b < 0 || new_id[b] < 0) continue;
            trip.emplace_back(v, pos[new_id[b]], s.wt[i * s.K + k]);
            ++cnt;
        }
        maxinf = std::max(maxinf, cnt);
    }
    d.weights.resize(nin, B);
    d.weights.setFromTriplets(trip.begin(), trip.end());
    d.weights.makeCompressed();

    const std::vector<Points> recon = skin_frames(d.rest, d.weights, d.rotations, d.translations, o.threads);
    d.metrics = animation_error(d.rest, frames, recon);
    d.metrics.bones = B;
    d.metrics.max_influences = maxinf;
    d.metrics.mean_influences = double(d.weights.nonZeros()) / nin;
    d.metrics.iterations = iterations;
    d.metrics.welded_vertices = nin - w.n;
    d.metrics.compression_ratio = (3.0 * nin * nf) / (3.0 * nin + 2.0 * double(d.weights.nonZeros()) + 7.0 * B * nf);
    d.metrics.init_seconds = s.init_seconds;
    d.metrics.seconds = seconds_since(t0);
    report_progress(progress, "from_animation: solving", 1.0);
    return d;
}

Rig decomposition_to_rig(const SkinningDecomposition& d, const Mesh& mesh, double fps) {
    if (!(fps > 0)) throw InputError("from-animation: fps must be positive");
    Rig rig;
    rig.mesh = mesh;
    rig.mesh.V = d.rest;
    const int B = static_cast<int>(d.parents.size());
    rig.skeleton.name = "from-animation";
    rig.skeleton.space = SkeletonSpace::Mesh;
    for (int b = 0; b < B; ++b) {
        Joint j;
        j.name = "bone" + std::to_string(b);
        j.parent = d.parents[b];
        j.position = d.bone_positions.row(b).transpose();
        rig.skeleton.joints.push_back(j);
    }
    rig.weights = d.weights;
    // Bind pose: joint b at its rest centroid c_b with identity rotation, so the world
    // joint matrix at frame t is M_b(t) * translate(c_b) = [R, R c_b + T]; locals follow.
    AnimationClip clip;
    clip.name = "animation";
    const std::size_t nf = d.rotations.size();
    for (std::size_t t = 0; t < nf; ++t) {
        clip.times.push_back(double(t) / fps);
        std::vector<Eigen::Quaterniond> rot(B);
        std::vector<Vec3> tr(B);
        for (int b = 0; b < B; ++b) {
            const Mat3& R = d.rotations[t][b];
            const Vec3 pos = R * d.bone_positions.row(b).transpose() + d.translations[t][b];
            const int p = d.parents[b];
            if (p < 0) {
                rot[b] = Eigen::Quaterniond(R).normalized();
                tr[b] = pos;
            } else {
                const Mat3& Rp = d.rotations[t][p];
                const Vec3 ppos = Rp * d.bone_positions.row(p).transpose() + d.translations[t][p];
                rot[b] = Eigen::Quaterniond(Rp.transpose() * R).normalized();
                tr[b] = Rp.transpose() * (pos - ppos);
            }
        }
        clip.rotations.push_back(std::move(rot));
        clip.translations.push_back(std::move(tr));
    }
    rig.clips.push_back(std::move(clip));
    return rig;
}

} // namespace autorig
