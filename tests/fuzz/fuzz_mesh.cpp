// load_mesh on OBJ, OFF, PLY and STL bytes. The first byte picks the format so one
// target covers every OpenMesh-backed reader. Only InputError may come out.
#include "fuzz_util.h"

#include "autorig/core/errors.h"
#include "autorig/io/mesh_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 1) return 0;
    static const char* ext[] = {"obj", "off", "ply", "stl"};
    const std::string path = autorig::fuzz::write_temp(ext[data[0] % 4], data + 1, size - 1);
    autorig::LoadOptions options;
    options.max_triangles = 1'000'000; // keep each run small; the limit logic is what is exercised
    try {
        autorig::load_mesh(path, options);
    } catch (const autorig::InputError&) {}
    std::remove(path.c_str());
    return 0;
}
