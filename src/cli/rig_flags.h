#pragma once
// The rigging options on the command line, bound from their one table (rig_options.h).
#include "autorig/pipeline/pipeline.h"
#include <CLI/CLI.hpp>
#include <initializer_list>
#include <map>
#include <string>
#include <vector>

namespace autorig::cli {

/// What the flags are parsed into. Values of a closed set (axes, format) and pins are kept
/// as text and read after parsing, as the JSON reader reads them, so a bad one is an input
/// error naming itself.
struct RigFlags {
    RigOptions options;
    std::vector<std::string> pins;           ///< --pin JOINT=x,y,z, as given
    std::map<std::string, std::string> text; ///< by key: the typed options as given
};

/// Binds the table's options: all of them for `rig`, all but the rig-only ones for `batch`.
void add_rig_flags(CLI::App* app, RigFlags& flags, bool batch);
/// Binds only the options with these keys (in the table's order).
void add_rig_flags(CLI::App* app, RigFlags& flags, std::initializer_list<const char*> keys);
/// flags.options with the pins and the texts read, then validate_rig_options; InputError for a
/// malformed value. A penalty-weights file is read here so that a bad one fails before any work.
RigOptions rig_options_from_flags(const RigFlags& flags);

} // namespace autorig::cli
