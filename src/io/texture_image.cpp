#include "texture_image.h"

#include "autorig/core/file_util.h"

#include <algorithm>
#include <cstring>
#include <limits>
#include <vector>

// stb_image (decoding TGA/BMP/PSD/GIF textures) and stb_image_write (re-encoding them as PNG),
// kept static so that they cannot clash with the copies inside tinygltf.
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wpedantic"
#pragma GCC diagnostic ignored "-Wunused-but-set-variable"
#pragma GCC diagnostic ignored "-Wimplicit-fallthrough"
#endif
#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#define STBI_NO_STDIO
#define STBI_FAILURE_USERMSG
#include <stb/stb_image.h>
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STBI_WRITE_NO_STDIO
#include <stb/stb_image_write.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

namespace fs = std::filesystem;

namespace autorig::io_detail {

namespace {

// A texture larger than this is left out rather than decoded (memory).
constexpr long long kMaxTexels = 8192LL * 8192LL;
constexpr std::uintmax_t kMaxTextureBytes = 256u << 20;

bool is_png(const unsigned char* d, std::size_t n) { return n >= 8 && std::memcmp(d, "\x89PNG\r\n\x1a\n", 8) == 0; }
bool is_jpeg(const unsigned char* d, std::size_t n) { return n >= 3 && d[0] == 0xFF && d[1] == 0xD8 && d[2] == 0xFF; }

void append_bytes(void* ctx, void* data, int size) {
    auto* out = static_cast<std::vector<unsigned char>*>(ctx);
    const auto* p = static_cast<const unsigned char*>(data);
    out->insert(out->end(), p, p + size);
}

} // namespace

bool inside_folder(const fs::path& base, const fs::path& file) {
    std::error_code ec;
    const fs::path b = fs::weakly_canonical(base, ec);
    const fs::path f = fs::weakly_canonical(file, ec);
    auto bi = b.begin(), fi = f.begin();
    for (; bi != b.end(); ++bi, ++fi)
        if (fi == f.end() || *bi != *fi) return false;
    return true;
}

bool take_rgba(const unsigned char* rgba, int w, int h, Material* mat) {
    if (w <= 0 || h <= 0 || static_cast<long long>(w) * h > kMaxTexels) return false;
    mat->base_color_image.clear();
    if (!stbi_write_png_to_func(append_bytes, &mat->base_color_image, w, h, 4, rgba, w * 4) ||
        mat->base_color_image.empty()) {
        mat->base_color_image.clear();
        return false;
    }
    mat->base_color_mime = "image/png";
    return true;
}

std::string take_image(const unsigned char* data, std::size_t size, Material* mat) {
    if (is_png(data, size) || is_jpeg(data, size)) {
        mat->base_color_image.assign(data, data + size);
        mat->base_color_mime = is_png(data, size) ? "image/png" : "image/jpeg";
        return {};
    }
    if (size > static_cast<std::size_t>(std::numeric_limits<int>::max())) return "too large";
    int w = 0, h = 0, c = 0;
    if (!stbi_info_from_memory(data, static_cast<int>(size), &w, &h, &c)) return "an image format not read (DDS?)";
    if (w <= 0 || h <= 0 || static_cast<long long>(w) * h > kMaxTexels) return "too large";
    unsigned char* px = stbi_load_from_memory(data, static_cast<int>(size), &w, &h, &c, 4);
    if (!px) return "an unreadable image";
    const bool ok = take_rgba(px, w, h, mat);
    stbi_image_free(px);
    return ok ? std::string() : std::string("an image that could not be re-encoded");
}

std::string take_image_file(const std::string& name, const fs::path& base, bool anywhere, Material* mat) {
    std::string p = name;
    std::replace(p.begin(), p.end(), '\\', '/');
    std::vector<fs::path> tries;
    const fs::path given(p);
    if (given.is_absolute() && anywhere) tries.push_back(given);
    // Every tail of the path inside the input's folder, longest first: "C:/art/tex/a.png" is
    // looked for as art/tex/a.png, tex/a.png and a.png there.
    std::vector<fs::path> parts;
    for (const fs::path& c : given.relative_path()) parts.push_back(c);
    for (std::size_t i = 0; i < parts.size(); ++i) {
        fs::path tail;
        for (std::size_t k = i; k < parts.size(); ++k) tail /= parts[k];
        tries.push_back(base / tail);
    }
    bool refused = false;
    for (const fs::path& f : tries) {
        std::error_code ec;
        if (!fs::is_regular_file(f, ec)) continue;
        if (!anywhere && !inside_folder(base, f)) {
            refused = true;
            continue;
        }
        const auto size = fs::file_size(f, ec);
        if (ec || size > kMaxTextureBytes) return "too large";
        const std::string bytes = read_file(f.string());
        return take_image(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size(), mat);
    }
    return refused ? "outside the input's folder (use --allow-external-uris)" : "not found beside the input";
}

} // namespace autorig::io_detail
