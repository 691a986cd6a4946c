#pragma once
// Shared by the fuzz targets: the parsers under test read paths, so each input is
// written to a per-process file (in /dev/shm when it exists, to spare the disk).
#include <cstdint>
#include <cstdio>
#include <string>
#include <unistd.h>

namespace autorig::fuzz {

inline std::string temp_path(const std::string& extension) {
    static const std::string dir = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
    return dir + "/autorig-fuzz-" + std::to_string(::getpid()) + "." + extension;
}

inline std::string write_temp(const std::string& extension, const uint8_t* data, size_t size) {
    const std::string path = temp_path(extension);
    FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) std::abort();
    if (size) std::fwrite(data, 1, size, f);
    std::fclose(f);
    return path;
}

} // namespace autorig::fuzz
