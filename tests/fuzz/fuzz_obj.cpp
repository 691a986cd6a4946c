// Differential: autorig's OBJ reader against OpenMesh's on the same bytes. Both must
// give the same mesh bit for bit, or the same InputError message; anything else aborts.
#include "fuzz_util.h"

#include "autorig/core/errors.h"
#include "autorig/io/mesh_io.h"

#include <cstdlib>

namespace {

bool load(const std::string& path, bool openmesh, autorig::Mesh* mesh, std::string* error) {
    autorig::LoadOptions options;
    options.max_triangles = 1'000'000;
    options.openmesh_obj = openmesh;
    try {
        *mesh = autorig::load_mesh(path, options);
        return true;
    } catch (const autorig::InputError& e) {
        *error = e.what();
        return false;
    }
}

template <class M>
bool same(const M& a, const M& b) {
    return a.rows() == b.rows() && a.cols() == b.cols() && (a.array() == b.array()).all();
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string path = autorig::fuzz::write_temp("obj", data, size);
    autorig::Mesh ours, theirs;
    std::string ours_error, theirs_error;
    const bool a = load(path, false, &ours, &ours_error);
    const bool b = load(path, true, &theirs, &theirs_error);
    std::remove(path.c_str());
    if (a != b || ours_error != theirs_error) std::abort();
    if (a && !(same(ours.V, theirs.V) && same(ours.F, theirs.F) && same(ours.N, theirs.N) && same(ours.UV, theirs.UV)))
        std::abort();
    return 0;
}
