#include "autorig/core/winding_number.h"

#include <algorithm>
#include <cmath>

namespace autorig {

namespace {
constexpr int kLeafSize = 8;
constexpr double kInv4Pi = 0.25 / M_PI;
} // namespace

WindingNumber::WindingNumber(const Points& V, const Triangles& F, double beta) : V_(V), F_(F), beta_(beta) {
    const int n = static_cast<int>(F_.rows());
    if (n == 0) return;
    std::vector<Vec3> centroids(n);
    for (int f = 0; f < n; ++f)
        centroids[f] = (V_.row(F_(f, 0)) + V_.row(F_(f, 1)) + V_.row(F_(f, 2))).transpose() / 3.0;
    order_.resize(n);
    for (int f = 0; f < n; ++f) order_[f] = f;
    nodes_.reserve(2 * (n / kLeafSize + 1));
    build(0, n, centroids);
}

int WindingNumber::build(int begin, int end, std::vector<Vec3>& centroids) {
    const int id = static_cast<int>(nodes_.size());
    nodes_.emplace_back();
    nodes_[id].begin = begin;
    nodes_[id].end = end;
    if (end - begin <= kLeafSize) {
        // Dipole moment and area-weighted centre of the leaf's triangles.
        Vec3 area_normal = Vec3::Zero(), weighted = Vec3::Zero(), mean = Vec3::Zero();
        double area = 0.0;
        for (int i = begin; i < end; ++i) {
            const int f = order_[i];
            const Vec3 a = V_.row(F_(f, 0)), b = V_.row(F_(f, 1)), c = V_.row(F_(f, 2));
            const Vec3 n = 0.5 * (b - a).cross(c - a);
            const double ar = n.norm();
            area_normal += n;
            weighted += ar * centroids[f];
            mean += centroids[f];
            area += ar;
        }
        // Degenerate leaves (zero area) fall back to the plain mean of centroids.
        const Vec3 center = area > 0.0 ? Vec3(weighted / area) : Vec3(mean / double(end - begin));
        double r2 = 0.0;
        for (int i = begin; i < end; ++i)
            for (int k = 0; k < 3; ++k) r2 = std::max(r2, (Vec3(V_.row(F_(order_[i], k))) - center).squaredNorm());
        Node& node = nodes_[id];
        node.center = center;
        node.area_normal = area_normal;
        node.area = area;
        node.radius = std::sqrt(r2);
        return id;
    }

    Eigen::AlignedBox3d cbox;
    for (int i = begin; i < end; ++i) cbox.extend(centroids[order_[i]]);
    int axis = 0;
    cbox.sizes().maxCoeff(&axis);
    const int mid = begin + (end - begin) / 2;
    // nth_element with a total order (centroid, then index) keeps the tree deterministic.
    std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end, [&](int x, int y) {
        const double cx = centroids[x][axis], cy = centroids[y][axis];
        return cx < cy || (cx == cy && x < y);
    });
    const int left = build(begin, mid, centroids);
    const int right = build(mid, end, centroids);
    // Internal nodes combine their children: O(1) per node.
    const Node& l = nodes_[left];
    const Node& r = nodes_[right];
    const double area = l.area + r.area;
    const Vec3 center =
        area > 0.0 ? Vec3((l.area * l.center + r.area * r.center) / area) : Vec3(0.5 * (l.center + r.center));
    const double radius = std::max((l.center - center).norm() + l.radius, (r.center - center).norm() + r.radius);
    Node& node = nodes_[id];
    node.left = left;
    node.right = right;
    node.center = center;
    node.area_normal = l.area_normal + r.area_normal;
    node.area = area;
    node.radius = radius;
    return id;
}

double WindingNumber::solid_angle(int f, const Vec3& p) const {
    // Van Oosterom & Strackee: tan(Omega/2) = det[a b c] / (|a||b||c| + (a.b)|c| + (a.c)|b| + (b.c)|a|).
    const Vec3 a = Vec3(V_.row(F_(f, 0))) - p, b = Vec3(V_.row(F_(f, 1))) - p, c = Vec3(V_.row(F_(f, 2))) - p;
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    const double det = a.dot(b.cross(c));
    const double den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
    return 2.0 * std::atan2(det, den);
}

double WindingNumber::operator()(const Vec3& p) const {
    if (nodes_.empty()) return 0.0;
    double sum = 0.0;
    int stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
        const Node& node = nodes_[stack[--top]];
        const Vec3 d = node.center - p;
        const double dist2 = d.squaredNorm();
        if (dist2 > beta_ * beta_ * node.radius * node.radius) {
            // Far field: the node's triangles seen as one dipole.
            sum += d.dot(node.area_normal) / (dist2 * std::sqrt(dist2));
            continue;
        }
        if (node.left < 0) {
            for (int i = node.begin; i < node.end; ++i) sum += solid_angle(order_[i], p);
            continue;
        }
        stack[top++] = node.left;
        stack[top++] = node.right;
    }
    return sum * kInv4Pi;
}

double WindingNumber::exact(const Vec3& p) const {
    double sum = 0.0;
    for (int f = 0; f < F_.rows(); ++f) sum += solid_angle(f, p);
    return sum * kInv4Pi;
}

} // namespace autorig
