#include "autorig/eval.h"

#include "autorig/bvh.h"
#include "autorig/errors.h"
#include "autorig/file_util.h"
#include "autorig/mesh_io.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace autorig {

namespace {

using nlohmann::json;

json read_json(const std::string& path) {
    const std::string text = read_file(path, std::size_t(1) << 30);
    try {
        return json::parse(text);
    } catch (const json::exception& e) {
        throw InputError(path + ": invalid JSON (" + std::string(e.what()) + ")");
    }
}

Vec3 read_vec3(const json& j, const std::string& path, const std::string& what) {
    if (!j.is_array() || j.size() != 3) throw InputError(path + ": " + what + " is not an array of 3 numbers");
    Vec3 v;
    for (int k = 0; k < 3; ++k) {
        if (!j[k].is_number()) throw InputError(path + ": " + what + " is not an array of 3 numbers");
        v[k] = j[k].get<double>();
    }
    if (!v.allFinite()) throw InputError(path + ": " + what + " is not finite");
    return v;
}

// Depth of every joint (root 0). Joints are parents first.
std::vector<int> depths(const Skeleton& s) {
    std::vector<int> d(s.joints.size(), 0);
    for (std::size_t j = 0; j < s.joints.size(); ++j)
        if (s.joints[j].parent >= 0) d[j] = d[static_cast<std::size_t>(s.joints[j].parent)] + 1;
    return d;
}

// Part of the shallowest mapped artist joint: where joints above every mapped joint go.
int root_part(const Reference& ref) {
    const std::vector<int> d = depths(ref.skeleton);
    int best = -1, best_depth = std::numeric_limits<int>::max(), part = 0;
    for (const auto& [tmpl, artist] : ref.joint_map) {
        if (artist.empty()) continue;
        const int a = ref.skeleton.find(artist);
        if (a >= 0 && d[static_cast<std::size_t>(a)] < best_depth) {
            best_depth = d[static_cast<std::size_t>(a)];
            best = part;
        }
        ++part;
    }
    return std::max(best, 0);
}

// Per-vertex area: one third of the area of the triangles around it.
std::vector<double> vertex_areas(const Mesh& mesh) {
    std::vector<double> area(static_cast<std::size_t>(mesh.V.rows()), 0.0);
    for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
        const Vec3 a = mesh.V.row(mesh.F(f, 0)).transpose(), b = mesh.V.row(mesh.F(f, 1)).transpose(),
                   c = mesh.V.row(mesh.F(f, 2)).transpose();
        const double third = (b - a).cross(c - a).norm() / 6.0;
        for (int k = 0; k < 3; ++k) area[static_cast<std::size_t>(mesh.F(f, k))] += third;
    }
    return area;
}

// Per-part sums of one weight row; returns the total.
double part_row(const Weights& W, Eigen::Index row, const std::vector<int>& part_of, std::vector<double>& out) {
    std::fill(out.begin(), out.end(), 0.0);
    double total = 0.0;
    for (Weights::InnerIterator it(W, row); it; ++it) {
        const int p = part_of[static_cast<std::size_t>(it.col())];
        if (p < 0 || !(it.value() > 0.0)) continue;
        out[static_cast<std::size_t>(p)] += it.value();
        total += it.value();
    }
    return total;
}

int argmax(const std::vector<double>& v) {
    int best = 0;
    for (std::size_t i = 1; i < v.size(); ++i)
        if (v[i] > v[static_cast<std::size_t>(best)]) best = static_cast<int>(i);
    return best;
}

} // namespace

int Reference::artist_joint(const std::string& template_joint) const {
    for (const auto& [tmpl, artist] : joint_map)
        if (tmpl == template_joint) return artist.empty() ? -1 : skeleton.find(artist);
    return -1;
}

Reference load_reference(const std::string& dir_and_name) {
    Reference ref;
    {
        const std::size_t slash = dir_and_name.find_last_of("/\\");
        ref.name = slash == std::string::npos ? dir_and_name : dir_and_name.substr(slash + 1);
    }
    const std::string obj = dir_and_name + ".obj", joints_path = dir_and_name + ".joints.json",
                      weights_path = dir_and_name + ".weights.json", map_path = dir_and_name + ".map.json";
    ref.mesh = load_mesh(obj);

    // Joints: name, parent index, position, bind_matrix (column-major 4x4).
    const json jj = read_json(joints_path);
    if (!jj.is_object() || !jj.contains("joints") || !jj["joints"].is_array() || jj["joints"].empty())
        throw InputError(joints_path + ": no \"joints\" array");
    ref.skeleton.name = jj.value("name", ref.name);
    ref.skeleton.space = SkeletonSpace::Mesh;
    for (std::size_t i = 0; i < jj["joints"].size(); ++i) {
        const json& e = jj["joints"][i];
        const std::string where = "joint " + std::to_string(i);
        if (!e.is_object() || !e.contains("name") || !e["name"].is_string())
            throw InputError(joints_path + ": " + where + " has no name");
        Joint joint;
        joint.name = e["name"].get<std::string>();
        joint.parent = e.contains("parent") && e["parent"].is_number_integer() ? e["parent"].get<int>() : -1;
        if (joint.parent >= static_cast<int>(i) || (joint.parent < 0 && i != 0) || joint.parent < -1)
            throw InputError(joints_path + ": " + where + " ('" + joint.name +
                             "') has a parent that does not come before it");
        if (!e.contains("position")) throw InputError(joints_path + ": " + where + " has no position");
        joint.position = read_vec3(e["position"], joints_path, where + " position");
        Eigen::Matrix4d bind = Eigen::Matrix4d::Identity();
        bind.col(3).head<3>() = joint.position;
        if (e.contains("bind_matrix")) {
            const json& m = e["bind_matrix"];
            if (!m.is_array() || m.size() != 16) throw InputError(joints_path + ": " + where + " bind_matrix is not 16 numbers");
            for (int k = 0; k < 16; ++k) bind(k % 4, k / 4) = m[static_cast<std::size_t>(k)].get<double>();
        }
        ref.bind_matrices.push_back(bind);
        ref.skeleton.joints.push_back(joint);
    }
    // Artist joints are never tips: a leaf joint (a finger root, say) may own skin.

    // Weights: joint_names, and per OBJ vertex a list of [joint index, weight].
    const json jw = read_json(weights_path);
    if (!jw.is_object() || !jw.contains("joint_names") || !jw.contains("vertices") || !jw["vertices"].is_array())
        throw InputError(weights_path + ": expected \"joint_names\" and \"vertices\"");
    std::vector<int> column;
    for (const json& n : jw["joint_names"]) {
        const int j = n.is_string() ? ref.skeleton.find(n.get<std::string>()) : -1;
        if (j < 0) throw InputError(weights_path + ": joint name " + n.dump() + " is not in " + joints_path);
        column.push_back(j);
    }
    const json& rows = jw["vertices"];
    if (static_cast<Eigen::Index>(rows.size()) != ref.mesh.V.rows())
        throw InputError(weights_path + ": " + std::to_string(rows.size()) + " weight rows for " +
                         std::to_string(ref.mesh.V.rows()) + " vertices in " + obj);
    std::vector<Eigen::Triplet<double>> t;
    for (std::size_t v = 0; v < rows.size(); ++v) {
        if (!rows[v].is_array()) throw InputError(weights_path + ": vertex " + std::to_string(v) + " is not a list");
        for (const json& p : rows[v]) {
            if (!p.is_array() || p.size() != 2 || !p[0].is_number_integer() || !p[1].is_number())
                throw InputError(weights_path + ": vertex " + std::to_string(v) + " has an entry that is not [joint, weight]");
            const int k = p[0].get<int>();
            if (k < 0 || k >= static_cast<int>(column.size()))
                throw InputError(weights_path + ": vertex " + std::to_string(v) + " names joint " + std::to_string(k) +
                                 " of " + std::to_string(column.size()));
            const double w = p[1].get<double>();
            if (!std::isfinite(w) || w < 0.0)
                throw InputError(weights_path + ": vertex " + std::to_string(v) + " has a negative or non-finite weight");
            if (w > 0.0) t.emplace_back(static_cast<int>(v), column[static_cast<std::size_t>(k)], w);
        }
    }
    ref.weights.resize(ref.mesh.V.rows(), static_cast<Eigen::Index>(ref.skeleton.joints.size()));
    ref.weights.setFromTriplets(t.begin(), t.end());
    ref.weights.makeCompressed();

    // Map: template joint -> artist joint or null.
    // ordered_json keeps the file's order of template joints.
    nlohmann::ordered_json jm;
    try {
        jm = nlohmann::ordered_json::parse(read_file(map_path, std::size_t(1) << 30));
    } catch (const json::exception& e) {
        throw InputError(map_path + ": invalid JSON (" + std::string(e.what()) + ")");
    }
    if (!jm.is_object() || !jm.contains("joints") || !jm["joints"].is_object())
        throw InputError(map_path + ": no \"joints\" object");
    ref.template_name = jm.value("template", std::string());
    for (const auto& [key, value] : jm["joints"].items()) {
        std::string artist;
        if (value.is_string()) {
            artist = value.get<std::string>();
            if (ref.skeleton.find(artist) < 0)
                throw InputError(map_path + ": '" + key + "' maps to '" + artist + "', which is not in " + joints_path);
        } else if (!value.is_null()) {
            throw InputError(map_path + ": '" + key + "' maps to neither a joint name nor null");
        }
        ref.joint_map.emplace_back(key, artist);
    }
    if (reference_parts(ref).empty()) throw InputError(map_path + ": maps no template joint to an artist joint");
    return ref;
}

std::vector<std::string> reference_parts(const Reference& reference) {
    std::vector<std::string> parts;
    for (const auto& [tmpl, artist] : reference.joint_map)
        if (!artist.empty()) parts.push_back(tmpl);
    return parts;
}

std::vector<int> artist_joint_parts(const Reference& ref) {
    std::map<int, int> part_of_joint; // artist joint -> part
    int part = 0;
    for (const auto& [tmpl, artist] : ref.joint_map) {
        if (artist.empty()) continue;
        part_of_joint.emplace(ref.skeleton.find(artist), part);
        ++part;
    }
    const int fallback = root_part(ref);
    std::vector<int> out(ref.skeleton.joints.size(), fallback);
    for (std::size_t j = 0; j < out.size(); ++j) {
        for (int a = static_cast<int>(j); a >= 0; a = ref.skeleton.joints[static_cast<std::size_t>(a)].parent) {
            auto it = part_of_joint.find(a);
            if (it != part_of_joint.end()) {
                out[j] = it->second;
                break;
            }
        }
    }
    return out;
}

std::vector<int> rig_joint_parts(const Skeleton& rig, const Reference& ref) {
    std::map<std::string, int> part_of_name;
    int part = 0;
    for (const auto& [tmpl, artist] : ref.joint_map) {
        if (artist.empty()) continue;
        part_of_name.emplace(tmpl, part);
        ++part;
    }
    const int fallback = root_part(ref);
    std::vector<int> out(rig.joints.size(), fallback);
    for (std::size_t j = 0; j < out.size(); ++j) {
        int a = static_cast<int>(j);
        if (rig.joints[j].tip) a = rig.joints[j].parent;
        for (; a >= 0; a = rig.joints[static_cast<std::size_t>(a)].parent) {
            auto it = part_of_name.find(rig.joints[static_cast<std::size_t>(a)].name);
            if (it != part_of_name.end()) {
                out[j] = it->second;
                break;
            }
        }
    }
    return out;
}

PartMetrics part_metrics(const Skeleton& rig, const Weights& rig_weights, const Reference& ref) {
    const Eigen::Index nv = ref.mesh.V.rows();
    if (rig_weights.rows() != nv)
        throw InputError("eval " + ref.name + ": the rig has " + std::to_string(rig_weights.rows()) +
                         " weight rows for " + std::to_string(nv) + " reference vertices");
    if (rig_weights.cols() != static_cast<Eigen::Index>(rig.joints.size()))
        throw InputError("eval " + ref.name + ": the rig has " + std::to_string(rig_weights.cols()) +
                         " weight columns for " + std::to_string(rig.joints.size()) + " joints");
    const std::vector<int> artist_part = artist_joint_parts(ref);
    const std::vector<int> rig_part = rig_joint_parts(rig, ref);
    const int np = static_cast<int>(reference_parts(ref).size());
    const std::vector<double> area = vertex_areas(ref.mesh);

    PartMetrics m;
    m.parts = np;
    std::vector<double> pa(static_cast<std::size_t>(np)), pr(static_cast<std::size_t>(np));
    double total = 0.0, agree = 0.0, l1 = 0.0;
    for (Eigen::Index v = 0; v < nv; ++v) {
        const double a = area[static_cast<std::size_t>(v)];
        if (!(a > 0.0)) continue;
        const double sa = part_row(ref.weights, v, artist_part, pa);
        if (!(sa > 0.0)) continue;
        const double sr = part_row(rig_weights, v, rig_part, pr);
        total += a;
        double d = 0.0;
        for (int p = 0; p < np; ++p)
            d += std::abs((sr > 0.0 ? pr[static_cast<std::size_t>(p)] / sr : 0.0) - pa[static_cast<std::size_t>(p)] / sa);
        l1 += a * d;
        if (sr > 0.0 && argmax(pr) == argmax(pa)) agree += a;
    }
    if (total > 0.0) {
        m.agreement = agree / total;
        m.l1 = l1 / total;
    }
    return m;
}

Skeleton template_on_reference(const Reference& ref, const Skeleton& tmpl) {
    Skeleton s = tmpl;
    s.space = SkeletonSpace::Mesh;
    const std::size_t n = s.joints.size();
    std::vector<int> artist(n, -1);
    std::vector<bool> known(n, false);
    for (std::size_t j = 0; j < n; ++j) {
        artist[j] = ref.artist_joint(s.joints[j].name);
        if (artist[j] >= 0) {
            s.joints[j].position = ref.skeleton.joints[static_cast<std::size_t>(artist[j])].position;
            known[j] = true;
        }
    }
    auto parent_of = [&](std::size_t j) { return s.joints[j].parent; };
    // Unmapped joints that own skin (parents first, so a parent is always placed).
    for (std::size_t j = 0; j < n; ++j) {
        if (known[j] || s.joints[j].tip) continue;
        const int p = parent_of(j);
        if (p < 0) { // an unmapped root: the mean of its mapped children, if any
            Vec3 sum = Vec3::Zero();
            int count = 0;
            for (int c : s.children(static_cast<int>(j)))
                if (known[static_cast<std::size_t>(c)]) sum += s.joints[static_cast<std::size_t>(c)].position, ++count;
            if (count > 0) s.joints[j].position = sum / count;
            known[j] = true;
            continue;
        }
        const Vec3 pp = s.joints[static_cast<std::size_t>(p)].position;
        int child = -1;
        for (int c : s.children(static_cast<int>(j)))
            if (known[static_cast<std::size_t>(c)] && !s.joints[static_cast<std::size_t>(c)].tip) {
                child = c;
                break;
            }
        if (child >= 0) {
            s.joints[j].position = 0.5 * (pp + s.joints[static_cast<std::size_t>(child)].position);
        } else {
            const int g = parent_of(static_cast<std::size_t>(p));
            s.joints[j].position = g >= 0 ? Vec3(2.0 * pp - s.joints[static_cast<std::size_t>(g)].position) : pp;
        }
        known[j] = true;
    }
    // Tips: continue the artist chain (or the parent bone) to just inside the surface.
    const TriangleBVH bvh(ref.mesh.V, ref.mesh.F);
    std::vector<std::vector<int>> artist_children(ref.skeleton.joints.size());
    for (std::size_t a = 0; a < ref.skeleton.joints.size(); ++a)
        if (ref.skeleton.joints[a].parent >= 0)
            artist_children[static_cast<std::size_t>(ref.skeleton.joints[a].parent)].push_back(static_cast<int>(a));
    for (std::size_t j = 0; j < n; ++j) {
        if (!s.joints[j].tip || known[j]) continue;
        const int p = parent_of(j);
        if (p < 0) continue;
        const Vec3 pp = s.joints[static_cast<std::size_t>(p)].position;
        const int g = parent_of(static_cast<std::size_t>(p));
        Vec3 start = pp;
        Vec3 dir = g >= 0 ? Vec3(pp - s.joints[static_cast<std::size_t>(g)].position) : Vec3(0, 1, 0);
        // The artist joint of the parent, or of its nearest mapped ancestor.
        int a = -1;
        for (int q = p; q >= 0 && a < 0; q = parent_of(static_cast<std::size_t>(q))) a = artist[static_cast<std::size_t>(q)];
        if (a >= 0 && !artist_children[static_cast<std::size_t>(a)].empty()) {
            int node = a;
            while (artist_children[static_cast<std::size_t>(node)].size() == 1) node = artist_children[static_cast<std::size_t>(node)][0];
            const Vec3 np = ref.skeleton.joints[static_cast<std::size_t>(node)].position;
            const auto& kids = artist_children[static_cast<std::size_t>(node)];
            if (kids.empty()) {
                start = np;
                const int up = ref.skeleton.joints[static_cast<std::size_t>(node)].parent;
                dir = np - ref.skeleton.joints[static_cast<std::size_t>(up)].position;
            } else {
                Vec3 mean = Vec3::Zero();
                for (int k : kids) mean += ref.skeleton.joints[static_cast<std::size_t>(k)].position;
                mean /= static_cast<double>(kids.size());
                start = mean;
                dir = mean - np;
            }
        }
        if (!(dir.norm() > 0.0)) dir = Vec3(0, 1, 0);
        const Vec3 unit = dir.normalized();
        const double t = bvh.empty() ? -1.0 : bvh.ray_first_hit(start, unit, 0.0);
        s.joints[j].position = t > 0.0 ? Vec3(start + 0.95 * t * unit) : Vec3(start + 0.5 * dir);
        known[j] = true;
    }
    return s;
}

double part_agreement(const Skeleton& rig, const Weights& rig_weights, const Reference& reference) {
    return part_metrics(rig, rig_weights, reference).agreement;
}

} // namespace autorig
