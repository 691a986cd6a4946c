#include "autorig/io/skeleton_io.h"

#include "autorig/core/errors.h"
#include "autorig/core/file_util.h"
#include "autorig/core/skeleton.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <sstream>
#include <unordered_map>

namespace autorig {

using nlohmann::json;

namespace {

constexpr std::size_t kMaxSkeletonBytes = 64u << 20; // far above any real skeleton

std::string trim(const std::string& s) {
    std::size_t a = 0, b = s.size();
    while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
    while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
    return s.substr(a, b - a);
}

bool get_flag(const json& j, const char* key, const std::string& where) {
    auto it = j.find(key);
    if (it == j.end() || it->is_null()) return false;
    if (!it->is_boolean()) throw InputError(where + ": \"" + key + "\" must be true or false");
    return it->get<bool>();
}

double parse_number(const std::string& tok, const std::string& where) {
    std::size_t used = 0;
    double v = 0;
    try {
        v = std::stod(tok, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    if (used != tok.size() || !std::isfinite(v)) throw InputError(where + ": '" + tok + "' is not a number");
    return v;
}

} // namespace

Skeleton parse_skeleton_json(const std::string& text, const std::string& source) {
    json doc;
    try {
        doc = json::parse(text);
    } catch (const json::exception& e) {
        throw InputError(json_error_message(source, e.what()));
    }
    if (!doc.is_object()) throw InputError(source + ": a skeleton file is a JSON object");
    std::string name = "skeleton";
    if (doc.contains("name") && doc["name"].is_string()) name = doc["name"].get<std::string>();
    SkeletonSpace space = SkeletonSpace::Template;
    if (doc.contains("space") && !doc["space"].is_null()) {
        if (!doc["space"].is_string()) throw InputError(source + ": \"space\" must be \"template\" or \"mesh\"");
        std::string s = doc["space"].get<std::string>();
        if (s == "mesh")
            space = SkeletonSpace::Mesh;
        else if (s != "template")
            throw InputError(source + ": \"space\" must be \"template\" or \"mesh\", not \"" + s + "\"");
    }
    auto jit = doc.find("joints");
    if (jit == doc.end() || !jit->is_array()) throw InputError(source + ": missing \"joints\" array");
    const json& arr = *jit;
    // Parents may be given by index; names are resolved after all joints are known.
    std::vector<JointSpec> specs;
    specs.reserve(arr.size());
    for (std::size_t i = 0; i < arr.size(); ++i) {
        const json& j = arr[i];
        const std::string where = source + ": joint " + std::to_string(i);
        if (!j.is_object()) throw InputError(where + " is not an object");
        JointSpec s;
        if (!j.contains("name") || !j["name"].is_string()) throw InputError(where + " has no \"name\" string");
        s.name = j["name"].get<std::string>();
        const std::string wj = source + ": joint '" + s.name + "'";
        if (!j.contains("position") || !j["position"].is_array() || j["position"].size() != 3)
            throw InputError(wj + " needs \"position\": [x, y, z]");
        for (int k = 0; k < 3; ++k) {
            const json& c = j["position"][k];
            if (!c.is_number()) throw InputError(wj + ": position values must be numbers");
            s.position[k] = c.get<double>();
        }
        specs.push_back(s);
    }
    for (std::size_t i = 0; i < arr.size(); ++i) {
        const json& j = arr[i];
        JointSpec& s = specs[i];
        const std::string wj = source + ": joint '" + s.name + "'";
        if (j.contains("parent") && !j["parent"].is_null()) {
            const json& p = j["parent"];
            if (p.is_string()) {
                s.parent = p.get<std::string>();
                if (s.parent.empty()) throw InputError(wj + ": empty parent name (use null for the root)");
            } else if (p.is_number_integer()) {
                // 18446744073709551615 must not wrap to -1 (the root).
                const long long k = p.is_number_unsigned() && p.get<unsigned long long>() > 9223372036854775807ULL
                                        ? std::numeric_limits<long long>::max()
                                        : p.get<long long>();
                if (k == -1) {
                    // root, as in files that store indices
                } else if (k < 0 || k >= static_cast<long long>(specs.size())) {
                    throw InputError(wj + ": missing parent (index " + std::to_string(k) + " out of range)");
                } else {
                    s.parent = specs[static_cast<std::size_t>(k)].name;
                }
            } else {
                throw InputError(wj + ": \"parent\" must be a joint name, an index or null");
            }
        }
        if (j.contains("symmetric") && !j["symmetric"].is_null()) {
            if (!j["symmetric"].is_string()) throw InputError(wj + ": \"symmetric\" must be a joint name or null");
            s.symmetric = j["symmetric"].get<std::string>();
        }
        s.foot = get_flag(j, "foot", wj);
        s.fat = get_flag(j, "fat", wj);
        if (j.contains("tip") && !j["tip"].is_null()) s.tip = get_flag(j, "tip", wj) ? 1 : 0;
    }
    return build_skeleton(name, specs, space, source);
}

Skeleton parse_pinocchio_skeleton(const std::string& text, const std::string& source) {
    struct Line {
        std::vector<std::string> tok;
        int number;
    };
    std::vector<Line> lines;
    {
        std::istringstream in(text);
        std::string raw;
        int number = 0;
        while (std::getline(in, raw)) {
            ++number;
            auto hash = raw.find('#');
            if (hash != std::string::npos) raw = raw.substr(0, hash);
            std::istringstream ls(raw);
            Line l{{}, number};
            std::string t;
            while (ls >> t) l.tok.push_back(t);
            if (!l.tok.empty()) lines.push_back(l);
        }
    }
    bool original = false;
    for (const Line& l : lines)
        if (l.tok.size() == 5 && l.tok[4] == "-1") original = true;

    std::vector<JointSpec> specs;
    std::vector<Vec3> offsets;
    for (std::size_t i = 0; i < lines.size(); ++i) {
        const Line& l = lines[i];
        const std::string where = source + ": line " + std::to_string(l.number);
        if (l.tok.size() != 5 && !(l.tok.size() == 4 && !original))
            throw InputError(where + ": expected 'name x y z parent'");
        JointSpec s;
        s.name = l.tok[0];
        Vec3 p(parse_number(l.tok[1], where), parse_number(l.tok[2], where), parse_number(l.tok[3], where));
        if (l.tok.size() == 5 && l.tok[4] != "-1") {
            s.parent = l.tok[4];
            if (s.parent == "-successor-") {
                if (specs.empty()) throw InputError(where + ": '-successor-' on the first joint has no predecessor");
                s.parent = specs.back().name;
            }
        }
        if (original) {
            s.position = p;
        } else {
            // X forward, Y left, Z up  ->  template x = left, y = up, z = forward.
            s.position = Vec3(p.y(), p.z(), p.x());
        }
        specs.push_back(s);
    }
    if (!original) {
        // Offsets accumulate from the root down. Each joint walks up to a resolved joint
        // (or the root) once, then the chain is filled in top-down: linear time, so a
        // hostile file listing 10^4 joints leaf first cannot stall the parser.
        std::unordered_map<std::string, std::size_t> index;
        for (std::size_t i = 0; i < specs.size(); ++i) index.emplace(specs[i].name, i);
        std::vector<Vec3> absolute(specs.size());
        std::vector<bool> done(specs.size(), false);
        std::vector<char> state(specs.size(), 0); // 0 new, 1 on the current walk, 2 resolved, 3 unresolvable
        std::vector<std::size_t> chain;
        for (std::size_t i = 0; i < specs.size(); ++i) {
            if (state[i]) continue;
            chain.clear();
            bool ok = true;
            for (std::size_t c = i;;) {
                if (state[c] == 2) break;
                if (state[c] != 0) { // a cycle, or a chain already found unresolvable
                    ok = false;
                    break;
                }
                state[c] = 1;
                chain.push_back(c);
                if (specs[c].parent.empty()) break;
                const auto it = index.find(specs[c].parent);
                if (it == index.end()) {
                    ok = false;
                    break;
                }
                c = it->second;
            }
            for (auto k = chain.rbegin(); k != chain.rend(); ++k) {
                if (!ok) {
                    state[*k] = 3;
                    continue;
                }
                const JointSpec& sj = specs[*k];
                absolute[*k] = sj.parent.empty() ? sj.position : absolute[index.at(sj.parent)] + sj.position;
                state[*k] = 2;
                done[*k] = true;
            }
        }
        // Unresolved joints (missing parent, cycle) are reported by build_skeleton.
        for (std::size_t i = 0; i < specs.size(); ++i)
            if (done[i]) specs[i].position = absolute[i];
    }
    std::string name = source;
    auto slash = name.find_last_of("/\\");
    if (slash != std::string::npos) name = name.substr(slash + 1);
    auto dot = name.find_last_of('.');
    if (dot != std::string::npos && dot > 0) name = name.substr(0, dot);
    Skeleton sk = build_skeleton(name, specs, SkeletonSpace::Template, source);
    infer_symmetry(sk);
    infer_feet(sk);
    return sk;
}

Skeleton load_skeleton(const std::string& path) {
    const std::string text = read_file(path, kMaxSkeletonBytes);
    const std::string t = trim(text);
    if (t.empty()) throw InputError(path + ": empty skeleton file");
    if (t[0] == '{') return parse_skeleton_json(text, path);
    return parse_pinocchio_skeleton(text, path);
}

std::string skeleton_to_json(const Skeleton& sk) {
    nlohmann::ordered_json doc;
    doc["name"] = sk.name;
    doc["space"] = sk.space == SkeletonSpace::Mesh ? "mesh" : "template";
    nlohmann::ordered_json joints = nlohmann::ordered_json::array();
    for (const Joint& j : sk.joints) {
        nlohmann::ordered_json o;
        o["name"] = j.name;
        o["parent"] =
            j.parent >= 0 ? nlohmann::ordered_json(sk.joints[j.parent].name) : nlohmann::ordered_json(nullptr);
        o["position"] = {j.position.x(), j.position.y(), j.position.z()};
        o["symmetric"] =
            j.symmetric >= 0 ? nlohmann::ordered_json(sk.joints[j.symmetric].name) : nlohmann::ordered_json(nullptr);
        o["foot"] = j.foot;
        o["fat"] = j.fat;
        o["tip"] = j.tip;
        joints.push_back(o);
    }
    doc["joints"] = joints;
    return doc.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

void save_skeleton(const std::string& path, const Skeleton& sk) { write_file_atomically(path, skeleton_to_json(sk)); }

} // namespace autorig
