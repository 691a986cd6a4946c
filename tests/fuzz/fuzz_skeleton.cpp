// Skeleton text through parse_skeleton_json and parse_pinocchio_skeleton (first byte
// picks). Only InputError may come out.
#include "autorig/core/errors.h"
#include "autorig/io/skeleton_io.h"

#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 1) return 0;
    const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
    try {
        if (data[0] & 1)
            autorig::parse_skeleton_json(text, "fuzz.json");
        else
            autorig::parse_pinocchio_skeleton(text, "fuzz.txt");
    } catch (const autorig::InputError&) {}
    return 0;
}
