#pragma once
// The rigging options shared by `rig` and `batch`.
#include "autorig/pipeline/pipeline.h"
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace autorig::cli {

struct RigFlags {
    std::string skeleton = "human";
    std::string joints;
    std::string reuse;
    std::vector<std::string> pins; ///< JOINT=x,y,z
    std::string motion;
    std::string up = "auto", forward = "auto";
    int max_influences = 4;
    std::string format = "gltf";
    bool allow_external_uris = false;
    std::string penalty_weights;
};

void add_rig_flags(CLI::App* app, RigFlags& flags, bool batch);
/// Parses pins and checks values; InputError for a malformed --pin.
RigOptions rig_options_from_flags(const RigFlags& flags);

} // namespace autorig::cli
