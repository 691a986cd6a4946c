// glTF/GLB bytes through load_mesh and load_rigged_gltf. First byte: bit 0 picks .glb
// or .gltf, bit 1 the reader. Only InputError may come out.
#include "fuzz_util.h"

#include "autorig/core/errors.h"
#include "autorig/io/gltf_export.h"
#include "autorig/io/mesh_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 1) return 0;
    const std::string path = autorig::fuzz::write_temp((data[0] & 1) ? "glb" : "gltf", data + 1, size - 1);
    try {
        if (data[0] & 2) {
            autorig::load_rigged_gltf(path);
        } else {
            autorig::LoadOptions options;
            options.max_triangles = 1'000'000;
            autorig::load_mesh(path, options);
        }
    } catch (const autorig::InputError&) {}
    std::remove(path.c_str());
    return 0;
}
