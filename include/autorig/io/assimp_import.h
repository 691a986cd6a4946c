#pragma once
// Reading the formats Assimp reads better than we would: FBX (binary and ASCII), COLLADA
// (.dae, .zae), DirectX .x, Blitz3D .b3d, IQM, MD5 (.md5mesh), Quake/Half-Life MDL and 3DS.
// load_mesh (mesh_io.h) calls it for those extensions; it is public for the tests.
#include "autorig/core/types.h"
#include "autorig/io/mesh_io.h"

#include <string>
#include <vector>

namespace autorig {

/// Lower-case extensions read through Assimp, without the dot.
const std::vector<std::string>& assimp_extensions();

/// Reads a scene file through Assimp as one triangle mesh, as the file means it:
/// - every triangle mesh of the node tree, placed by its node's world transform (a skinned
///   mesh at its bind pose; where every bone agrees on one matrix, as COLLADA's bind-shape
///   matrix does, that one), triangulated, winding kept under mirroring transforms;
/// - in metres where the file states its unit (FBX UnitScaleFactor, COLLADA <unit>), and
///   turned so that the file's stated up axis (FBX UpAxis, COLLADA <up_axis>) is +Y;
///   formats without units are left in their own (Mesh::info says which);
/// - UVs of the first channel (flipped to glTF's top-left origin), normals, one material per
///   mesh (base colour, opacity, two-sidedness, base-colour texture: embedded, or a file found
///   inside the input's folder, or anywhere with options.allow_external_uris; images other
///   than PNG/JPEG are re-encoded as PNG).
/// Mesh::info.notes lists what was converted or left out (the file's own skeleton, weights and
/// animations, which autorig's rig replaces; lines and points; cameras and lights; textures
/// not found). With options.isolate_importer (the default, POSIX only) the importer runs in a
/// child process, so that a crash or a hang in it (options.import_timeout seconds) becomes an
/// InputError for this file. Throws InputError naming the file and the reason.
Mesh load_with_assimp(const std::string& path, const LoadOptions& options = {});

} // namespace autorig
