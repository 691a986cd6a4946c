// Motion files through load_bvh and load_pinocchio_motion (first byte picks). Only
// InputError may come out.
#include "fuzz_util.h"

#include "autorig/core/errors.h"
#include "autorig/io/motion.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 1) return 0;
    const bool bvh = data[0] & 1;
    const std::string path = autorig::fuzz::write_temp(bvh ? "bvh" : "txt", data + 1, size - 1);
    try {
        if (bvh)
            autorig::load_bvh(path);
        else
            autorig::load_pinocchio_motion(path);
    } catch (const autorig::InputError&) {}
    std::remove(path.c_str());
    return 0;
}
