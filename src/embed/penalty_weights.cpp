#include "autorig/embed/penalty_weights.h"

#include "autorig/core/errors.h"
#include "autorig/core/file_util.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <iterator>

using nlohmann::json;

namespace autorig {

namespace {

double number(const json& v, const std::string& what, const std::string& source) {
    if (!v.is_number()) throw InputError(source + ": " + what + " must be a number");
    const double d = v.get<double>();
    if (!std::isfinite(d) || d < 0) throw InputError(source + ": " + what + " must be finite and >= 0");
    // Far above any tuned weight (the built-in ones are below 1, refinement's a few thousand);
    // beyond it the weighted sums overflow and every candidate looks alike.
    if (d > 1e6) throw InputError(source + ": " + what + " is " + v.dump() + ", more than 1e6 (refused)");
    return d;
}

} // namespace

void PenaltyWeights::apply(RefinementOptions& o) const {
    if (!has_refinement) return;
    o.surface_weight = surface;
    o.length_weight = length;
    o.angle_weight = angle;
    o.symmetry_weight = symmetry;
}

PenaltyWeights parse_penalty_weights(const std::string& text, const std::string& source) {
    check_json_nesting(source, text.data(), text.size(), 16);
    json j;
    try {
        j = json::parse(text);
    } catch (const std::exception& e) {
        throw InputError(json_error_message(source, e.what()));
    }
    if (!j.is_object()) throw InputError(source + ": a penalty-weights file is a JSON object");
    if (!j.contains("weights")) throw InputError(source + ": no \"weights\"");
    PenaltyWeights out;
    const json& w = j["weights"];
    const auto& names = penalty_term_names();
    if (w.is_array()) {
        if (w.size() != kPenaltyTermCount)
            throw InputError(source + ": \"weights\" must have " + std::to_string(kPenaltyTermCount) +
                             " numbers (got " + std::to_string(w.size()) + ")");
        for (int k = 0; k < kPenaltyTermCount; ++k)
            out.penalty[k] = number(w[k], std::string("weight ") + names[k], source);
    } else if (w.is_object()) {
        for (auto it = w.begin(); it != w.end(); ++it)
            if (std::find_if(names.begin(), names.end(), [&](const char* n) { return it.key() == n; }) == names.end())
                throw InputError(source + ": unknown penalty term \"" + it.key() + "\"");
        for (int k = 0; k < kPenaltyTermCount; ++k) {
            if (!w.contains(names[k]))
                throw InputError(source + ": \"weights\" must set all " + std::to_string(kPenaltyTermCount) +
                                 " terms (missing \"" + names[k] + "\")");
            out.penalty[k] = number(w[names[k]], std::string("weight ") + names[k], source);
        }
    } else {
        throw InputError(source + ": \"weights\" must be an object of the nine terms or an array of nine numbers");
    }
    double sum = 0;
    for (double v : out.penalty) sum += v;
    if (!(sum > 0)) throw InputError(source + ": the weights are all zero");
    if (j.contains("refinement") && !j["refinement"].is_null()) {
        const json& r = j["refinement"];
        if (!r.is_object()) throw InputError(source + ": \"refinement\" must be an object");
        static const char* keys[] = {"surface", "length", "angle", "symmetry"};
        for (auto it = r.begin(); it != r.end(); ++it)
            if (std::find_if(std::begin(keys), std::end(keys), [&](const char* n) { return it.key() == n; }) ==
                std::end(keys))
                throw InputError(source + ": unknown refinement weight \"" + it.key() + "\"");
        double* dst[] = {&out.surface, &out.length, &out.angle, &out.symmetry};
        for (int k = 0; k < 4; ++k) {
            if (!r.contains(keys[k])) throw InputError(source + ": \"refinement\" must set " + keys[k]);
            *dst[k] = number(r[keys[k]], std::string("refinement ") + keys[k], source);
        }
        out.has_refinement = true;
    }
    return out;
}

PenaltyWeights load_penalty_weights(const std::string& path) {
    return parse_penalty_weights(read_file(path, 16u << 20), path);
}

} // namespace autorig
