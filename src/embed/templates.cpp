#include "autorig/embed/templates.h"

#include "autorig/core/errors.h"
#include "autorig/core/skeleton.h"
#include "autorig/io/skeleton_io.h"

#include <filesystem>
#include <system_error>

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
// close to the artist skeletons of the shared characters and Pinocchio's templates.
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
    // The skull base (engines' humanoid "Head"), about chin height: artists put it a little
    // lower than anatomy does, and lower still puts the neck in the head's part.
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
    auto at = [x](Vec3 p) {
        p.x() = x;
        return p;
    };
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
    // Leg heights tuned on the training quadrupeds' artist rigs, which put the foot at the hock
    // of a digitigrade build and at the ground under hoofs and paws, the hip at the back's top
    // or under the body: between the two conventions, nearer the ground-level one.
    four_legs(b, 0.09, {0, 0.56, -0.38}, {0, 0.36, -0.34}, {0, 0.08, -0.47}, {0, 0.0, -0.42}, {0, 0.55, 0.23},
              {0, 0.27, 0.22}, {0, 0.05, 0.23}, {0, 0.0, 0.28});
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

namespace {

std::string template_list() {
    std::string list;
    for (const std::string& n : template_names()) list += (list.empty() ? "" : ", ") + n;
    return list;
}

} // namespace

Skeleton template_skeleton(const std::string& name) {
    if (name == "human") return human();
    if (name == "quadruped") return quadruped();
    if (name == "horse") return horse();
    if (name == "centaur") return centaur();
    throw InputError("unknown skeleton template '" + name + "' (templates: " + template_list() + ")");
}

Skeleton skeleton_from_argument(const std::string& name_or_path) {
    for (const std::string& n : template_names())
        if (n == name_or_path) return template_skeleton(n);
    // A bare word that names no file is a mistyped template name ("biped"), not a missing file.
    std::error_code ec;
    if (name_or_path.find_first_of("./\\") == std::string::npos && !std::filesystem::exists(name_or_path, ec))
        throw InputError("'" + name_or_path + "': no such skeleton template or file (templates: " + template_list() +
                         ")");
    Skeleton sk = load_skeleton(name_or_path);
    if (static_cast<int>(sk.joints.size()) > kMaxTemplateJoints)
        throw InputError(name_or_path + ": " + std::to_string(sk.joints.size()) + " joints, more than the " +
                         std::to_string(kMaxTemplateJoints) +
                         " a template to embed may have (joints already placed can be skinned with --joints)");
    return sk;
}

} // namespace autorig
