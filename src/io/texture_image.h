#pragma once
// Base-colour textures named by model files (FBX, COLLADA, OBJ's MTL), read into a Material
// as glTF takes them. Private to src/io: assimp_import.cpp and mesh_io.cpp share it.
#include "autorig/core/types.h"

#include <cstddef>
#include <filesystem>
#include <string>

namespace autorig::io_detail {

/// Encoded image bytes as mat's base-colour texture: PNG and JPEG as they are, TGA, BMP, PSD
/// and GIF decoded and re-encoded as PNG. Returns an empty string when taken, else why not.
std::string take_image(const unsigned char* data, std::size_t size, Material* mat);

/// RGBA8 pixels (w by h, rows top first) as mat's base-colour PNG; false when encoding fails.
bool take_rgba(const unsigned char* rgba, int w, int h, Material* mat);

/// The texture file a model file names, as mat's base colour: the path as written relative to
/// `base` (the input's folder), then each shorter tail of it there (authoring tools write
/// absolute paths from the artist's machine, often with backslashes: C:\art\tex\a.png is found
/// as tex/a.png or a.png); an absolute path as it is, and any file outside `base`, only when
/// `anywhere`. Returns an empty string when taken, else why not.
std::string take_image_file(const std::string& name, const std::filesystem::path& base, bool anywhere, Material* mat);

/// True when `file` lies inside the folder `base` once both are normalized (symbolic links
/// followed where they exist).
bool inside_folder(const std::filesystem::path& base, const std::filesystem::path& file);

} // namespace autorig::io_detail
