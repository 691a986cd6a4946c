#pragma once
// Shapes and brute-force references for the discretization tests: everything here
// is independent of the library's BVH and winding-number code, so the tests compare
// the library against a second, naive computation.
#include "autorig/core/types.h"
#include "autorig/io/mesh_io.h"
#include "autorig/prep/normalize.h"
#include "autorig/prep/repair.h"
#include "test_util.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace autorig::test {

struct Shape {
    Points V;
    Triangles F;
};

/// Flips every face when the signed volume is negative, so faces wind outwards.
inline void orient_outward(Shape& s) {
    double vol = 0;
    for (int f = 0; f < s.F.rows(); ++f) {
        const Vec3 a = s.V.row(s.F(f, 0)), b = s.V.row(s.F(f, 1)), c = s.V.row(s.F(f, 2));
        vol += a.dot(b.cross(c)) / 6.0;
    }
    if (vol < 0)
        for (int f = 0; f < s.F.rows(); ++f) std::swap(s.F(f, 1), s.F(f, 2));
}

/// Closed surface of revolution about the x axis through `center`: profile[k] = (x, rho),
/// first and last rho must be 0 (the poles). `segments` around the axis.
inline Shape revolve(const std::vector<std::pair<double, double>>& profile, int segments, const Vec3& center) {
    const int k = static_cast<int>(profile.size());
    const int rings = k - 2;
    Shape s;
    s.V.resize(2 + rings * segments, 3);
    s.V.row(0) = (center + Vec3(profile[0].first, 0, 0)).transpose();
    for (int r = 0; r < rings; ++r)
        for (int j = 0; j < segments; ++j) {
            const double phi = 2 * M_PI * j / segments;
            const auto [x, rho] = profile[r + 1];
            s.V.row(1 + r * segments + j) = (center + Vec3(x, rho * std::cos(phi), rho * std::sin(phi))).transpose();
        }
    const int last = 1 + rings * segments;
    s.V.row(last) = (center + Vec3(profile[k - 1].first, 0, 0)).transpose();
    std::vector<std::array<int, 3>> tris;
    for (int j = 0; j < segments; ++j) {
        const int jn = (j + 1) % segments;
        tris.push_back({0, 1 + jn, 1 + j});
        for (int r = 0; r + 1 < rings; ++r) {
            const int a = 1 + r * segments + j, b = 1 + r * segments + jn;
            const int c = a + segments, d = b + segments;
            tris.push_back({a, b, d});
            tris.push_back({a, d, c});
        }
        tris.push_back({last, 1 + (rings - 1) * segments + j, 1 + (rings - 1) * segments + jn});
    }
    s.F.resize(static_cast<int>(tris.size()), 3);
    for (std::size_t t = 0; t < tris.size(); ++t)
        for (int c = 0; c < 3; ++c) s.F(static_cast<int>(t), c) = tris[t][c];
    orient_outward(s);
    return s;
}

inline Shape sphere(const Vec3& center, double radius, int rings = 48, int segments = 96) {
    std::vector<std::pair<double, double>> profile;
    for (int i = 0; i <= rings; ++i) {
        const double t = M_PI * i / rings;
        profile.emplace_back(-radius * std::cos(t), radius * std::sin(t));
    }
    profile.front().second = 0;
    profile.back().second = 0;
    return revolve(profile, segments, center);
}

/// Capsule along x: axis segment from center - (half_length, 0, 0) to center + (half_length, 0, 0).
inline Shape capsule(const Vec3& center, double half_length, double radius, int cap_rings = 16, int body_rings = 32,
                     int segments = 64) {
    std::vector<std::pair<double, double>> profile;
    for (int i = 0; i <= cap_rings; ++i) {
        const double t = 0.5 * M_PI * i / cap_rings;
        profile.emplace_back(-half_length - radius * std::cos(t), radius * std::sin(t));
    }
    for (int i = 1; i < body_rings; ++i) profile.emplace_back(-half_length + 2 * half_length * i / body_rings, radius);
    for (int i = 0; i <= cap_rings; ++i) {
        const double t = 0.5 * M_PI * i / cap_rings;
        profile.emplace_back(half_length + radius * std::sin(t), radius * std::cos(t));
    }
    profile.front().second = 0;
    profile.back().second = 0;
    return revolve(profile, segments, center);
}

/// Torus around the z axis: tube radius r at distance R from center.
inline Shape torus(const Vec3& center, double R, double r, int nu = 96, int nv = 48) {
    Shape s;
    s.V.resize(nu * nv, 3);
    for (int i = 0; i < nu; ++i)
        for (int j = 0; j < nv; ++j) {
            const double u = 2 * M_PI * i / nu, v = 2 * M_PI * j / nv;
            s.V.row(i * nv + j) = (center + Vec3((R + r * std::cos(v)) * std::cos(u),
                                                 (R + r * std::cos(v)) * std::sin(u), r * std::sin(v)))
                                      .transpose();
        }
    s.F.resize(2 * nu * nv, 3);
    int f = 0;
    for (int i = 0; i < nu; ++i)
        for (int j = 0; j < nv; ++j) {
            const int a = i * nv + j, b = ((i + 1) % nu) * nv + j, c = ((i + 1) % nu) * nv + (j + 1) % nv,
                      d = i * nv + (j + 1) % nv;
            s.F.row(f++) << a, b, c;
            s.F.row(f++) << a, c, d;
        }
    orient_outward(s);
    return s;
}

/// A shared character, repaired and mapped into the unit box (+Y up as the manifest says).
inline Shape character(const std::string& name) {
    const Mesh mesh = load_mesh(shared_data("characters/" + name + ".obj"));
    const RepairedMesh r = repair(mesh);
    const Frame frame = normalize(r.V);
    return Shape{frame.to_unit(r.V), r.F};
}

/// Closest point on triangle abc, by projection and the three edges (no region tables).
inline Vec3 naive_closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
    auto on_segment = [&](const Vec3& s, const Vec3& e) {
        const Vec3 d = e - s;
        const double len2 = d.squaredNorm();
        const double t = len2 > 0 ? std::clamp((p - s).dot(d) / len2, 0.0, 1.0) : 0.0;
        return Vec3(s + t * d);
    };
    const Vec3 n = (b - a).cross(c - a);
    const double n2 = n.squaredNorm();
    if (n2 > 0) {
        const Vec3 q = p - n * ((p - a).dot(n) / n2);
        // Barycentric signs via sub-triangle normals.
        const double wa = (c - b).cross(q - b).dot(n), wb = (a - c).cross(q - c).dot(n),
                     wc = (b - a).cross(q - a).dot(n);
        if (wa >= 0 && wb >= 0 && wc >= 0) return q;
    }
    Vec3 best = on_segment(a, b);
    for (const Vec3& cand : {on_segment(b, c), on_segment(c, a)})
        if ((cand - p).squaredNorm() < (best - p).squaredNorm()) best = cand;
    return best;
}

/// Unsigned distance by scanning every triangle.
inline double brute_distance(const Shape& s, const Vec3& p) {
    double best = std::numeric_limits<double>::infinity();
    for (int f = 0; f < s.F.rows(); ++f) {
        const Vec3 q = naive_closest_on_triangle(p, s.V.row(s.F(f, 0)), s.V.row(s.F(f, 1)), s.V.row(s.F(f, 2)));
        best = std::min(best, (q - p).squaredNorm());
    }
    return std::sqrt(best);
}

/// Inside test for closed meshes by majority of ray parities in three skewed directions.
inline bool brute_inside(const Shape& s, const Vec3& p) {
    const Vec3 dirs[3] = {Vec3(0.5377, 0.8163, 0.2104).normalized(), Vec3(-0.3163, 0.1377, 0.9386).normalized(),
                          Vec3(0.7071, -0.6124, -0.3536).normalized()};
    int votes = 0;
    for (const Vec3& d : dirs) {
        int hits = 0;
        for (int f = 0; f < s.F.rows(); ++f) {
            const Vec3 a = s.V.row(s.F(f, 0)), b = s.V.row(s.F(f, 1)), c = s.V.row(s.F(f, 2));
            // Solve p + t d = a + u (b - a) + v (c - a) with Cramer's rule.
            Eigen::Matrix3d M;
            M.col(0) = -d;
            M.col(1) = b - a;
            M.col(2) = c - a;
            const double det = M.determinant();
            if (std::abs(det) < 1e-18) continue;
            const Vec3 x = M.inverse() * (p - a);
            if (x[0] > 0 && x[1] >= 0 && x[2] >= 0 && x[1] + x[2] <= 1) ++hits;
        }
        votes += hits % 2;
    }
    return votes >= 2;
}

/// n points uniform in [lo, hi]^3, fixed seed.
inline std::vector<Vec3> random_points(int n, unsigned seed, double lo = 0.0, double hi = 1.0) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(lo, hi);
    std::vector<Vec3> out(n);
    for (auto& p : out) p = Vec3(u(rng), u(rng), u(rng));
    return out;
}

} // namespace autorig::test
