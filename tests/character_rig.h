#pragma once
// Test helper: a complete Rig from an artist-rigged character of the shared data
// (NAME.obj + NAME.joints.json + NAME.weights.json), without the rigging pipeline.
#include "autorig/core/rig.h"
#include "autorig/embed/templates.h"
#include "autorig/io/mesh_io.h"

#include <nlohmann/json.hpp>

#include <fstream>
#include <map>
#include <stdexcept>
#include <string>

namespace autorig_test {

inline nlohmann::json read_json(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot open " + path);
    return nlohmann::json::parse(in);
}

/// The artist rig of DATA_DIR/characters/NAME. When `template_names` is set, joints that
/// NAME.map.json assigns to a template role are renamed to that role (hips, spine, ...),
/// so that motions retarget onto the artist skeleton.
inline autorig::Rig character_rig(const std::string& data_dir, const std::string& name, bool template_names = false) {
    using namespace autorig;
    const std::string base = data_dir + "/characters/" + name;
    Rig rig;
    rig.mesh = load_mesh(base + ".obj");
    const auto joints = read_json(base + ".joints.json");
    std::map<std::string, std::string> rename;
    if (template_names) {
        const auto map = read_json(base + ".map.json");
        for (const auto& [role, artist] : map["joints"].items())
            if (artist.is_string()) rename[artist.get<std::string>()] = role;
    }
    rig.skeleton.name = name;
    rig.skeleton.space = SkeletonSpace::Mesh;
    for (const auto& j : joints["joints"]) {
        Joint jt;
        jt.name = j["name"].get<std::string>();
        if (auto it = rename.find(jt.name); it != rename.end()) jt.name = it->second;
        jt.parent = j["parent"].get<int>();
        for (int c = 0; c < 3; ++c) jt.position[c] = j["position"][c].get<double>();
        rig.skeleton.joints.push_back(jt);
    }
    const auto w = read_json(base + ".weights.json");
    std::vector<Eigen::Triplet<double>> trips;
    const auto& verts = w["vertices"];
    for (std::size_t v = 0; v < verts.size(); ++v)
        for (const auto& e : verts[v]) trips.emplace_back(int(v), e[0].get<int>(), e[1].get<double>());
    rig.weights.resize(rig.mesh.V.rows(), Eigen::Index(rig.skeleton.joints.size()));
    rig.weights.setFromTriplets(trips.begin(), trips.end());
    rig.weights.makeCompressed();
    return rig;
}

/// Appends a square floor of half-width `half` just under the lowest vertex of a +Y-up
/// rig, flagged as its ground (Rig::ground) and weighted 1 to the root joint, as the
/// pipeline leaves a ground piece it has set aside.
inline void add_ground_quad(autorig::Rig& rig, double half) {
    using namespace autorig;
    const Eigen::Index n = rig.mesh.V.rows(), nf = rig.mesh.F.rows();
    const double y = rig.mesh.V.col(1).minCoeff() - 0.002;
    rig.mesh.V.conservativeResize(n + 4, 3);
    rig.mesh.V.bottomRows(4) << -half, y, -half, half, y, -half, half, y, half, -half, y, half;
    rig.mesh.F.conservativeResize(nf + 2, 3);
    rig.mesh.F.bottomRows(2) << int(n), int(n + 2), int(n + 1), int(n), int(n + 3), int(n + 2);
    rig.mesh.N.resize(0, 3);
    rig.ground.assign(std::size_t(n + 4), 0);
    std::vector<Eigen::Triplet<double>> t;
    for (Eigen::Index v = 0; v < n; ++v)
        for (Weights::InnerIterator it(rig.weights, v); it; ++it) t.emplace_back(int(v), int(it.col()), it.value());
    for (Eigen::Index v = n; v < n + 4; ++v) {
        rig.ground[std::size_t(v)] = 1;
        t.emplace_back(int(v), 0, 1.0);
    }
    rig.weights.resize(n + 4, rig.weights.cols());
    rig.weights.setFromTriplets(t.begin(), t.end());
}

/// The four artist-rigged characters.
inline const std::vector<std::string>& character_names() {
    static const std::vector<std::string> names{"cesiumman", "brainstem", "riggedfigure", "fox"};
    return names;
}

} // namespace autorig_test
