// autorig example -o humanoid.obj: writes the project's own example character (and the
// joints it was built around), so the tool can be tried without third-party files.
#include "cli_common.h"

#include "autorig/core/errors.h"
#include "autorig/core/file_util.h"
#include "autorig/io/skeleton_io.h"
#include "autorig/tools/example_character.h"

#include <cctype>
#include <cstdio>

namespace autorig::cli {

Command add_example_command(CLI::App& app) {
    struct Opts {
        std::string output, joints_out, pose = "a";
        double height = ExampleCharacterOptions{}.height;
        double arm_angle = -1;
        CommonFlags common;
    };
    auto opts = std::make_shared<Opts>();
    CLI::App* sub =
        app.add_subcommand("example", "Write an example humanoid (closed primitives) to rig, and its joints");
    sub->add_option("-o,--output", opts->output, "OBJ file to write")->required();
    sub->add_option("--pose", opts->pose, "a (arms 30 degrees below horizontal) or t (arms horizontal)")
        ->capture_default_str();
    sub->add_option("--arm-angle", opts->arm_angle,
                    "Arms this many degrees below horizontal (0..60; overrides --pose)");
    sub->add_option("--height", opts->height, "Height in metres")->capture_default_str();
    sub->add_option("--joints-out", opts->joints_out,
                    "Also write the joints it was built around (JSON skeleton, space \"mesh\", human template names)");
    add_common_flags(sub, opts->common);

    Command cmd;
    cmd.app = sub;
    cmd.common = &opts->common;
    cmd.input = [opts] { return std::string(); };
    cmd.run = [opts]() -> int {
        std::string ext = opts->output.size() >= 4 ? opts->output.substr(opts->output.size() - 4) : "";
        for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
        if (ext != ".obj") throw InputError("-o " + opts->output + ": the example is written as OBJ (.obj)");
        if (!opts->joints_out.empty()) check_output_not_input(opts->output, opts->joints_out);

        ExampleCharacterOptions o;
        o.height = opts->height;
        if (opts->pose == "a" || opts->pose == "A")
            o.arm_angle = 30;
        else if (opts->pose == "t" || opts->pose == "T")
            o.arm_angle = 0;
        else
            throw InputError("--pose: expected a or t, got '" + opts->pose + "'");
        if (opts->arm_angle >= 0) o.arm_angle = opts->arm_angle;
        const ExampleCharacter ch = example_character(o);

        char comment[160];
        std::snprintf(comment, sizeof comment,
                      "autorig example character: %.3g m, arms %.3g degrees below horizontal, +Y up, facing +Z",
                      o.height, o.arm_angle);
        write_file_atomically(opts->output, mesh_to_obj(ch.mesh, comment));
        if (!opts->joints_out.empty()) save_skeleton(opts->joints_out, ch.skeleton);

        if (opts->common.json) {
            std::vector<std::string> outputs{opts->output};
            if (!opts->joints_out.empty()) outputs.push_back(opts->joints_out);
            nlohmann::json j = json_report("", outputs, {});
            j["joints_out"] = opts->joints_out;
            j["height"] = o.height;
            j["arm_angle"] = o.arm_angle;
            j["vertices"] = ch.mesh.V.rows();
            j["triangles"] = ch.mesh.F.rows();
            j["pieces"] = ch.pieces;
            print_json(j);
        } else if (!opts->common.quiet) {
            std::printf("example character (%ld vertices, %d pieces) -> %s%s%s\n", long(ch.mesh.V.rows()), ch.pieces,
                        opts->output.c_str(), opts->joints_out.empty() ? "" : ", joints -> ", opts->joints_out.c_str());
        }
        return 0;
    };
    return cmd;
}

} // namespace autorig::cli
