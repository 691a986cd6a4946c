#include "autorig/tools/eval.h"

#include "autorig/core/bvh.h"
#include "autorig/core/errors.h"
#include "autorig/core/file_util.h"
#include "autorig/io/mesh_io.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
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
        throw InputError(json_error_message(path, e.what()));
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
            if (!m.is_array() || m.size() != 16)
                throw InputError(joints_path + ": " + where + " bind_matrix is not 16 numbers");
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
                throw InputError(weights_path + ": vertex " + std::to_string(v) +
                                 " has an entry that is not [joint, weight]");
            const int k = p[0].get<int>();
            if (k < 0 || k >= static_cast<int>(column.size()))
                throw InputError(weights_path + ": vertex " + std::to_string(v) + " names joint " + std::to_string(k) +
                                 " of " + std::to_string(column.size()));
            const double w = p[1].get<double>();
            if (!std::isfinite(w) || w < 0.0)
                throw InputError(weights_path + ": vertex " + std::to_string(v) +
                                 " has a negative or non-finite weight");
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
        throw InputError(json_error_message(map_path, e.what()));
    }
    if (!jm.is_object() || !jm.contains("joints") || !jm["joints"].is_object())
        throw InputError(map_path + ": no \"joints\" object");
    if (jm.contains("template") && !jm["template"].is_string())
        throw InputError(map_path + ": \"template\" is " + std::string(jm["template"].type_name()) + ", not a string");
    ref.template_name = jm.contains("template") ? jm["template"].get<std::string>() : std::string();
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

    // The height is measured along the character's up axis, which the folder's manifest
    // records per character; a reference without one is taken as +Y up (glTF's convention).
    const std::size_t slash = dir_and_name.find_last_of("/\\");
    const std::string manifest_path =
        (slash == std::string::npos ? std::string(".") : dir_and_name.substr(0, slash)) + "/manifest.json";
    std::error_code ec;
    if (std::filesystem::is_regular_file(manifest_path, ec)) {
        const json m = read_json(manifest_path);
        if (m.is_object() && m.contains("items") && m["items"].is_object() && m["items"].contains(ref.name)) {
            const json& item = m["items"][ref.name];
            if (item.is_object() && item.contains("up")) {
                if (!item["up"].is_string())
                    throw InputError(manifest_path + ": " + ref.name + ": \"up\" is not a string");
                try {
                    ref.up = parse_axis(item["up"].get<std::string>());
                } catch (const InputError& e) {
                    throw InputError(manifest_path + ": " + ref.name + ": " + e.what());
                }
            }
        }
    }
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
    m.part_area.assign(static_cast<std::size_t>(np), 0.0);
    m.part_agreement.assign(static_cast<std::size_t>(np), 0.0);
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
            d += std::abs((sr > 0.0 ? pr[static_cast<std::size_t>(p)] / sr : 0.0) -
                          pa[static_cast<std::size_t>(p)] / sa);
        l1 += a * d;
        const auto dominant = static_cast<std::size_t>(argmax(pa));
        m.part_area[dominant] += a;
        if (sr > 0.0 && argmax(pr) == argmax(pa)) {
            agree += a;
            m.part_agreement[dominant] += a;
        }
    }
    if (total > 0.0) {
        m.agreement = agree / total;
        m.l1 = l1 / total;
    }
    for (std::size_t p = 0; p < m.part_area.size(); ++p)
        m.part_agreement[p] = m.part_area[p] > 0.0 ? m.part_agreement[p] / m.part_area[p] : 0.0;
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
        for (int q = p; q >= 0 && a < 0; q = parent_of(static_cast<std::size_t>(q)))
            a = artist[static_cast<std::size_t>(q)];
        if (a >= 0 && !artist_children[static_cast<std::size_t>(a)].empty()) {
            int node = a;
            while (artist_children[static_cast<std::size_t>(node)].size() == 1)
                node = artist_children[static_cast<std::size_t>(node)][0];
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

double reference_height(const Reference& reference) {
    if (reference.mesh.V.rows() == 0) return 0.0;
    const Eigen::VectorXd h = reference.mesh.V * axis_vector(reference.up);
    return h.maxCoeff() - h.minCoeff();
}

namespace {

double segment_distance(const Vec3& p, const Vec3& a, const Vec3& b) {
    const Vec3 ab = b - a;
    const double len2 = ab.squaredNorm();
    const double t = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    return (a + t * ab - p).norm();
}

// Mean over the rows of A of the distance to the nearest row of B.
double one_way(const Points& A, const Points& B) {
    double sum = 0.0;
    for (Eigen::Index i = 0; i < A.rows(); ++i) {
        double best = std::numeric_limits<double>::infinity();
        for (Eigen::Index k = 0; k < B.rows(); ++k) best = std::min(best, (A.row(i) - B.row(k)).norm());
        sum += best;
    }
    return sum / static_cast<double>(A.rows());
}

// Mean over the joints of a of the distance to the nearest segment of b.
double joints_to_bones(const Skeleton& a, const std::vector<std::pair<Vec3, Vec3>>& bones) {
    double sum = 0.0;
    for (const Joint& j : a.joints) {
        double best = std::numeric_limits<double>::infinity();
        for (const auto& [p, q] : bones) best = std::min(best, segment_distance(j.position, p, q));
        sum += best;
    }
    return sum / static_cast<double>(a.joints.size());
}

Points joint_points(const Skeleton& s) {
    Points P(static_cast<Eigen::Index>(s.joints.size()), 3);
    for (std::size_t j = 0; j < s.joints.size(); ++j)
        P.row(static_cast<Eigen::Index>(j)) = s.joints[j].position.transpose();
    return P;
}

Points bone_samples(const Skeleton& s, double step) {
    std::vector<Vec3> pts;
    for (const auto& [a, b] : skeleton_segments(s)) {
        const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / step)));
        for (int k = 0; k <= n; ++k) pts.push_back(a + (b - a) * (static_cast<double>(k) / n));
    }
    Points P(static_cast<Eigen::Index>(pts.size()), 3);
    for (std::size_t i = 0; i < pts.size(); ++i) P.row(static_cast<Eigen::Index>(i)) = pts[i].transpose();
    return P;
}

void require_joints(const Skeleton& s, const char* what) {
    if (s.joints.empty()) throw InputError(std::string("chamfer metrics: the ") + what + " skeleton has no joints");
}

} // namespace

double chamfer_joint_to_joint(const Points& A, const Points& B) {
    if (A.rows() == 0 || B.rows() == 0) throw InputError("chamfer metrics: an empty joint set");
    return 0.5 * (one_way(A, B) + one_way(B, A));
}

std::vector<std::pair<Vec3, Vec3>> skeleton_segments(const Skeleton& s) {
    std::vector<std::pair<Vec3, Vec3>> bones;
    for (const Joint& j : s.joints)
        if (j.parent >= 0 && j.parent < static_cast<int>(s.joints.size()))
            bones.emplace_back(s.joints[static_cast<std::size_t>(j.parent)].position, j.position);
    if (bones.empty() && !s.joints.empty()) bones.emplace_back(s.joints[0].position, s.joints[0].position);
    return bones;
}

double chamfer_joint_to_bone(const Skeleton& a, const Skeleton& b) {
    require_joints(a, "first");
    require_joints(b, "second");
    return 0.5 * (joints_to_bones(a, skeleton_segments(b)) + joints_to_bones(b, skeleton_segments(a)));
}

double chamfer_bone_to_bone(const Skeleton& a, const Skeleton& b, double step) {
    require_joints(a, "first");
    require_joints(b, "second");
    if (!(step > 0.0) || !std::isfinite(step))
        throw InputError("chamfer metrics: the bone sampling step must be positive");
    return chamfer_joint_to_joint(bone_samples(a, step), bone_samples(b, step));
}

EvalReport evaluate_rig(const Skeleton& rig, const Weights& rig_weights, const Reference& ref,
                        const EvalOptions& options) {
    EvalReport r;
    r.reference = ref.name;
    r.height = reference_height(ref);
    if (!(r.height > 0.0))
        throw InputError("eval " + ref.name + ": the reference mesh has no height along " + to_string(ref.up));
    if (rig.joints.empty()) throw InputError("eval " + ref.name + ": the rig has no joints");
    r.parts = part_metrics(rig, rig_weights, ref);
    r.rig_joints = static_cast<int>(rig.joints.size());
    r.artist_joints = static_cast<int>(ref.skeleton.joints.size());
    r.vertices = static_cast<long long>(ref.mesh.V.rows());

    for (const auto& [tmpl, artist] : ref.joint_map) {
        if (artist.empty()) continue;
        const int j = rig.find(tmpl);
        if (j < 0) {
            r.missing.push_back(tmpl);
            continue;
        }
        const Vec3 d = rig.joints[static_cast<std::size_t>(j)].position -
                       ref.skeleton.joints[static_cast<std::size_t>(ref.skeleton.find(artist))].position;
        r.joints.push_back({tmpl, artist, d.norm() / r.height});
    }
    if (!r.joints.empty()) {
        std::vector<double> e;
        double sum = 0.0;
        for (const JointError& je : r.joints) {
            e.push_back(je.error);
            sum += je.error;
            if (r.max_joint.empty() || je.error > r.max_error) {
                r.max_error = je.error;
                r.max_joint = je.joint;
            }
        }
        r.mean_error = sum / static_cast<double>(e.size());
        std::sort(e.begin(), e.end());
        const std::size_t n = e.size();
        r.median_error = n % 2 ? e[n / 2] : 0.5 * (e[n / 2 - 1] + e[n / 2]);
    }
    r.embedded_ok = r.missing.empty() && !r.joints.empty() && r.max_error <= options.embedded_tolerance;

    r.cd_j2j = chamfer_joint_to_joint(joint_points(rig), joint_points(ref.skeleton)) / r.height;
    r.cd_j2b = chamfer_joint_to_bone(rig, ref.skeleton) / r.height;
    r.cd_b2b = chamfer_bone_to_bone(rig, ref.skeleton, 0.005 * r.height) / r.height;

    for (Eigen::Index v = 0; v < rig_weights.rows(); ++v) {
        int n = 0;
        double sum = 0.0;
        for (Weights::InnerIterator it(rig_weights, v); it; ++it)
            if (it.value() > 0.0) ++n, sum += it.value();
        if (!(sum > 0.0)) ++r.zero_weight_vertices;
        r.max_influences = std::max(r.max_influences, n);
    }
    return r;
}

std::vector<int> match_rig_vertices(const Points& rig_V, const Reference& ref, const std::string& rig_path) {
    const Eigen::Index nr = ref.mesh.V.rows(), ng = rig_V.rows();
    const double height = reference_height(ref);
    const double tol = 1e-5 * (height > 0.0 ? height : 1.0);
    auto mismatch = [&](const std::string& why) {
        return InputError(rig_path + ": its mesh is not " + ref.name + ".obj's (" + std::to_string(ng) +
                          " vertices for " + std::to_string(nr) + "; " + why + "): evaluate a rig of " + ref.name +
                          ".obj or " + ref.name + ".orig.glb");
    };
    std::vector<int> out(static_cast<std::size_t>(nr), -1);
    if (ng == nr) {
        bool same = true;
        for (Eigen::Index i = 0; i < nr && same; ++i) same = (rig_V.row(i) - ref.mesh.V.row(i)).norm() <= tol;
        if (same) {
            for (Eigen::Index i = 0; i < nr; ++i) out[static_cast<std::size_t>(i)] = static_cast<int>(i);
            return out;
        }
    }
    // Match by position: a grid of cells of size tol, looking in the 27 cells around.
    auto key = [&](const Eigen::RowVector3d& p) {
        return std::array<long long, 3>{static_cast<long long>(std::floor(p.x() / tol)),
                                        static_cast<long long>(std::floor(p.y() / tol)),
                                        static_cast<long long>(std::floor(p.z() / tol))};
    };
    std::map<std::array<long long, 3>, std::vector<int>> grid;
    for (Eigen::Index i = 0; i < ng; ++i) {
        if (!rig_V.row(i).allFinite()) continue;
        grid[key(rig_V.row(i))].push_back(static_cast<int>(i));
    }
    Eigen::Index unmatched = 0, first_unmatched = -1;
    for (Eigen::Index i = 0; i < nr; ++i) {
        const auto k = key(ref.mesh.V.row(i));
        int best = -1;
        double best_d = tol;
        for (long long dx = -1; dx <= 1; ++dx)
            for (long long dy = -1; dy <= 1; ++dy)
                for (long long dz = -1; dz <= 1; ++dz) {
                    const auto it = grid.find({k[0] + dx, k[1] + dy, k[2] + dz});
                    if (it == grid.end()) continue;
                    for (int g : it->second) {
                        const double d = (rig_V.row(g) - ref.mesh.V.row(i)).norm();
                        if (d <= best_d && (best < 0 || d < best_d || g < best)) {
                            best_d = d;
                            best = g;
                        }
                    }
                }
        if (best < 0 && unmatched++ == 0) first_unmatched = i;
        out[static_cast<std::size_t>(i)] = best;
    }
    if (unmatched > 0)
        throw mismatch(std::to_string(unmatched) + " reference vertices, the first " + std::to_string(first_unmatched) +
                       ", have no rig vertex at their position");
    return out;
}

namespace {
// How many of the sampled reference vertices have a rig vertex within tol, under the alignment.
int matched_samples(const Points& rig_V, const Reference& ref, const ReferenceAlignment& a, double tol) {
    auto key = [&](const Vec3& p) {
        return std::array<long long, 3>{static_cast<long long>(std::floor(p.x() / tol)),
                                        static_cast<long long>(std::floor(p.y() / tol)),
                                        static_cast<long long>(std::floor(p.z() / tol))};
    };
    std::map<std::array<long long, 3>, std::vector<Vec3>> grid;
    for (Eigen::Index i = 0; i < rig_V.rows(); ++i) {
        const Vec3 p = a.apply(rig_V.row(i).transpose());
        if (p.allFinite()) grid[key(p)].push_back(p);
    }
    const Eigen::Index n = ref.mesh.V.rows(), step = std::max<Eigen::Index>(1, n / 256);
    int matched = 0;
    for (Eigen::Index i = 0; i < n; i += step) {
        const Vec3 q = ref.mesh.V.row(i).transpose();
        const auto k = key(q);
        bool hit = false;
        for (long long dx = -1; dx <= 1 && !hit; ++dx)
            for (long long dy = -1; dy <= 1 && !hit; ++dy)
                for (long long dz = -1; dz <= 1 && !hit; ++dz) {
                    const auto it = grid.find({k[0] + dx, k[1] + dy, k[2] + dz});
                    if (it == grid.end()) continue;
                    for (const Vec3& p : it->second)
                        if ((p - q).norm() <= tol) hit = true;
                }
        matched += hit ? 1 : 0;
    }
    return matched;
}
} // namespace

ReferenceAlignment align_to_reference(const Points& rig_V, const Reference& ref) {
    ReferenceAlignment best;
    if (rig_V.rows() == 0 || ref.mesh.V.rows() == 0) return best;
    const double height = reference_height(ref);
    const double tol = 1e-5 * (height > 0.0 ? height : 1.0);
    const Eigen::Index n = ref.mesh.V.rows(), step = std::max<Eigen::Index>(1, n / 256);
    const int samples = static_cast<int>((n + step - 1) / step);
    int best_matched = matched_samples(rig_V, ref, best, tol);
    if (best_matched == samples) return best;
    const Vec3 rlo = rig_V.colwise().minCoeff().transpose(), rhi = rig_V.colwise().maxCoeff().transpose();
    const Vec3 lo = ref.mesh.V.colwise().minCoeff().transpose(), hi = ref.mesh.V.colwise().maxCoeff().transpose();
    const Vec3 extent = hi - lo;
    const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    for (const auto& perm : perms)
        for (int signs = 0; signs < 8; ++signs) {
            Eigen::Matrix3d R = Eigen::Matrix3d::Zero();
            for (int r = 0; r < 3; ++r) R(r, perm[r]) = (signs >> r) & 1 ? -1.0 : 1.0;
            if (R.determinant() < 0.0) continue;
            const Vec3 e = (R.cwiseAbs() * (rhi - rlo));
            if (!(e.squaredNorm() > 0.0)) continue;
            ReferenceAlignment a;
            a.rotation = R;
            a.scale = e.dot(extent) / e.squaredNorm();
            if (!(a.scale > 0.0) || (a.scale * e - extent).norm() > 1e-3 * extent.norm()) continue;
            a.translation = 0.5 * (lo + hi) - a.scale * (R * (0.5 * (rlo + rhi)));
            a.identity = false;
            const int m = matched_samples(rig_V, ref, a, tol);
            if (m > best_matched) best_matched = m, best = a;
        }
    return best;
}

void apply_alignment(const ReferenceAlignment& a, Points& V, Skeleton& skeleton) {
    if (a.identity) return;
    for (Eigen::Index i = 0; i < V.rows(); ++i) V.row(i) = a.apply(V.row(i).transpose()).transpose();
    for (Joint& j : skeleton.joints) j.position = a.apply(j.position);
}

Weights weights_for_reference(const Weights& W, const std::vector<int>& rig_vertex_of) {
    std::vector<Eigen::Triplet<double>> t;
    for (std::size_t i = 0; i < rig_vertex_of.size(); ++i) {
        const int g = rig_vertex_of[i];
        if (g < 0 || g >= W.rows()) continue;
        for (Weights::InnerIterator it(W, g); it; ++it)
            t.emplace_back(static_cast<int>(i), static_cast<int>(it.col()), it.value());
    }
    Weights out(static_cast<Eigen::Index>(rig_vertex_of.size()), W.cols());
    out.setFromTriplets(t.begin(), t.end());
    out.makeCompressed();
    return out;
}

} // namespace autorig
