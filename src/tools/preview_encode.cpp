// The preview's image encoders (tools/preview.h), apart from the rendering: stb_image_write's
// JPEG encoder shifts negative values left, which C++17 leaves undefined and every compiler
// does arithmetically; sanitizer builds leave that check out for this file alone
// (CMakeLists.txt), not for the rest of the preview.
#include "autorig/tools/preview.h"

#include "autorig/core/errors.h"

#include <algorithm>
#include <string>

// stb_image_write, kept static so it cannot clash with a copy inside tinygltf.
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wpedantic"
#endif
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STBI_WRITE_NO_STDIO
#include <stb/stb_image_write.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

namespace autorig {

std::string encode_png(const Image& image) {
    if (image.width <= 0 || image.height <= 0 ||
        image.rgba.size() != std::size_t(image.width) * std::size_t(image.height) * 4)
        throw OutputError("encode_png: image size does not match its pixels");
    std::string bytes;
    auto append = [](void* ctx, void* data, int size) {
        static_cast<std::string*>(ctx)->append(static_cast<const char*>(data), std::size_t(size));
    };
    // Level 6: most of the size of level 8 at a fraction of the time for previews.
    static const bool level_set = (stbi_write_png_compression_level = 6, true); // once, thread-safe
    (void)level_set;
    if (!stbi_write_png_to_func(append, &bytes, image.width, image.height, 4, image.rgba.data(), image.width * 4))
        throw OutputError("encode_png: PNG encoding failed");
    return bytes;
}

std::string encode_jpeg(const Image& image, int quality) {
    if (image.width <= 0 || image.height <= 0 ||
        image.rgba.size() != std::size_t(image.width) * std::size_t(image.height) * 4)
        throw OutputError("encode_jpeg: image size does not match its pixels");
    std::string bytes;
    auto append = [](void* ctx, void* data, int size) {
        static_cast<std::string*>(ctx)->append(static_cast<const char*>(data), std::size_t(size));
    };
    if (!stbi_write_jpg_to_func(append, &bytes, image.width, image.height, 4, image.rgba.data(),
                                std::min(100, std::max(1, quality))))
        throw OutputError("encode_jpeg: JPEG encoding failed");
    return bytes;
}

} // namespace autorig
