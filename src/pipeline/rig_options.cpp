#include "autorig/pipeline/rig_options.h"

#include "autorig/core/errors.h"
#include "autorig/core/file_util.h"
#include "autorig/embed/templates.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <type_traits>

namespace fs = std::filesystem;
using nlohmann::json;

namespace autorig {

namespace {

constexpr OutputFormat kFormats[] = {OutputFormat::Gltf, OutputFormat::Pinocchio};

std::string prefix(const std::string& source) { return source.empty() ? "" : source + ": "; }

std::string range_message(const RigOptionInfo& info, const std::string& source) {
    return prefix(source) + "\"" + info.key + "\" must be an integer " + std::to_string(info.min) + ".." +
           std::to_string(info.max);
}

json to_json_value(const std::string& v) { return v; }
json to_json_value(int v) { return v; }
json to_json_value(bool v) { return v; }
json to_json_value(const std::optional<Axis>& v) { return axis_text(v); }
json to_json_value(OutputFormat v) { return to_string(v); }
json to_json_value(const std::vector<Pin>& pins) {
    json j = json::object();
    for (const auto& p : pins) j[p.joint] = {p.position.x(), p.position.y(), p.position.z()};
    return j;
}

bool is_empty(const std::string& v) { return v.empty(); }
template <class T>
bool is_empty(const T&) {
    return false;
}

// A --skeleton value that names a file, not a built-in template or mode.
bool names_a_file(const std::string& skeleton) {
    const auto& t = template_names();
    return skeleton != "detect" && skeleton != "auto" && std::find(t.begin(), t.end(), skeleton) == t.end();
}

// One JSON value into its member; `base_dir` is the sidecar's or config's folder.
struct JsonReader {
    const std::string& source;
    fs::path base_dir;

    std::string text(const json& v, const RigOptionInfo& info) const {
        if (!v.is_string()) throw InputError(prefix(source) + "\"" + info.key + "\" must be a string");
        return v.get<std::string>();
    }
    void read(const json& v, const RigOptionInfo& info, std::string& dst) const {
        dst = text(v, info);
        if ((info.traits & RigOptionInfo::kPath) && !dst.empty() && fs::path(dst).is_relative() && !base_dir.empty() &&
            fs::exists(base_dir / dst))
            dst = (base_dir / dst).string();
    }
    void read(const json& v, const RigOptionInfo& info, int& dst) const {
        if (!v.is_number_integer()) throw InputError(range_message(info, source));
        const long long n = v.get<long long>();
        if (n < info.min || n > info.max) throw InputError(range_message(info, source));
        dst = static_cast<int>(n);
    }
    void read(const json& v, const RigOptionInfo& info, bool& dst) const {
        if (!v.is_boolean()) throw InputError(prefix(source) + "\"" + info.key + "\" must be true or false");
        dst = v.get<bool>();
    }
    void read(const json& v, const RigOptionInfo& info, std::optional<Axis>& dst) const {
        dst = axis_from_text(text(v, info));
    }
    void read(const json& v, const RigOptionInfo& info, OutputFormat& dst) const {
        dst = format_from_text(text(v, info), info.key, source);
    }
    void read(const json& v, const RigOptionInfo& info, std::vector<Pin>& dst) const {
        if (!v.is_object()) throw InputError(prefix(source) + "\"" + info.key + "\" must map joint names to [x, y, z]");
        dst.clear();
        for (auto it = v.begin(); it != v.end(); ++it) {
            const json& p = it.value();
            if (!p.is_array() || p.size() != 3 || !p[0].is_number() || !p[1].is_number() || !p[2].is_number())
                throw InputError(prefix(source) + "pin \"" + it.key() + "\" must be [x, y, z]");
            dst.push_back({it.key(), Vec3(p[0].get<double>(), p[1].get<double>(), p[2].get<double>())});
        }
    }
};

} // namespace

std::string axis_text(const std::optional<Axis>& axis) {
    if (!axis) return "auto";
    const std::string s = to_string(*axis);
    return s[0] == '+' ? s.substr(1) : s;
}

std::optional<Axis> axis_from_text(const std::string& text) {
    if (text == "auto") return std::nullopt;
    return parse_axis(text);
}

const char* to_string(OutputFormat format) { return format == OutputFormat::Pinocchio ? "pinocchio" : "gltf"; }

OutputFormat format_from_text(const std::string& text, const std::string& key, const std::string& source) {
    std::string names;
    for (OutputFormat f : kFormats) {
        if (text == to_string(f)) return f;
        names += std::string(names.empty() ? "" : " or ") + to_string(f);
    }
    throw InputError(prefix(source) + "\"" + key + "\" must be " + names);
}

void validate_rig_options(const RigOptions& options, const std::string& source) {
    for_each_rig_option(options, [&](const RigOptionInfo& info, const auto& value) {
        if constexpr (std::is_same_v<std::decay_t<decltype(value)>, int>)
            if (value < info.min || value > info.max) throw InputError(range_message(info, source));
    });
}

std::string rig_options_to_json(const RigOptions& options) {
    json j = json::object();
    for_each_rig_option(options, [&](const RigOptionInfo& info, const auto& value) {
        if (!((info.traits & RigOptionInfo::kOmitEmpty) && is_empty(value))) j[info.key] = to_json_value(value);
    });
    return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

RigOptions rig_options_from_json(const std::string& text, const RigOptions& base, const std::string& source) {
    json j;
    try {
        j = json::parse(text);
    } catch (const std::exception& e) {
        throw InputError(json_error_message(source, e.what()));
    }
    if (!j.is_object()) throw InputError(source + ": options must be a JSON object");
    for (auto it = j.begin(); it != j.end(); ++it) {
        bool known = false;
        for_each_rig_option(base,
                            [&](const RigOptionInfo& info, const auto&) { known = known || it.key() == info.key; });
        if (!known) throw InputError(source + ": unknown option \"" + it.key() + "\"");
    }
    RigOptions o = base;
    const JsonReader reader{source, fs::path(source).parent_path()};
    for_each_rig_option(o, [&](const RigOptionInfo& info, auto& member) {
        if (j.contains(info.key)) reader.read(j[info.key], info, member);
    });
    // A sidecar or config comes with the files it configures and is no more trusted than
    // they are: the files it names stay inside its folder, as a glTF's URIs stay inside
    // the glTF's (docs/security.md), unless the level above it (the command line, or for a
    // sidecar the config) allowed external files; a file cannot lift its own confinement.
    if (!base.prepare.allow_external_uris) {
        std::error_code ec;
        const fs::path dir = fs::path(source).parent_path();
        const fs::path folder = fs::weakly_canonical(dir.empty() ? fs::current_path(ec) : fs::absolute(dir, ec), ec);
        for_each_rig_option(o, [&](const RigOptionInfo& info, const auto& member) {
            if constexpr (std::is_same_v<std::decay_t<decltype(member)>, std::string>) {
                if (!(info.traits & RigOptionInfo::kPath) || !j.contains(info.key) || member.empty()) return;
                if (info.key == std::string("skeleton") && !names_a_file(member)) return;
                if (info.key == std::string("joints") && member == "input") return;
                const fs::path p = fs::path(member).is_relative() ? folder / member : fs::path(member);
                const fs::path real = fs::weakly_canonical(p, ec).lexically_normal();
                const auto rel = real.lexically_relative(folder);
                if (rel.empty() || *rel.begin() == "..")
                    throw InputError(source + ": \"" + info.key + "\": '" + member +
                                     "' is outside the folder of this file (refused; use --allow-external-uris)");
            }
        });
    }
    validate_rig_options(o, source);
    return o;
}

} // namespace autorig
