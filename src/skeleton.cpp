#include "autorig/skeleton.h"

#include "autorig/errors.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <queue>
#include <set>

namespace autorig {

namespace {

// Builder for the built-in templates: `side` joints are created for the left side
// (+X) and mirrored to the right.
struct TemplateBuilder {
    std::vector<JointSpec> specs;

    void add(const std::string& name, const std::string& parent, Vec3 p, bool fat = false, bool tip = false,
             bool foot = false) {
        JointSpec s;
        s.name = name;
        s.parent = parent;
        s.position = p;
        s.fat = fat;
        s.foot = foot;
        s.tip = tip ? 1 : 0;
        specs.push_back(s);
    }
    // A left/right pair: `suffix` like "UpperArm" gives leftUpperArm and rightUpperArm;
    // a parent starting with '*' is itself sided.
    void pair(const std::string& suffix, const std::string& parent, Vec3 left, bool tip = false, bool foot = false) {
        for (int side = 0; side < 2; ++side) {
            std::string pre = side == 0 ? "left" : "right";
            std::string other = side == 0 ? "right" : "left";
            JointSpec s;
            s.name = pre + suffix;
            s.parent = !parent.empty() && parent[0] == '*' ? pre + parent.substr(1) : parent;
            s.symmetric = side == 0 ? other + suffix : std::string();
            s.position = left;
            if (side == 1) s.position.x() = -left.x();
            s.foot = foot;
            s.tip = tip ? 1 : 0;
            specs.push_back(s);
        }
    }
};

// Proportions: heights are fractions of the character's height with the feet at y = 0,
// close to the artist skeletons of data/characters and Pinocchio's templates.
void human_arms(TemplateBuilder& b, const std::string& parent, double y0, double z0) {
    // Arms half-way between a T-pose and an A-pose (30 degrees down), so both embed.
    b.pair("UpperArm", parent, {0.10, y0, z0});
    b.pair("LowerArm", "*UpperArm", {0.245, y0 - 0.085, z0});
    b.pair("Hand", "*LowerArm", {0.365, y0 - 0.155, z0 + 0.01});
    b.pair("HandTip", "*Hand", {0.45, y0 - 0.205, z0 + 0.02}, true);
}

Skeleton human() {
    TemplateBuilder b;
    b.add("hips", "", {0, 0.47, 0}, true);
    b.add("spine", "hips", {0, 0.57, -0.005});
    b.add("chest", "spine", {0, 0.72, -0.01}, true);
    // The skull base (engines' humanoid "Head"), about chin height: 0.79-0.84 in the shared
    // artist rigs, ~0.87 anatomically (0.81 put the neck in the head's part).
    b.add("head", "chest", {0, 0.85, 0});
    b.add("headTop", "head", {0, 1.0, 0}, false, true);
    b.pair("UpperLeg", "hips", {0.06, 0.43, 0});
    b.pair("LowerLeg", "*UpperLeg", {0.065, 0.25, 0.015});
    b.pair("Foot", "*LowerLeg", {0.065, 0.055, -0.01});
    b.pair("Toes", "*Foot", {0.065, 0.015, 0.045});
    b.pair("ToesTip", "*Toes", {0.065, 0.0, 0.10}, true, true);
    human_arms(b, "chest", 0.72, -0.01);
    return build_skeleton("human", b.specs, SkeletonSpace::Template, "template human");
}

// Four legs: hind legs from the hips, front legs from the chest.
void four_legs(TemplateBuilder& b, double x, const Vec3& hind_hip, const Vec3& hind_knee, const Vec3& hind_hock,
               const Vec3& hind_toe, const Vec3& front_shoulder, const Vec3& front_elbow, const Vec3& front_wrist,
               const Vec3& front_toe) {
    auto at = [x](Vec3 p) { p.x() = x; return p; };
    b.pair("HindUpperLeg", "hips", at(hind_hip));
    b.pair("HindLowerLeg", "*HindUpperLeg", at(hind_knee));
    b.pair("HindFoot", "*HindLowerLeg", at(hind_hock));
    b.pair("HindFootTip", "*HindFoot", at(hind_toe), true, true);
    b.pair("FrontUpperLeg", "chest", at(front_shoulder));
    b.pair("FrontLowerLeg", "*FrontUpperLeg", at(front_elbow));
    b.pair("FrontFoot", "*FrontLowerLeg", at(front_wrist));
    b.pair("FrontFootTip", "*FrontFoot", at(front_toe), true, true);
}

Skeleton quadruped() {
    TemplateBuilder b;
    b.add("hips", "", {0, 0.56, -0.34}, true);
    b.add("spine", "hips", {0, 0.62, -0.02});
    b.add("chest", "spine", {0, 0.60, 0.25}, true);
    b.add("neck", "chest", {0, 0.66, 0.34});
    b.add("head", "neck", {0, 0.76, 0.46});
    b.add("headTip", "head", {0, 0.70, 0.78}, false, true);
    b.add("tail", "hips", {0, 0.64, -0.50});
    b.add("tailTip", "tail", {0, 0.50, -1.0}, false, true);
    four_legs(b, 0.09, {0, 0.58, -0.38}, {0, 0.38, -0.34}, {0, 0.20, -0.47}, {0, 0.0, -0.42}, {0, 0.60, 0.23},
              {0, 0.33, 0.22}, {0, 0.085, 0.23}, {0, 0.0, 0.28});
    return build_skeleton("quadruped", b.specs, SkeletonSpace::Template, "template quadruped");
}

// Pinocchio's horse differs from its quadruped by a raised neck and a hock in the hind
// leg; ours has the hock already, so the horse is a quadruped with horse proportions.
Skeleton horse() {
    TemplateBuilder b;
    b.add("hips", "", {0, 0.62, -0.40}, true);
    b.add("spine", "hips", {0, 0.64, -0.05});
    b.add("chest", "spine", {0, 0.62, 0.28}, true);
    b.add("neck", "chest", {0, 0.75, 0.40});
    b.add("head", "neck", {0, 0.95, 0.52});
    b.add("headTip", "head", {0, 0.78, 0.72}, false, true);
    b.add("tail", "hips", {0, 0.66, -0.52});
    b.add("tailTip", "tail", {0, 0.35, -0.62}, false, true);
    four_legs(b, 0.10, {0, 0.62, -0.44}, {0, 0.45, -0.36}, {0, 0.28, -0.48}, {0, 0.0, -0.46}, {0, 0.58, 0.30},
              {0, 0.36, 0.26}, {0, 0.12, 0.28}, {0, 0.0, 0.30});
    return build_skeleton("horse", b.specs, SkeletonSpace::Template, "template horse");
}

Skeleton centaur() {
    TemplateBuilder b;
    b.add("hips", "", {0, 0.40, -0.40}, true);
    b.add("spine", "hips", {0, 0.42, -0.05});
    b.add("chest", "spine", {0, 0.42, 0.25}, true);
    b.add("torso", "chest", {0, 0.58, 0.32});
    b.add("upperChest", "torso", {0, 0.78, 0.32}, true);
    b.add("head", "upperChest", {0, 0.85, 0.32});
    b.add("headTop", "head", {0, 1.0, 0.32}, false, true);
    b.add("tail", "hips", {0, 0.44, -0.52});
    b.add("tailTip", "tail", {0, 0.20, -0.62}, false, true);
    four_legs(b, 0.08, {0, 0.40, -0.44}, {0, 0.28, -0.36}, {0, 0.16, -0.46}, {0, 0.0, -0.44}, {0, 0.38, 0.26},
              {0, 0.24, 0.24}, {0, 0.08, 0.26}, {0, 0.0, 0.28});
    b.pair("UpperArm", "upperChest", {0.09, 0.78, 0.32});
    b.pair("LowerArm", "*UpperArm", {0.20, 0.70, 0.34});
    b.pair("Hand", "*LowerArm", {0.30, 0.63, 0.36});
    b.pair("HandTip", "*Hand", {0.36, 0.59, 0.37}, true);
    return build_skeleton("centaur", b.specs, SkeletonSpace::Template, "template centaur");
}

} // namespace

const std::vector<std::string>& template_names() {
    static const std::vector<std::string> names{"human", "quadruped", "horse", "centaur"};
    return names;
}

Skeleton template_skeleton(const std::string& name) {
    if (name == "human") return human();
    if (name == "quadruped") return quadruped();
    if (name == "horse") return horse();
    if (name == "centaur") return centaur();
    throw InputError("unknown skeleton template '" + name + "' (expected human, quadruped, horse or centaur)");
}

Skeleton build_skeleton(const std::string& name, const std::vector<JointSpec>& specs, SkeletonSpace space,
                        const std::string& source) {
    const int n = static_cast<int>(specs.size());
    if (n < 2)
        throw InputError(source + ": a skeleton needs at least two joints (found " + std::to_string(n) + ")");
    std::map<std::string, int> by_name;
    for (int i = 0; i < n; ++i) {
        const JointSpec& s = specs[i];
        if (s.name.empty()) throw InputError(source + ": joint " + std::to_string(i) + " has no name");
        if (!by_name.emplace(s.name, i).second) throw InputError(source + ": duplicate joint name '" + s.name + "'");
        if (!s.position.allFinite()) throw InputError(source + ": joint '" + s.name + "' has a non-finite position");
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
            if (!seen[i])
                throw InputError(source + ": the parents of joint '" + specs[i].name + "' form a cycle");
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
    std::set<std::string> names;
    for (int i = 0; i < n; ++i) {
        const Joint& j = sk.joints[i];
        if (j.name.empty()) throw InputError(source + ": joint " + std::to_string(i) + " has no name");
        if (!names.insert(j.name).second) throw InputError(source + ": duplicate joint name '" + j.name + "'");
        if (i == 0 && j.parent != -1) throw InputError(source + ": the first joint must be the root");
        if (i > 0 && (j.parent < 0 || j.parent >= i))
            throw InputError(source + ": joint '" + j.name + "' must come after its parent (one root, no cycles)");
        if (!j.position.allFinite()) throw InputError(source + ": joint '" + j.name + "' has a non-finite position");
        if (j.symmetric >= n || j.symmetric == i ||
            (j.symmetric >= 0 && sk.joints[j.symmetric].symmetric != i))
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
            bool parents_match = a.parent == b.parent ||
                                 (a.parent >= 0 && b.parent >= 0 && sk.joints[a.parent].symmetric == b.parent);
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
