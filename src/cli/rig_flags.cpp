#include "rig_flags.h"

#include "autorig/core/errors.h"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <type_traits>

namespace autorig::cli {

namespace {

// "JOINT=x,y,z" -> pin in the input's frame.
Pin parse_pin(const std::string& p) {
    const auto eq = p.find('=');
    if (eq == std::string::npos || eq == 0) throw InputError("--pin '" + p + "': expected JOINT=x,y,z");
    Pin pin;
    pin.joint = p.substr(0, eq);
    const std::string xyz = p.substr(eq + 1);
    const char* s = xyz.c_str();
    for (int k = 0; k < 3; ++k) {
        char* e = nullptr;
        const double v = std::strtod(s, &e);
        if (e == s || !std::isfinite(v)) throw InputError("--pin '" + p + "': expected JOINT=x,y,z with three numbers");
        pin.position[k] = v;
        s = e;
        if (k < 2) {
            if (*s != ',') throw InputError("--pin '" + p + "': expected JOINT=x,y,z");
            ++s;
        }
    }
    if (*s) throw InputError("--pin '" + p + "': trailing characters");
    return pin;
}

std::string text_of(const std::optional<Axis>& axis) { return axis_text(axis); }
std::string text_of(OutputFormat format) { return to_string(format); }

template <class T>
constexpr bool kBound = std::is_same_v<T, std::string> || std::is_same_v<T, int>;

void bind(CLI::App* app, RigFlags& f, const std::function<bool(const RigOptionInfo&)>& wanted) {
    for_each_rig_option(f.options, [&](const RigOptionInfo& info, auto& member) {
        if (!wanted(info)) return;
        using T = std::decay_t<decltype(member)>;
        if constexpr (std::is_same_v<T, bool>) {
            app->add_flag(info.flags, member, info.help);
        } else if constexpr (std::is_same_v<T, std::vector<Pin>>) {
            app->add_option(info.flags, f.pins, info.help);
        } else if constexpr (kBound<T>) {
            CLI::Option* opt = app->add_option(info.flags, member, info.help);
            if (info.min < info.max) opt->check(CLI::Range(info.min, info.max));
            opt->capture_default_str();
        } else {
            std::string& text = f.text[info.key] = text_of(member);
            CLI::Option* opt = app->add_option(info.flags, text, info.help);
            if constexpr (std::is_same_v<T, OutputFormat>)
                opt->check(CLI::IsMember({text_of(OutputFormat::Gltf), text_of(OutputFormat::Pinocchio)}));
            opt->capture_default_str();
        }
    });
}

} // namespace

void add_rig_flags(CLI::App* app, RigFlags& flags, bool batch) {
    bind(app, flags,
         [batch](const RigOptionInfo& info) { return !(batch && (info.traits & RigOptionInfo::kRigOnly)); });
}

void add_rig_flags(CLI::App* app, RigFlags& flags, std::initializer_list<const char*> keys) {
    bind(app, flags, [keys](const RigOptionInfo& info) {
        for (const char* k : keys)
            if (std::strcmp(k, info.key) == 0) return true;
        return false;
    });
}

RigOptions rig_options_from_flags(const RigFlags& f) {
    RigOptions o = f.options;
    for (const auto& p : f.pins) o.pins.push_back(parse_pin(p));
    // A bad weights file fails before any work (batch: before the first file).
    check_penalty_weights(o);
    for_each_rig_option(o, [&](const RigOptionInfo& info, auto& member) {
        using T = std::decay_t<decltype(member)>;
        const auto it = f.text.find(info.key);
        if (it == f.text.end()) return;
        if constexpr (std::is_same_v<T, std::optional<Axis>>)
            member = axis_from_text(it->second);
        else if constexpr (std::is_same_v<T, OutputFormat>)
            member = format_from_text(it->second, info.flags, "");
    });
    validate_rig_options(o, "");
    return o;
}

} // namespace autorig::cli
