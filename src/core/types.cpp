#include "autorig/core/types.h"

#include "autorig/core/errors.h"

#include <algorithm>
#include <cctype>

namespace autorig {

Vec3 axis_vector(Axis a) {
    switch (a) {
    case Axis::PosX:
        return {1, 0, 0};
    case Axis::NegX:
        return {-1, 0, 0};
    case Axis::PosY:
        return {0, 1, 0};
    case Axis::NegY:
        return {0, -1, 0};
    case Axis::PosZ:
        return {0, 0, 1};
    case Axis::NegZ:
        return {0, 0, -1};
    }
    return {0, 1, 0};
}

Axis parse_axis(const std::string& s) {
    std::string t;
    for (char c : s) t += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (t == "x" || t == "+x") return Axis::PosX;
    if (t == "-x") return Axis::NegX;
    if (t == "y" || t == "+y") return Axis::PosY;
    if (t == "-y") return Axis::NegY;
    if (t == "z" || t == "+z") return Axis::PosZ;
    if (t == "-z") return Axis::NegZ;
    throw InputError("invalid axis '" + s + "' (expected x, y, z, -x, -y or -z)");
}

std::string to_string(Axis a) {
    switch (a) {
    case Axis::PosX:
        return "+x";
    case Axis::NegX:
        return "-x";
    case Axis::PosY:
        return "+y";
    case Axis::NegY:
        return "-y";
    case Axis::PosZ:
        return "+z";
    case Axis::NegZ:
        return "-z";
    }
    return "+y";
}

int Skeleton::find(const std::string& joint_name) const {
    for (std::size_t i = 0; i < joints.size(); ++i)
        if (joints[i].name == joint_name) return static_cast<int>(i);
    return -1;
}

std::vector<int> Skeleton::children(int j) const {
    std::vector<int> out;
    for (std::size_t i = 0; i < joints.size(); ++i)
        if (joints[i].parent == j) out.push_back(static_cast<int>(i));
    return out;
}

} // namespace autorig
