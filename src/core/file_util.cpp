#include "autorig/core/file_util.h"

#include "autorig/core/errors.h"

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

namespace fs = std::filesystem;

namespace autorig {

namespace {

std::string temp_name_for(const std::string& path) {
    // Same folder so that rename() is atomic; pid + counter keep parallel writers apart.
    static std::atomic<unsigned> counter{0};
    const fs::path p(path);
    std::ostringstream name;
    // A long file name keeps only its start: the temporary adds about 20 characters, and a
    // name of up to 255 bytes (NAME_MAX) must still be writable.
    std::string base = p.filename().string();
    if (base.size() > 200) base.resize(200);
    name << "." << base << ".tmp-" << ::getpid() << "-" << counter.fetch_add(1);
    return (p.parent_path() / name.str()).string();
}

// The destination's folder must exist and the path must not be a folder, nor any other
// node than a regular file (renaming over /dev/null would replace the device).
void check_destination(const std::string& path) {
    const fs::path p(path);
    const fs::path dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
    std::error_code ec;
    if (!fs::is_directory(dir, ec))
        throw OutputError(path + ": cannot write: folder '" + dir.string() + "' does not exist");
    if (fs::is_directory(p, ec)) throw OutputError(path + ": cannot write: it is a folder");
    if (fs::exists(fs::symlink_status(p, ec)) && !fs::is_regular_file(fs::status(p, ec)))
        throw OutputError(path + ": cannot write: not a regular file (a device, a FIFO or a link to one)");
}

// Where the bytes go: a symbolic link is written through to the file it names (so the link
// keeps working, and a link to a device or a pipe is refused), anything else as it is.
std::string destination(const std::string& path) {
    std::error_code ec;
    if (!fs::is_symlink(fs::symlink_status(path, ec))) return path;
    const fs::path target = fs::canonical(path, ec);
    if (ec) throw OutputError(path + ": cannot write: a link to nothing that can be written");
    if (!fs::is_regular_file(fs::status(target, ec)))
        throw OutputError(path + ": cannot write: not a regular file (a device, a FIFO or a link to one)");
    return target.string();
}

} // namespace

void write_atomically(const std::string& given, const std::function<void(const std::string&)>& writer) {
    check_destination(given);
    const std::string path = destination(given);
    std::error_code ec;
    const std::string tmp = temp_name_for(path);
    try {
        writer(tmp);
    } catch (...) {
        std::remove(tmp.c_str());
        throw;
    }
    if (!fs::exists(tmp, ec)) throw OutputError(path + ": cannot write: nothing was written");
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        const int err = errno;
        std::remove(tmp.c_str());
        throw OutputError(path + ": cannot write: " + std::strerror(err));
    }
}

void check_output_writable(const std::string& given) {
    check_destination(given);
    const std::string path = destination(given);
    const std::string tmp = temp_name_for(path);
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) throw OutputError(path + ": cannot write: " + std::strerror(errno));
    std::fclose(f);
    std::remove(tmp.c_str());
}

void write_file_atomically(const std::string& path, const std::string& bytes) {
    write_atomically(path, [&](const std::string& tmp) {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        if (!out) throw OutputError(path + ": cannot write: " + std::strerror(errno));
        out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
        out.flush();
        if (!out) throw OutputError(path + ": cannot write: write failed (disk full?)");
    });
}

void check_output_not_input(const std::string& input, const std::string& output) {
    std::error_code ec;
    const bool same = fs::exists(output, ec) ? fs::equivalent(input, output, ec)
                                             : fs::weakly_canonical(input, ec) == fs::weakly_canonical(output, ec);
    if (same) throw OutputError(output + ": refusing to overwrite the input file");
}

void check_regular_file(const std::string& path) {
    std::error_code ec;
    const fs::file_status st = fs::status(path, ec);
    if (!fs::exists(st)) throw InputError(path + ": no such file");
    if (fs::is_directory(st)) throw InputError(path + ": is a folder, not a file");
    if (!fs::is_regular_file(st))
        throw InputError(path + ": not a regular file (a device, a FIFO or a socket); give a file");
}

std::string read_file(const std::string& path, std::size_t max_bytes) {
    check_regular_file(path);
    std::error_code ec;
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(path + ": cannot open: " + std::strerror(errno));
    const auto size = fs::file_size(path, ec);
    const auto too_large = [&](std::uintmax_t n) {
        return InputError(path + ": file too large (" + std::to_string(n) + " bytes or more, limit " +
                          std::to_string(max_bytes) + ")");
    };
    if (!ec && max_bytes && size > max_bytes) throw too_large(size);
    std::string data;
    if (!ec) {
        // One read of the known size (assigning from stream iterators builds the string by
        // doubling and copies it again: a third of an OBJ's load time).
        data.resize(static_cast<std::size_t>(size));
        in.read(data.data(), static_cast<std::streamsize>(size));
        data.resize(static_cast<std::size_t>(in.gcount()));
        if (!in) return data; // shorter than its size said (truncated while reading): what there was
    }
    // The rest (a file that grew while being read): in bounded chunks, so the limit counts
    // the bytes read rather than the size reported.
    char buf[1 << 16];
    while (in.read(buf, sizeof buf) || in.gcount() > 0) {
        data.append(buf, static_cast<std::size_t>(in.gcount()));
        if (max_bytes && data.size() > max_bytes) throw too_large(data.size());
    }
    return data;
}

void check_json_nesting(const std::string& source, const char* text, std::size_t size, int max_depth) {
    int depth = 0;
    bool in_string = false;
    for (std::size_t i = 0; i < size; ++i) {
        const char c = text[i];
        if (in_string) {
            if (c == '\\')
                ++i; // skip the escaped character
            else if (c == '"')
                in_string = false;
        } else if (c == '"') {
            in_string = true;
        } else if (c == '[' || c == '{') {
            if (++depth > max_depth)
                throw InputError(source + ": JSON nested more than " + std::to_string(max_depth) +
                                 " levels deep (refused)");
        } else if (c == ']' || c == '}') {
            --depth;
        }
    }
}

std::string json_error_message(const std::string& source, const std::string& parser_message) {
    const std::string where = source.empty() ? "" : source + ": ";
    std::string m = parser_message;
    // nlohmann's form: "[json.exception.parse_error.101] parse error at line 2, column 5: syntax error ..."
    if (!m.empty() && m[0] == '[') {
        const std::size_t close = m.find("] ");
        if (close != std::string::npos) m.erase(0, close + 2);
    }
    const std::size_t at = m.find("at line ");
    if (at != std::string::npos) return where + "not valid JSON " + m.substr(at);
    if (m.rfind("parse error: ", 0) == 0) m.erase(0, 13);
    return where + "not valid JSON: " + m;
}

std::uint64_t fnv1a64(const std::string& bytes) {
    std::uint64_t h = 1469598103934665603ULL;
    for (unsigned char c : bytes) h = (h ^ c) * 1099511628211ULL;
    return h;
}

} // namespace autorig
