// Pinocchio's skeleton.out / attachment.out (its demo program's output formats).
#include "autorig/io/pinocchio_export.h"

#include "autorig/core/errors.h"
#include "autorig/core/file_util.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <sstream>

namespace autorig {

namespace {

std::string format_number(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.9g", v);
    return buf;
}

double segment_distance(const Vec3& p, const Vec3& a, const Vec3& b) {
    const Vec3 ab = b - a;
    const double len2 = ab.squaredNorm();
    const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    return (p - (a + t * ab)).norm();
}

} // namespace

void save_pinocchio_skeleton(const std::string& path, const Rig& rig) {
    std::ostringstream os;
    for (std::size_t j = 0; j < rig.skeleton.joints.size(); ++j) {
        const Joint& jt = rig.skeleton.joints[j];
        os << j << ' ' << format_number(jt.position.x()) << ' ' << format_number(jt.position.y()) << ' '
           << format_number(jt.position.z()) << ' ' << jt.parent << '\n';
    }
    write_file_atomically(path, os.str());
}

void save_pinocchio_attachment(const std::string& path, const Rig& rig) {
    const auto& joints = rig.skeleton.joints;
    const int nj = int(joints.size());
    const Eigen::Index nv = rig.mesh.V.rows();
    if (nj < 2) throw RigError(path + ": Pinocchio's attachment needs at least two joints");
    if (rig.weights.rows() != nv || rig.weights.cols() != nj)
        throw RigError(path + ": weights do not match the mesh and skeleton");
    std::vector<std::vector<int>> children(static_cast<std::size_t>(nj));
    for (int j = 1; j < nj; ++j) {
        const int p = joints[std::size_t(j)].parent;
        if (p < 0 || p >= j) throw RigError(path + ": skeleton joints must be parents first with one root");
        children[std::size_t(p)].push_back(j);
    }
    std::ostringstream os;
    std::vector<double> bone(static_cast<std::size_t>(nj - 1));
    for (Eigen::Index v = 0; v < nv; ++v) {
        std::fill(bone.begin(), bone.end(), 0.0);
        const Vec3 p = rig.mesh.V.row(v);
        for (Weights::InnerIterator it(rig.weights, v); it; ++it) {
            const int j = int(it.col());
            const auto& ch = children[std::size_t(j)];
            int target = -1;
            if (ch.size() == 1) {
                target = ch[0];
            } else if (ch.size() > 1) {
                double best = std::numeric_limits<double>::infinity();
                for (int c : ch) {
                    const double d =
                        segment_distance(p, joints[std::size_t(j)].position, joints[std::size_t(c)].position);
                    if (d < best) {
                        best = d;
                        target = c;
                    }
                }
            } else if (j > 0) {
                target = j; // a weighted chain end: the bone leading to it
            }
            if (target > 0) bone[std::size_t(target - 1)] += it.value();
        }
        for (double w : bone) {
            const double d = std::floor(0.5 + w * 10000.) / 10000.; // Pinocchio's rounding
            os << format_number(d) << ' ';
        }
        os << '\n';
    }
    write_file_atomically(path, os.str());
}

void save_pinocchio(const std::string& dir, const Rig& rig) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw OutputError(dir + ": cannot create folder: " + ec.message());
    save_pinocchio_skeleton((std::filesystem::path(dir) / "skeleton.out").string(), rig);
    save_pinocchio_attachment((std::filesystem::path(dir) / "attachment.out").string(), rig);
}

} // namespace autorig
