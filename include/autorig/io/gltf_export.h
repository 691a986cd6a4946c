#pragma once
// Rigged glTF 2.0 output (and reading such files back), following docs/gltf.md.
#include "autorig/core/rig.h"
#include <string>

namespace autorig {

struct GltfExportOptions {
    /// Influences kept per vertex (largest weights, renormalized). 1..8; above 4 the
    /// extra ones go to JOINTS_1/WEIGHTS_1.
    int max_influences = 4;
    /// Written to asset.generator.
    std::string generator = "autorig";
    /// Compute and write NORMAL when the mesh has none (area-weighted vertex normals).
    bool write_normals = true;
};

/// Writes `rig` as binary glTF (path ending in .glb) or as JSON glTF with the buffer
/// embedded as a data: URI (.gltf); the extension is compared case-insensitively.
/// Everything is rotated by rig.frame.rotation into glTF's +Y up (mesh data and joints);
/// the skinned mesh node sits at the scene root without a transform; one primitive per
/// material, all sharing one vertex buffer in the mesh's vertex order.
/// Preconditions: rig.weights is #V by #joints; rig.skeleton joints are parents first;
/// clips (if any) have one entry per joint per frame.
/// The file appears whole or not at all (write_atomically); the same rig gives the
/// same bytes. Throws OutputError for another extension or a write failure, RigError
/// when the rig breaks the preconditions.
void save_gltf(const std::string& path, const Rig& rig, const GltfExportOptions& options = {});

/// Reads a skinned glTF/GLB (as written by save_gltf, or any file with one skinned
/// mesh): mesh (positions, normals, UVs, materials), skeleton (skin joints, names,
/// parents, bind positions), weights. When the file carries autorig's frame
/// (asset.extras.autorig) the mesh and joints are returned in the original input
/// frame with that Frame; otherwise in the file's frame with an identity rotation.
/// Animation clips of the skin's joints are read into rig.clips (canonical space).
/// Throws InputError naming the file for unreadable files, no skinned mesh, or
/// inconsistent accessors.
Rig load_rigged_gltf(const std::string& path);

} // namespace autorig
