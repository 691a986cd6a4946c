#pragma once
// Mesh input: one function for every supported format.
#include "autorig/core/types.h"
#include <string>

namespace autorig {

struct LoadOptions {
    /// glTF buffers and images may reference files; by default only files in the
    /// input's own folder (or below it) are read. See docs/security.md.
    bool allow_external_uris = false;
    /// Refuse inputs larger than this many triangles (0 = no limit); guards memory
    /// against lying headers.
    std::size_t max_triangles = 50'000'000;
    /// OBJ through OpenMesh's reader even where autorig's own reads it (the same mesh,
    /// much slower; for comparison). autorig's reader makes the calls OpenMesh's
    /// would and hands anything unusual to OpenMesh anyway.
    bool openmesh_obj = false;
    /// Run Assimp's importers (FBX, COLLADA, ...) in a child process, so that a crash in one
    /// fails that file only (POSIX; elsewhere they run in-process).
    bool isolate_importer = true;
    /// Seconds an isolated importer may take before the file is given up as hanging.
    double import_timeout = 300.0;
};

/// Reads FBX, COLLADA, X, B3D, IQM, MD5, MDL and 3DS through Assimp (assimp_import.h), OBJ (autorig's reader,
/// OpenMesh's for what it does not handle), OFF, PLY, STL (OpenMesh IO) or glTF/GLB (tinygltf: every triangle primitive
/// of the default scene, node transforms applied, UVs/normals/materials kept; primitives that read the same
/// POSITION/NORMAL/TEXCOORD_0 accessors and land in the same place share those vertices, so a file's vertex buffer
/// comes back once, in order). Polygons are fan-triangulated. Texture coordinates follow glTF (origin top-left):
/// OBJ/PLY/OFF coordinates are flipped vertically on reading.
/// Throws InputError naming the file and the reason for an unknown extension,
/// unreadable content, zero faces, out-of-range indices or non-finite coordinates.
Mesh load_mesh(const std::string& path, const LoadOptions& options = {});

/// Lower-case extensions load_mesh accepts, without the dot ("obj", "glb", ...).
const std::vector<std::string>& mesh_extensions();

} // namespace autorig
