#include "autorig/embed/joint_names.h"

#include "autorig/core/errors.h"

#include <array>
#include <map>

namespace autorig {

namespace {

// One row per human template joint: its Mixamo, Unity Humanoid and VRM names. The
// template's chest carries the arms; Unity's Chest and Mixamo's Spine1 are the bone
// above the spine, so that an engine's avatar finds the same chain.
struct Row {
    const char* joint;
    const char* mixamo;
    const char* unity;
    const char* vrm;
};

const Row kRows[] = {
    {"hips", "mixamorig:Hips", "Hips", "hips"},
    {"spine", "mixamorig:Spine", "Spine", "spine"},
    {"chest", "mixamorig:Spine1", "Chest", "chest"},
    {"head", "mixamorig:Head", "Head", "head"},
    {"headTop", "mixamorig:HeadTop_End", "", ""},
    {"leftUpperLeg", "mixamorig:LeftUpLeg", "LeftUpperLeg", "leftUpperLeg"},
    {"leftLowerLeg", "mixamorig:LeftLeg", "LeftLowerLeg", "leftLowerLeg"},
    {"leftFoot", "mixamorig:LeftFoot", "LeftFoot", "leftFoot"},
    {"leftToes", "mixamorig:LeftToeBase", "LeftToes", "leftToes"},
    {"leftToesTip", "mixamorig:LeftToe_End", "", ""},
    {"rightUpperLeg", "mixamorig:RightUpLeg", "RightUpperLeg", "rightUpperLeg"},
    {"rightLowerLeg", "mixamorig:RightLeg", "RightLowerLeg", "rightLowerLeg"},
    {"rightFoot", "mixamorig:RightFoot", "RightFoot", "rightFoot"},
    {"rightToes", "mixamorig:RightToeBase", "RightToes", "rightToes"},
    {"rightToesTip", "mixamorig:RightToe_End", "", ""},
    {"leftUpperArm", "mixamorig:LeftArm", "LeftUpperArm", "leftUpperArm"},
    {"leftLowerArm", "mixamorig:LeftForeArm", "LeftLowerArm", "leftLowerArm"},
    {"leftHand", "mixamorig:LeftHand", "LeftHand", "leftHand"},
    {"leftHandTip", "", "", ""},
    {"rightUpperArm", "mixamorig:RightArm", "RightUpperArm", "rightUpperArm"},
    {"rightLowerArm", "mixamorig:RightForeArm", "RightLowerArm", "rightLowerArm"},
    {"rightHand", "mixamorig:RightHand", "RightHand", "rightHand"},
    {"rightHandTip", "", "", ""},
};

} // namespace

const std::vector<std::string>& joint_name_conventions() {
    static const std::vector<std::string> names{"mixamo", "unity", "vrm"};
    return names;
}

std::string convention_name(const std::string& convention, const std::string& joint) {
    int column = -1;
    for (std::size_t i = 0; i < joint_name_conventions().size(); ++i)
        if (joint_name_conventions()[i] == convention) column = int(i);
    if (column < 0) throw InputError("--names " + convention + ": not a naming convention (mixamo, unity or vrm)");
    for (const Row& r : kRows)
        if (joint == r.joint) return column == 0 ? r.mixamo : column == 1 ? r.unity : r.vrm;
    return "";
}

std::vector<std::string> rename_joints(Skeleton& skeleton, const std::string& convention) {
    (void)convention_name(convention, ""); // an unknown convention throws before any change
    std::vector<std::string> kept;
    for (Joint& j : skeleton.joints) {
        const std::string to = convention_name(convention, j.name);
        if (to.empty())
            kept.push_back(j.name);
        else
            j.name = to;
    }
    return kept;
}

} // namespace autorig
