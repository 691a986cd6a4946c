#include "autorig/core/skeleton.h"

#include "autorig/core/errors.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <queue>
#include <set>

namespace autorig {

Skeleton build_skeleton(const std::string& name, const std::vector<JointSpec>& specs, SkeletonSpace space,
                        const std::string& source) {
    const int n = static_cast<int>(specs.size());
    if (n < 2) throw InputError(source + ": a skeleton needs at least two joints (found " + std::to_string(n) + ")");
    if (n > kMaxSkeletonJoints)
        throw InputError(source + ": " + std::to_string(n) + " joints, more than the " +
                         std::to_string(kMaxSkeletonJoints) + " a skeleton may have (refused)");
    std::map<std::string, int> by_name;
    for (int i = 0; i < n; ++i) {
        const JointSpec& s = specs[i];
        if (s.name.empty()) throw InputError(source + ": joint " + std::to_string(i) + " has no name");
        if (!by_name.emplace(s.name, i).second) throw InputError(source + ": duplicate joint name '" + s.name + "'");
        if (!s.position.allFinite()) throw InputError(source + ": joint '" + s.name + "' has a non-finite position");
        if (s.position.cwiseAbs().maxCoeff() > kMaxJointCoordinate) {
            char at[96];
            std::snprintf(at, sizeof at, "%g, %g, %g", s.position.x(), s.position.y(), s.position.z());
            throw InputError(source + ": joint '" + s.name + "' is at " + at + ": out of range (coordinates up to " +
                             "1e15)");
        }
    }
    std::vector<int> parent(n, -1);
    int root = -1;
    for (int i = 0; i < n; ++i) {
        if (specs[i].parent.empty()) {
            if (root >= 0)
                throw InputError(source + ": two roots ('" + specs[root].name + "' and '" + specs[i].name +
                                 "'); a skeleton has exactly one joint without parent");
            root = i;
            continue;
        }
        auto it = by_name.find(specs[i].parent);
        if (it == by_name.end())
            throw InputError(source + ": joint '" + specs[i].name + "' has a missing parent '" + specs[i].parent + "'");
        if (it->second == i) throw InputError(source + ": joint '" + specs[i].name + "' is its own parent (a cycle)");
        parent[i] = it->second;
    }
    if (root < 0) throw InputError(source + ": no root joint (every joint has a parent: the hierarchy has a cycle)");

    // Stable topological order: always emit the lowest-indexed joint whose parent is out.
    std::vector<std::vector<int>> kids(n);
    for (int i = 0; i < n; ++i)
        if (parent[i] >= 0) kids[parent[i]].push_back(i);
    std::priority_queue<int, std::vector<int>, std::greater<int>> ready;
    ready.push(root);
    std::vector<int> order;
    order.reserve(n);
    while (!ready.empty()) {
        int j = ready.top();
        ready.pop();
        order.push_back(j);
        for (int c : kids[j]) ready.push(c);
    }
    if (static_cast<int>(order.size()) != n) {
        std::vector<bool> seen(n, false);
        for (int j : order) seen[j] = true;
        for (int i = 0; i < n; ++i)
            if (!seen[i]) throw InputError(source + ": the parents of joint '" + specs[i].name + "' form a cycle");
    }
    std::vector<int> new_index(n);
    for (int k = 0; k < n; ++k) new_index[order[k]] = k;

    Skeleton sk;
    sk.name = name;
    sk.space = space;
    sk.joints.resize(n);
    for (int k = 0; k < n; ++k) {
        const JointSpec& s = specs[order[k]];
        Joint& j = sk.joints[k];
        j.name = s.name;
        j.parent = parent[order[k]] < 0 ? -1 : new_index[parent[order[k]]];
        j.position = s.position;
        j.foot = s.foot;
        j.fat = s.fat;
        j.tip = s.tip < 0 ? kids[order[k]].empty() : s.tip == 1;
    }
    for (int k = 0; k < n; ++k) {
        const JointSpec& s = specs[order[k]];
        if (s.symmetric.empty()) continue;
        auto it = by_name.find(s.symmetric);
        if (it == by_name.end())
            throw InputError(source + ": joint '" + s.name + "' names a missing symmetric joint '" + s.symmetric + "'");
        int o = new_index[it->second];
        if (o == k) throw InputError(source + ": joint '" + s.name + "' is named as its own mirror");
        for (int a : {k, o}) {
            int b = a == k ? o : k;
            if (sk.joints[a].symmetric >= 0 && sk.joints[a].symmetric != b)
                throw InputError(source + ": joint '" + sk.joints[a].name + "' has two symmetric partners");
            sk.joints[a].symmetric = b;
        }
    }
    return sk;
}

void validate_skeleton(const Skeleton& sk, const std::string& source) {
    const int n = static_cast<int>(sk.joints.size());
    if (n < 2) throw InputError(source + ": a skeleton needs at least two joints (found " + std::to_string(n) + ")");
    if (n > kMaxSkeletonJoints)
        throw InputError(source + ": " + std::to_string(n) + " joints, more than the " +
                         std::to_string(kMaxSkeletonJoints) + " a skeleton may have (refused)");
    std::set<std::string> names;
    for (int i = 0; i < n; ++i) {
        const Joint& j = sk.joints[i];
        if (j.name.empty()) throw InputError(source + ": joint " + std::to_string(i) + " has no name");
        if (!names.insert(j.name).second) throw InputError(source + ": duplicate joint name '" + j.name + "'");
        if (i == 0 && j.parent != -1) throw InputError(source + ": the first joint must be the root");
        if (i > 0 && (j.parent < 0 || j.parent >= i))
            throw InputError(source + ": joint '" + j.name + "' must come after its parent (one root, no cycles)");
        if (!j.position.allFinite()) throw InputError(source + ": joint '" + j.name + "' has a non-finite position");
        if (j.symmetric >= n || j.symmetric == i || (j.symmetric >= 0 && sk.joints[j.symmetric].symmetric != i))
            throw InputError(source + ": joint '" + j.name + "' has an invalid symmetric partner");
    }
}

std::vector<int> leaf_joints(const Skeleton& sk) {
    std::vector<int> count(sk.joints.size(), 0);
    for (const Joint& j : sk.joints)
        if (j.parent >= 0) ++count[j.parent];
    std::vector<int> out;
    for (std::size_t i = 0; i < count.size(); ++i)
        if (count[i] == 0) out.push_back(static_cast<int>(i));
    return out;
}

namespace {
double skeleton_size(const Skeleton& sk) {
    Eigen::AlignedBox3d box;
    for (const Joint& j : sk.joints) box.extend(j.position);
    return std::max(box.diagonal().norm(), 1e-12);
}
} // namespace

void infer_symmetry(Skeleton& sk, double tolerance) {
    const int n = static_cast<int>(sk.joints.size());
    const double tol = tolerance * skeleton_size(sk);
    // Parents come first, so a joint's parent pairing is settled before the joint's.
    for (int i = 0; i < n; ++i) {
        Joint& a = sk.joints[i];
        if (a.symmetric >= 0 || std::abs(a.position.x()) <= tol) continue;
        int best = -1;
        double best_d = tol;
        for (int k = 0; k < n; ++k) {
            if (k == i || sk.joints[k].symmetric >= 0) continue;
            const Joint& b = sk.joints[k];
            bool parents_match =
                a.parent == b.parent || (a.parent >= 0 && b.parent >= 0 && sk.joints[a.parent].symmetric == b.parent);
            if (!parents_match) continue;
            Vec3 m = b.position;
            m.x() = -m.x();
            double d = (m - a.position).norm();
            if (d < best_d) {
                best_d = d;
                best = k;
            }
        }
        if (best >= 0) {
            a.symmetric = best;
            sk.joints[best].symmetric = i;
        }
    }
}

void infer_feet(Skeleton& sk, double tolerance) {
    for (const Joint& j : sk.joints)
        if (j.foot) return;
    double lo = 1e300, hi = -1e300;
    for (const Joint& j : sk.joints) {
        lo = std::min(lo, j.position.y());
        hi = std::max(hi, j.position.y());
    }
    const double tol = tolerance * std::max(hi - lo, 1e-12);
    for (int i : leaf_joints(sk))
        if (sk.joints[i].position.y() <= lo + tol) sk.joints[i].foot = true;
}

} // namespace autorig
