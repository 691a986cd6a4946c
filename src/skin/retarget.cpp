// Retargeting by world-space bone rotations relative to each side's rest pose
// (docs/motion.md). Joint roles are found by names and by skeleton structure, so
// Mixamo/Rokoko, CMU, Daz and Pinocchio captures map without a table per file.
#include "autorig/skin/retarget.h"

#include "autorig/core/errors.h"

#include <Eigen/SVD>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <limits>
#include <set>

namespace autorig {

namespace {

using Quat = Eigen::Quaterniond;

// ------------------------------------------------------------------ names -> roles
std::vector<std::string> tokens_of(const std::string& raw) {
    std::string name = raw;
    if (const auto colon = name.find_last_of(':'); colon != std::string::npos) name = name.substr(colon + 1);
    std::vector<std::string> out;
    std::string cur;
    auto flush = [&] {
        if (!cur.empty()) {
            std::string low;
            for (char c : cur) low += char(std::tolower(static_cast<unsigned char>(c)));
            if (!std::all_of(low.begin(), low.end(),
                             [](char c) { return std::isdigit(static_cast<unsigned char>(c)); }))
                out.push_back(low);
            cur.clear();
        }
    };
    for (std::size_t i = 0; i < name.size(); ++i) {
        const unsigned char c = static_cast<unsigned char>(name[i]);
        if (!std::isalnum(c)) {
            flush();
            continue;
        }
        if (std::isupper(c) && !cur.empty()) {
            const bool prev_lower = std::islower(static_cast<unsigned char>(cur.back())) ||
                                    std::isdigit(static_cast<unsigned char>(cur.back()));
            const bool next_lower = i + 1 < name.size() && std::islower(static_cast<unsigned char>(name[i + 1]));
            // "LeftArm" -> Left|Arm; "LHipJoint" -> L|Hip|Joint
            if (prev_lower || (std::isupper(static_cast<unsigned char>(cur.back())) && next_lower)) flush();
        }
        if (std::isdigit(c) && !cur.empty() && !std::isdigit(static_cast<unsigned char>(cur.back()))) flush();
        cur += char(c);
    }
    flush();
    return out;
}

enum Side { None = 0, Left = 1, Right = 2 };

struct NameInfo {
    Side side = None;
    std::string base; // the tokens without the side, concatenated
};

NameInfo classify(const std::string& name) {
    static const std::set<std::string> parts{
        "hand",    "shldr",    "shoulder", "forearm",  "thigh",    "shin",     "foot",     "collar", "uparm", "loarm",
        "upleg",   "loleg",    "arm",      "leg",      "hip",      "knee",     "elbow",    "wrist",  "toe",   "toes",
        "buttock", "clavicle", "ankle",    "upperarm", "lowerarm", "upperleg", "lowerleg", "calf"};
    NameInfo info;
    auto toks = tokens_of(name);
    std::vector<std::string> rest;
    for (const auto& t : toks) {
        if (info.side == None && (t == "left" || t == "l"))
            info.side = Left;
        else if (info.side == None && (t == "right" || t == "r"))
            info.side = Right;
        else
            rest.push_back(t);
    }
    if (info.side == None && !rest.empty() && rest[0].size() > 1 && (rest[0][0] == 'l' || rest[0][0] == 'r')) {
        std::string tail = rest[0].substr(1);
        std::string joined = tail;
        for (std::size_t i = 1; i < rest.size(); ++i) joined += rest[i];
        if (parts.count(tail) || parts.count(joined)) { // lShldr, lhand, rForeArm
            info.side = rest[0][0] == 'l' ? Left : Right;
            rest[0] = tail;
        }
    }
    for (const auto& t : rest)
        if (t != "joint" && t != "jnt" && t != "bone" && t != "b" && t != "bip" && t != "mixamorig" &&
            t != "skeleton" && t != "def")
            info.base += t;
    return info;
}

bool is_lower_arm(const std::string& b) {
    return b == "forearm" || b == "lowerarm" || b == "loarm" || b == "lowarm" || b == "elbow";
}
bool is_lower_leg(const std::string& b) {
    return b == "leg" || b == "lowerleg" || b == "loleg" || b == "lowleg" || b == "knee" || b == "shin" || b == "calf";
}

struct Tree {
    std::vector<std::string> names;
    std::vector<int> parent;
    std::vector<char> end; // chain ends without channels (not drivable)

    int depth(int j) const {
        int d = 0;
        for (int p = parent[std::size_t(j)]; p >= 0; p = parent[std::size_t(p)]) ++d;
        return d;
    }
    bool is_ancestor(int a, int j) const { // a is j or above j
        for (int p = j; p >= 0; p = parent[std::size_t(p)])
            if (p == a) return true;
        return false;
    }
    int lca(int a, int b) const {
        for (int p = a; p >= 0; p = parent[std::size_t(p)])
            if (is_ancestor(p, b)) return p;
        return -1;
    }
    std::vector<int> children(int j) const {
        std::vector<int> c;
        for (std::size_t i = 0; i < parent.size(); ++i)
            if (parent[i] == j) c.push_back(int(i));
        return c;
    }
    // The joint right below `top` on the way down to `bottom`, or -1.
    int step_towards(int top, int bottom) const {
        int prev = -1;
        for (int p = bottom; p >= 0; p = parent[std::size_t(p)]) {
            if (p == top) return prev;
            prev = p;
        }
        return -1;
    }
    int first_child(int j, bool allow_end) const {
        for (int c : children(j))
            if (allow_end || !end[std::size_t(c)]) return c;
        return -1;
    }
};

const char* const kSided[] = {"UpperLeg", "LowerLeg", "Foot", "Toes", "Shoulder", "UpperArm", "LowerArm", "Hand"};

// role name ("hips", "leftUpperArm", ...) -> joint index
// Without `root_fallback`, hips are only found from names (so that structure can decide).
std::map<std::string, int> find_roles(const Tree& t, bool root_fallback = true) {
    std::map<std::string, int> roles;
    const int n = int(t.names.size());
    std::vector<NameInfo> info(static_cast<std::size_t>(n));
    for (int j = 0; j < n; ++j) info[std::size_t(j)] = classify(t.names[std::size_t(j)]);
    for (int s = Left; s <= Right; ++s) {
        const std::string side = s == Left ? "left" : "right";
        int lower_arm = -1, lower_leg = -1;
        for (int j = 0; j < n; ++j) {
            if (info[std::size_t(j)].side != s || t.end[std::size_t(j)]) continue;
            const std::string& b = info[std::size_t(j)].base;
            if (is_lower_arm(b) && (lower_arm < 0 || t.depth(j) < t.depth(lower_arm))) lower_arm = j;
            if (is_lower_leg(b) && (lower_leg < 0 || t.depth(j) < t.depth(lower_leg))) lower_leg = j;
        }
        if (lower_arm >= 0) {
            roles[side + "LowerArm"] = lower_arm;
            if (t.parent[std::size_t(lower_arm)] >= 0) roles[side + "UpperArm"] = t.parent[std::size_t(lower_arm)];
            if (int h = t.first_child(lower_arm, false); h >= 0) roles[side + "Hand"] = h;
        }
        if (lower_leg >= 0) {
            roles[side + "LowerLeg"] = lower_leg;
            if (t.parent[std::size_t(lower_leg)] >= 0) roles[side + "UpperLeg"] = t.parent[std::size_t(lower_leg)];
            if (int f = t.first_child(lower_leg, false); f >= 0) {
                roles[side + "Foot"] = f;
                if (int toe = t.first_child(f, false); toe >= 0) roles[side + "Toes"] = toe;
            }
        }
    }
    auto role = [&](const std::string& r) {
        auto it = roles.find(r);
        return it == roles.end() ? -1 : it->second;
    };
    auto named = [&](std::initializer_list<const char*> words) {
        int best = -1;
        for (int j = 0; j < n; ++j) {
            if (info[std::size_t(j)].side != None || t.end[std::size_t(j)]) continue;
            for (const char* w : words)
                if (info[std::size_t(j)].base == w && (best < 0 || t.depth(j) < t.depth(best))) best = j;
        }
        return best;
    };
    int hips = -1;
    if (role("leftUpperLeg") >= 0 && role("rightUpperLeg") >= 0)
        hips = t.lca(role("leftUpperLeg"), role("rightUpperLeg"));
    if (hips < 0) hips = named({"hips", "hip", "pelvis"});
    if (hips < 0 && n > 0 && root_fallback) hips = 0;
    if (hips >= 0) roles["hips"] = hips;
    int chest = -1;
    if (role("leftUpperArm") >= 0 && role("rightUpperArm") >= 0)
        chest = t.lca(role("leftUpperArm"), role("rightUpperArm"));
    if (chest < 0) chest = named({"chest", "upperchest", "spine2", "spine3"});
    if (chest >= 0 && hips >= 0 && !t.is_ancestor(hips, chest)) chest = -1;
    int head = named({"head"});
    if (head >= 0 && chest >= 0 && !t.is_ancestor(chest, head)) head = -1;
    if (head >= 0) roles["head"] = head;
    if (chest >= 0 && chest != hips) {
        const int spine = t.step_towards(hips, chest);
        if (spine >= 0 && spine != chest) {
            roles["spine"] = spine;
            roles["chest"] = chest;
        } else {
            // One joint between the hips and the arms: it bends like a spine.
            roles["spine"] = chest;
        }
        if (head >= 0) {
            const int neck = t.step_towards(chest, head);
            if (neck >= 0 && neck != head) roles["neck"] = neck;
        }
        for (const char* s : {"left", "right"}) {
            const int ua = role(std::string(s) + "UpperArm");
            if (ua < 0) continue;
            const int sh = t.step_towards(chest, ua);
            if (sh >= 0 && sh != ua) roles[std::string(s) + "Shoulder"] = sh;
        }
    }
    return roles;
}

Vec3 snap_to_axis(const Vec3& v);

// Roles from the hierarchy and the captured poses alone, for captures whose names say
// nothing. Which chains are legs, spine and arms comes from the tree: the hips are the
// first joint with three or more children, and at a branch two children with the most
// alike subtrees are a left/right pair (legs at the hips, arms or eyes higher up) while
// the remaining one continues the spine. Positions in the first frames give up, forward
// (the toes point forward), the sides and each chain's joints.
std::map<std::string, int> structural_roles(const Tree& t, const MotionClip& m) {
    std::map<std::string, int> roles;
    const int n = int(t.names.size());
    if (n == 0) return roles;
    std::vector<int> size(std::size_t(n), 1);
    for (int j = n - 1; j > 0; --j)
        if (t.parent[std::size_t(j)] >= 0) size[std::size_t(t.parent[std::size_t(j)])] += size[std::size_t(j)];
    auto kids = [&](int j) {
        std::vector<int> k;
        for (int c : t.children(j))
            if (!t.end[std::size_t(c)]) k.push_back(c);
        return k;
    };
    // Mean world positions over a few early frames: one frame may be mid-jump, and some
    // exporters' rest poses are degenerate (every offset along one axis).
    std::vector<Vec3> P(std::size_t(n), Vec3::Zero());
    {
        std::vector<Quat> wr;
        std::vector<Vec3> wp;
        const std::size_t frames = std::max<std::size_t>(1, std::min<std::size_t>(m.frame_count(), 8));
        for (std::size_t f = 0; f < frames; ++f) {
            m.world_pose(m.frame_count() ? long(f) : -1, wr, wp);
            for (int j = 0; j < n; ++j) P[std::size_t(j)] += wp[std::size_t(j)] / double(frames);
        }
    }
    // A branch: the pair of children with the most alike subtree sizes (larger first on ties).
    auto pair_of = [&](const std::vector<int>& k, int* a, int* b) {
        int best = -1;
        for (std::size_t i = 0; i < k.size(); ++i)
            for (std::size_t l = i + 1; l < k.size(); ++l) {
                const int d = std::abs(size[std::size_t(k[i])] - size[std::size_t(k[l])]);
                const int s = size[std::size_t(k[i])] + size[std::size_t(k[l])];
                if (best < 0 || d < best || (d == best && s > size[std::size_t(*a)] + size[std::size_t(*b)])) {
                    best = d;
                    *a = k[i];
                    *b = k[l];
                }
            }
        return best >= 0;
    };
    int hips = 0;
    while (kids(hips).size() == 1) hips = kids(hips)[0];
    std::vector<int> hk = kids(hips);
    if (hk.size() < 3) return roles;
    roles["hips"] = hips;
    int leg_a = -1, leg_b = -1;
    pair_of(hk, &leg_a, &leg_b);
    int spine_child = -1;
    for (int c : hk)
        if (c != leg_a && c != leg_b && (spine_child < 0 || size[std::size_t(c)] > size[std::size_t(spine_child)]))
            spine_child = c;
    // The spine path: through the unpaired child at each branch; a branch of pairs only
    // (the eyes) ends it at the head.
    std::vector<int> path{spine_child};
    int arm_a = -1, arm_b = -1, chest_branch = -1;
    for (;;) {
        const std::vector<int> k = kids(path.back());
        if (k.empty()) break;
        if (k.size() == 1) {
            path.push_back(k[0]);
            continue;
        }
        int a = -1, b = -1;
        pair_of(k, &a, &b);
        int next = -1;
        for (int c : k)
            if (c != a && c != b && (next < 0 || size[std::size_t(c)] > size[std::size_t(next)])) next = c;
        if (arm_a < 0 && kids(a).size() + kids(b).size() >= 2 && size[std::size_t(a)] >= 3 &&
            size[std::size_t(b)] >= 3) {
            arm_a = a;
            arm_b = b;
            chest_branch = path.back();
        }
        if (next < 0) break;
        path.push_back(next);
    }
    // Follows the largest subtree down a limb: the limb's joints in order, chain ends included.
    auto chain_from = [&](int c) {
        std::vector<int> ch{c};
        for (;;) {
            const auto all = t.children(ch.back());
            if (all.empty()) break;
            int best = all[0];
            for (int x : all)
                if (size[std::size_t(x)] > size[std::size_t(best)]) best = x;
            ch.push_back(best);
        }
        return ch;
    };
    const int head = path.back();
    const Vec3 up = snap_to_axis(P[std::size_t(head)] - P[std::size_t(hips)]);
    std::vector<int> leg[2] = {chain_from(leg_a), chain_from(leg_b)};
    // Legs: the two longest consecutive bones are the thigh and the shin.
    auto longest_pair = [&](const std::vector<int>& ch) {
        int best = -1;
        double len = -1;
        for (std::size_t i = 0; i + 2 < ch.size(); ++i) {
            const double l = (P[std::size_t(ch[i + 1])] - P[std::size_t(ch[i])]).norm() +
                             (P[std::size_t(ch[i + 2])] - P[std::size_t(ch[i + 1])]).norm();
            if (l > len + 1e-9) {
                len = l;
                best = int(i);
            }
        }
        return best;
    };
    const int li[2] = {longest_pair(leg[0]), longest_pair(leg[1])};
    // Forward: from the ankles to the chain ends beyond them (toes), across the up axis.
    Vec3 fwd = Vec3::Zero();
    for (int s = 0; s < 2; ++s)
        if (li[s] >= 0 && std::size_t(li[s] + 2) + 1 < leg[s].size()) {
            const Vec3 d = P[std::size_t(leg[s].back())] - P[std::size_t(leg[s][std::size_t(li[s] + 2)])];
            fwd += d - d.dot(up) * up;
        }
    const Vec3 across = P[std::size_t(leg_a)] - P[std::size_t(leg_b)];
    if (fwd.norm() < 1e-9) fwd = snap_to_axis(across - across.dot(up) * up).cwiseAbs().cross(up);
    const Vec3 left = up.cross(fwd.normalized());
    const bool a_left = (P[std::size_t(leg[0][std::size_t(std::max(li[0], 0))])] - P[std::size_t(hips)]).dot(left) >
                        (P[std::size_t(leg[1][std::size_t(std::max(li[1], 0))])] - P[std::size_t(hips)]).dot(left);
    auto put = [&](const std::string& role, const std::vector<int>& ch, int i) {
        if (i >= 0 && std::size_t(i) < ch.size() && !t.end[std::size_t(ch[std::size_t(i)])])
            roles[role] = ch[std::size_t(i)];
    };
    for (int s = 0; s < 2; ++s) {
        if (li[s] < 0) continue;
        const std::string side = (s == 0) == a_left ? "left" : "right";
        put(side + "UpperLeg", leg[s], li[s]);
        put(side + "LowerLeg", leg[s], li[s] + 1);
        put(side + "Foot", leg[s], li[s] + 2);
        put(side + "Toes", leg[s], li[s] + 3);
    }
    if (arm_a >= 0) {
        std::vector<int> arm[2] = {chain_from(arm_a), chain_from(arm_b)};
        int hand[2];
        for (int s = 0; s < 2; ++s) {
            // The hand is where the fingers branch; without fingers, the two longest bones
            // are the upper arm and the forearm.
            hand[s] = -1;
            for (std::size_t i = 2; i < arm[s].size() && hand[s] < 0; ++i)
                if (kids(arm[s][i]).size() >= 2) hand[s] = int(i);
            if (hand[s] < 0 && longest_pair(arm[s]) >= 0) hand[s] = longest_pair(arm[s]) + 2;
        }
        const Vec3 c = P[std::size_t(chest_branch)];
        const bool arm_a_left = (P[std::size_t(arm[0].back())] - c).dot(left) + (P[std::size_t(arm_a)] - c).dot(left) >
                                (P[std::size_t(arm[1].back())] - c).dot(left) + (P[std::size_t(arm_b)] - c).dot(left);
        for (int s = 0; s < 2; ++s) {
            if (hand[s] < 2) continue;
            const std::string side = (s == 0) == arm_a_left ? "left" : "right";
            put(side + "Hand", arm[s], hand[s]);
            put(side + "LowerArm", arm[s], hand[s] - 1);
            put(side + "UpperArm", arm[s], hand[s] - 2);
            if (hand[s] > 2) put(side + "Shoulder", arm[s], 0);
        }
    }
    if (!t.end[std::size_t(head)] && head != spine_child) roles["head"] = head;
    auto role = [&](const char* r) {
        const auto it = roles.find(r);
        return it == roles.end() ? -1 : it->second;
    };
    int chest = -1;
    if (role("leftUpperArm") >= 0 && role("rightUpperArm") >= 0)
        chest = t.lca(role("leftUpperArm"), role("rightUpperArm"));
    if (chest >= 0 && chest != hips && t.is_ancestor(hips, chest)) {
        const int spine = t.step_towards(hips, chest);
        if (spine >= 0 && spine != chest) {
            roles["spine"] = spine;
            roles["chest"] = chest;
        } else {
            roles["spine"] = chest;
        }
        if (role("head") >= 0 && t.is_ancestor(chest, role("head"))) {
            const int neck = t.step_towards(chest, role("head"));
            if (neck >= 0 && neck != role("head")) roles["neck"] = neck;
        }
    } else if (path.size() > 1) {
        roles["spine"] = path[0];
    }
    return roles;
}

std::vector<std::string> all_roles() {
    std::vector<std::string> r{"hips", "spine", "chest", "neck", "head"};
    for (const char* s : {"left", "right"})
        for (const char* p : kSided) r.push_back(std::string(s) + p);
    return r;
}

std::string lower(std::string s) {
    for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

Tree motion_tree(const MotionClip& m) {
    Tree t;
    for (const auto& j : m.joints) {
        t.names.push_back(j.name);
        t.parent.push_back(j.parent);
        t.end.push_back(j.end_site ? 1 : 0);
    }
    return t;
}

Tree rig_tree(const Skeleton& s) {
    Tree t;
    for (const auto& j : s.joints) {
        t.names.push_back(j.name);
        t.parent.push_back(j.parent);
        t.end.push_back(j.tip ? 1 : 0);
    }
    return t;
}

// Best rotation R with R a_i ~ b_i (unit vectors): Kabsch; one pair: shortest arc.
Eigen::Matrix3d fit_rotation(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
    if (a.empty()) return Eigen::Matrix3d::Identity();
    if (a.size() == 1) return Quat::FromTwoVectors(a[0], b[0]).toRotationMatrix();
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    for (std::size_t i = 0; i < a.size(); ++i) H += a[i] * b[i].transpose();
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
    if ((svd.matrixV() * svd.matrixU().transpose()).determinant() < 0) D(2, 2) = -1;
    return svd.matrixV() * D * svd.matrixU().transpose();
}

Vec3 snap_to_axis(const Vec3& v) {
    int k;
    v.cwiseAbs().maxCoeff(&k);
    Vec3 a = Vec3::Zero();
    a[k] = v[k] >= 0 ? 1 : -1;
    return a;
}

} // namespace

std::vector<int> map_joints(const MotionClip& motion, const Skeleton& rig, const RetargetOptions& options,
                            RetargetReport* report) {
    if (report) *report = {};
    const int nr = int(rig.joints.size());
    std::vector<int> map(static_cast<std::size_t>(nr), -1);
    const Tree mt = motion_tree(motion), rt = rig_tree(rig);
    // Names first; roles the names leave open come from the skeleton's structure.
    auto mroles = find_roles(mt, false);
    {
        std::set<int> named;
        for (const auto& [r, j] : mroles) named.insert(j);
        for (const auto& [r, j] : structural_roles(mt, motion))
            if (!mroles.count(r) && !named.count(j)) {
                mroles[r] = j;
                if (report) report->by_structure.push_back(r);
            }
        if (!mroles.count("hips") && !motion.joints.empty()) mroles["hips"] = 0;
    }
    // Rig side: template names first (case-insensitive), then the same role finder.
    std::map<std::string, int> rroles;
    std::map<std::string, int> by_lower;
    for (int j = 0; j < nr; ++j) by_lower[lower(rig.joints[std::size_t(j)].name)] = j;
    const auto found = find_roles(rt);
    for (const auto& r : all_roles()) {
        if (auto it = by_lower.find(lower(r)); it != by_lower.end())
            rroles[r] = it->second;
        else if (auto f = found.find(r); f != found.end())
            rroles[r] = f->second;
    }
    // A rig with a chest but a motion with only one torso joint: that joint drives the
    // rig's spine (find_roles already put it there); the rig's chest then follows.
    std::set<int> used;
    for (const auto& [r, rj] : rroles) {
        const auto it = mroles.find(r);
        if (it == mroles.end() || rig.joints[std::size_t(rj)].tip) continue;
        if (map[std::size_t(rj)] >= 0 || used.count(it->second)) continue;
        map[std::size_t(rj)] = it->second;
        used.insert(it->second);
    }
    for (const auto& [rname, mname] : options.joint_map) {
        const int rj = rig.find(rname);
        if (rj < 0)
            throw InputError(motion.source + ": joint map names rig joint '" + rname + "', which the rig lacks");
        if (mname.empty()) {
            map[std::size_t(rj)] = -1;
            continue;
        }
        const int mj = motion.find(mname);
        if (mj < 0)
            throw InputError(motion.source + ": joint map names motion joint '" + mname + "', which the motion lacks");
        // The user's choice wins: no other rig joint keeps that motion joint automatically.
        for (int& other : map)
            if (other == mj && options.joint_map.count(rig.joints[std::size_t(&other - map.data())].name) == 0)
                other = -1;
        map[std::size_t(rj)] = mj;
    }
    if (nr > 0 && std::none_of(map.begin(), map.end(), [](int m) { return m >= 0; }))
        throw InputError(motion.source + ": no joint of the motion matches the rig's skeleton (use a joint map)");
    if (report)
        for (int j = 0; j < nr; ++j)
            if (map[std::size_t(j)] < 0 && !rig.joints[std::size_t(j)].tip)
                report->unmapped.push_back(rig.joints[std::size_t(j)].name);
    return map;
}

AnimationClip retarget(const MotionClip& motion, const Skeleton& rig, const RetargetOptions& options,
                       RetargetReport* report) {
    const std::size_t nf = motion.frame_count();
    if (nf == 0) throw InputError(motion.source + ": motion has no frames");
    if (!(motion.frame_time > 0)) throw InputError(motion.source + ": frame time must be positive");
    const int nr = int(rig.joints.size());
    const int nm = int(motion.joints.size());
    const std::vector<int> map = map_joints(motion, rig, options, report);
    const Tree mt = motion_tree(motion), rt = rig_tree(rig);

    std::vector<Quat> mrest_r;
    std::vector<Vec3> mrest_p;
    motion.world_pose(-1, mrest_r, mrest_p);

    auto mapped_role = [&](const char* role) {
        const int j = rig.find(role);
        return j >= 0 && map[std::size_t(j)] >= 0 ? j : -1;
    };
    int rig_hips = mapped_role("hips");
    if (rig_hips < 0)
        for (int j = 0; j < nr && rig_hips < 0; ++j)
            if (map[std::size_t(j)] >= 0) rig_hips = j; // the highest mapped joint stands in
    const int m_hips = map[std::size_t(rig_hips)];

    // --- capture frame -> canonical: up from the upper body, facing from left-right ---
    Eigen::Matrix3d C = Eigen::Matrix3d::Identity();
    std::vector<Quat> wr;
    std::vector<Vec3> wp;
    const std::size_t samples = std::min<std::size_t>(nf, 64);
    {
        int upper = -1;
        for (const char* r : {"head", "neck", "chest", "spine"})
            if (upper < 0 && mapped_role(r) >= 0) upper = map[std::size_t(mapped_role(r))];
        Vec3 up_sum = Vec3::Zero();
        if (upper >= 0 && upper != m_hips)
            for (std::size_t s = 0; s < samples; ++s) {
                motion.world_pose(long(s * (nf - 1) / std::max<std::size_t>(samples - 1, 1)), wr, wp);
                up_sum += (wp[std::size_t(upper)] - wp[std::size_t(m_hips)]).normalized();
            }
        const Vec3 up = up_sum.norm() > 1e-9 ? snap_to_axis(up_sum) : Vec3::UnitY();
        C = Quat::FromTwoVectors(up, Vec3::UnitY()).toRotationMatrix();
        if (options.face_forward) {
            motion.world_pose(0, wr, wp);
            Vec3 left = Vec3::Zero();
            for (const auto& [l, r] : {std::pair<const char*, const char*>{"leftUpperLeg", "rightUpperLeg"},
                                       {"leftUpperArm", "rightUpperArm"}}) {
                const int a = mapped_role(l), b = mapped_role(r);
                if (a >= 0 && b >= 0)
                    left += wp[std::size_t(map[std::size_t(a)])] - wp[std::size_t(map[std::size_t(b)])];
            }
            left = C * left;
            left.y() = 0;
            if (left.norm() > 1e-9) {
                const Vec3 fwd = left.normalized().cross(Vec3::UnitY()); // left x up = forward
                const double angle = std::atan2(fwd.x(), fwd.z());       // heading of fwd about +Y
                C = Eigen::AngleAxisd(-angle, Vec3::UnitY()).toRotationMatrix() * C;
            }
        }
    }
    const Quat Cq(C);

    // --- per-joint rest alignment A: rig rest directions onto the motion's ----------
    std::vector<Vec3> rpos(static_cast<std::size_t>(nr));
    for (int j = 0; j < nr; ++j) rpos[std::size_t(j)] = rig.joints[std::size_t(j)].position;
    std::vector<Quat> align(static_cast<std::size_t>(nr), Quat::Identity());
    for (int j = 0; j < nr; ++j) {
        const int mj = map[std::size_t(j)];
        const int p = rig.joints[std::size_t(j)].parent;
        // Default: keep the nearest mapped ancestor's alignment.
        Quat inherited = Quat::Identity();
        for (int a = p; a >= 0; a = rig.joints[std::size_t(a)].parent)
            if (map[std::size_t(a)] >= 0) {
                inherited = align[std::size_t(a)];
                break;
            }
        if (mj < 0) {
            align[std::size_t(j)] = inherited;
            continue;
        }
        std::vector<Vec3> a, b;
        // Nearest mapped descendant along each child branch.
        std::vector<int> stack = rt.children(j);
        while (!stack.empty()) {
            const int c = stack.back();
            stack.pop_back();
            const int mc = map[std::size_t(c)];
            if (mc >= 0) {
                const Vec3 da = rpos[std::size_t(c)] - rpos[std::size_t(j)];
                const Vec3 db = C * (mrest_p[std::size_t(mc)] - mrest_p[std::size_t(mj)]);
                if (mc != mj && mt.is_ancestor(mj, mc) && da.norm() > 1e-12 && db.norm() > 1e-12) {
                    a.push_back(da.normalized());
                    b.push_back(db.normalized());
                }
                continue;
            }
            for (int g : rt.children(c)) stack.push_back(g);
        }
        if (a.empty()) {
            const auto rc = rt.children(j);
            const auto mc = mt.children(mj);
            if (rc.size() == 1 && mc.size() == 1) {
                const Vec3 da = rpos[std::size_t(rc[0])] - rpos[std::size_t(j)];
                const Vec3 db = C * (mrest_p[std::size_t(mc[0])] - mrest_p[std::size_t(mj)]);
                if (da.norm() > 1e-12 && db.norm() > 1e-12) {
                    a.push_back(da.normalized());
                    b.push_back(db.normalized());
                }
            }
        }
        align[std::size_t(j)] = a.empty() ? inherited : Quat(fit_rotation(a, b)).normalized();
    }

    // --- scale: leg length ratio (hips height above the lowest joint as fallback) ----
    auto chain_length = [&](const std::vector<Vec3>& pos, const std::vector<int>& js) {
        double len = 0;
        for (std::size_t i = 1; i < js.size(); ++i)
            len += (pos[std::size_t(js[i])] - pos[std::size_t(js[i - 1])]).norm();
        return len;
    };
    double rig_leg = 0, mot_leg = 0;
    int legs = 0;
    for (const char* s : {"left", "right"}) {
        const int a = mapped_role((std::string(s) + "UpperLeg").c_str()),
                  b = mapped_role((std::string(s) + "LowerLeg").c_str()),
                  c = mapped_role((std::string(s) + "Foot").c_str());
        if (a < 0 || b < 0 || c < 0) continue;
        rig_leg += chain_length(rpos, {a, b, c});
        mot_leg += chain_length(mrest_p, {map[std::size_t(a)], map[std::size_t(b)], map[std::size_t(c)]});
        ++legs;
    }
    double rig_ground = rpos[0].y();
    for (const Vec3& p : rpos) rig_ground = std::min(rig_ground, p.y());
    double scale = 0;
    if (legs > 0 && mot_leg > 1e-12) scale = rig_leg / mot_leg;
    if (!(scale > 0)) {
        double mlow = 0;
        for (const Vec3& p : mrest_p) mlow = std::min(mlow, (C * (p - mrest_p[std::size_t(m_hips)])).y());
        const double rh = rpos[std::size_t(rig_hips)].y() - rig_ground;
        scale = (mlow < -1e-12 && rh > 0) ? rh / -mlow : 1.0;
    }

    // Capture ground: the lowest joint over the clip (feet touch it at some time).
    double mground = std::numeric_limits<double>::infinity();
    for (std::size_t f = 0; f < nf; ++f) {
        motion.world_pose(long(f), wr, wp);
        for (const Vec3& p : wp) mground = std::min(mground, (C * p).y());
    }

    // --- frames ------------------------------------------------------------------------
    AnimationClip clip;
    clip.name = options.name.empty() ? motion.name : options.name;
    clip.times.resize(nf);
    clip.rotations.assign(nf, std::vector<Quat>(std::size_t(nr), Quat::Identity()));
    clip.translations.assign(nf, std::vector<Vec3>(std::size_t(nr)));
    std::vector<Quat> mrest_inv(static_cast<std::size_t>(nm));
    for (int m = 0; m < nm; ++m) mrest_inv[std::size_t(m)] = mrest_r[std::size_t(m)].conjugate();
    Vec3 hips0 = Vec3::Zero();
    std::vector<Quat> G(static_cast<std::size_t>(nr));
    for (std::size_t f = 0; f < nf; ++f) {
        clip.times[f] = double(f) * motion.frame_time;
        motion.world_pose(long(f), wr, wp);
        for (int j = 0; j < nr; ++j) {
            const int p = rig.joints[std::size_t(j)].parent;
            const int mj = map[std::size_t(j)];
            if (mj >= 0) {
                // World delta of the motion joint from its rest pose, in canonical axes,
                // applied on top of the rest alignment.
                const Quat delta = Cq * (wr[std::size_t(mj)] * mrest_inv[std::size_t(mj)]) * Cq.conjugate();
                G[std::size_t(j)] = (delta * align[std::size_t(j)]).normalized();
            } else {
                G[std::size_t(j)] = p >= 0 ? G[std::size_t(p)] : Quat::Identity();
            }
            clip.rotations[f][std::size_t(j)] =
                (p >= 0 ? Quat(G[std::size_t(p)].conjugate() * G[std::size_t(j)]) : G[std::size_t(j)]).normalized();
            clip.translations[f][std::size_t(j)] =
                p >= 0 ? Vec3(rpos[std::size_t(j)] - rpos[std::size_t(p)]) : rpos[std::size_t(j)];
        }
        if (options.root_motion) {
            const Vec3 h = C * wp[std::size_t(m_hips)];
            if (f == 0) hips0 = h;
            const Vec3& rest = rpos[std::size_t(rig_hips)];
            const Vec3 target(rest.x() + scale * (h.x() - hips0.x()), rig_ground + scale * (h.y() - mground),
                              rest.z() + scale * (h.z() - hips0.z()));
            // Move the root so that the hips land on the target (joints between the
            // root and the hips are unmapped here or rotate about the hips' ancestors).
            Vec3 hips_now = clip.translations[f][0];
            {
                // World position of the rig hips with the root at its rest position.
                std::vector<int> chain;
                for (int a = rig_hips; a >= 0; a = rig.joints[std::size_t(a)].parent) chain.push_back(a);
                Quat R = Quat::Identity();
                Vec3 P = Vec3::Zero();
                for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
                    P = P + R * clip.translations[f][std::size_t(*it)];
                    R = R * clip.rotations[f][std::size_t(*it)];
                }
                hips_now = P;
            }
            clip.translations[f][0] += target - hips_now;
        }
    }
    return clip;
}

AnimationClip retarget_to_rig(const MotionClip& motion, const Rig& rig, const RetargetOptions& options,
                              RetargetReport* report) {
    Skeleton canonical = rig.skeleton;
    for (Joint& j : canonical.joints) j.position = rig.frame.rotation * j.position;
    return retarget(motion, canonical, options, report);
}

} // namespace autorig
