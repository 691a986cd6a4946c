#pragma once
// Synthetic linear-blend-skinning animations with a known rig, shared by
// tests/test_skinning_decomposition.cpp and bench/bench_from_animation.cpp.
#include "autorig/core/types.h"

#include <cmath>
#include <random>
#include <vector>

namespace autorig::synthetic {

struct Animation {
    Points rest;
    Triangles F;
    std::vector<Points> frames;
    Weights weights; // the generating weights, #V by #bones
    int bones = 0;
};

/// Smooth random local rotations (sums of sines) for a chain or tree of joints:
/// world motion M_b(t) = M_parent(t) * [rotation about the joint position c_b].
inline void animate(const Points& rest, const Weights& W, const std::vector<Vec3>& joints,
                    const std::vector<int>& parents, int frames, double amplitude, unsigned seed,
                    std::vector<Points>& out, bool move_root = true) {
    const int B = static_cast<int>(joints.size());
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    struct Wave {
        Vec3 axis;
        double f1, f2, ph1, ph2;
    };
    std::vector<Wave> waves(B);
    for (auto& wv : waves) {
        wv.axis = Vec3(U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5).normalized();
        wv.f1 = 0.5 + 1.5 * U(rng);
        wv.f2 = 0.5 + 1.5 * U(rng);
        wv.ph1 = 6.283 * U(rng);
        wv.ph2 = 6.283 * U(rng);
    }
    out.assign(frames, Points());
    for (int t = 0; t < frames; ++t) {
        const double s = double(t) / std::max(1, frames - 1) * 6.283;
        std::vector<Eigen::Matrix3d> R(B);
        std::vector<Vec3> T(B);
        for (int b = 0; b < B; ++b) {
            const Wave& wv = waves[b];
            // Axis wobbles so rotations are genuinely 3D over time.
            const Vec3 axis = (wv.axis + 0.5 * Vec3(std::sin(wv.f2 * s + wv.ph2), std::cos(wv.f1 * s), 0)).normalized();
            const double angle = amplitude * std::sin(wv.f1 * s + wv.ph1);
            const Eigen::Matrix3d Rl = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
            const Vec3 Tl = joints[b] - Rl * joints[b];
            const int p = parents[b];
            if (p < 0) {
                R[b] = Rl;
                T[b] =
                    Tl + (move_root ? Vec3(0.3 * std::sin(s), 0.1 * std::sin(2 * s), 0.2 * std::cos(s)) : Vec3::Zero());
            } else {
                R[b] = R[p] * Rl;
                T[b] = R[p] * Tl + T[p];
            }
        }
        Points P = Points::Zero(rest.rows(), 3);
        for (int i = 0; i < W.outerSize(); ++i)
            for (Weights::InnerIterator it(W, i); it; ++it)
                P.row(i) += it.value() * (R[it.col()] * rest.row(i).transpose() + T[it.col()]).transpose();
        out[t] = std::move(P);
    }
}

/// Open tube along +x of length `length`, `rings` x `segments` vertices, driven by a
/// chain of `bones` equal segments; weights blend linearly across +-blend/2 around
/// each inner joint (two influences there, one elsewhere).
inline Animation tube(int rings, int segments, int bones, int frames, unsigned seed = 7, double blend = 0.3,
                      double amplitude = 0.6) {
    Animation a;
    a.bones = bones;
    const double length = 6.0, radius = 0.4;
    a.rest.resize(rings * segments, 3);
    for (int r = 0; r < rings; ++r)
        for (int s = 0; s < segments; ++s) {
            const double th = 6.283185307179586 * s / segments;
            a.rest.row(r * segments + s) << length * r / (rings - 1), radius * std::cos(th), radius * std::sin(th);
        }
    a.F.resize(2 * (rings - 1) * segments, 3);
    int f = 0;
    for (int r = 0; r + 1 < rings; ++r)
        for (int s = 0; s < segments; ++s) {
            const int i0 = r * segments + s, i1 = r * segments + (s + 1) % segments;
            const int j0 = i0 + segments, j1 = i1 + segments;
            a.F.row(f++) << i0, i1, j1;
            a.F.row(f++) << i0, j1, j0;
        }
    const double seg = length / bones;
    std::vector<Eigen::Triplet<double>> trip;
    for (int i = 0; i < a.rest.rows(); ++i) {
        const double x = a.rest(i, 0);
        int b = std::min(bones - 1, static_cast<int>(x / seg));
        // Nearest inner joint and the blend across it.
        const int j = static_cast<int>(std::lround(x / seg)); // joint between bone j-1 and j
        const double d = x - j * seg;
        if (j >= 1 && j < bones && std::abs(d) < blend / 2) {
            const double u = 0.5 + d / blend; // 0 -> bone j-1, 1 -> bone j
            trip.emplace_back(i, j - 1, 1.0 - u);
            trip.emplace_back(i, j, u);
        } else {
            trip.emplace_back(i, b, 1.0);
        }
    }
    a.weights.resize(a.rest.rows(), bones);
    a.weights.setFromTriplets(trip.begin(), trip.end());
    std::vector<Vec3> joints(bones);
    std::vector<int> parents(bones);
    for (int b = 0; b < bones; ++b) {
        joints[b] = Vec3(b * seg, 0, 0);
        parents[b] = b - 1;
    }
    animate(a.rest, a.weights, joints, parents, frames, amplitude, seed, a.frames);
    return a;
}

} // namespace autorig::synthetic
