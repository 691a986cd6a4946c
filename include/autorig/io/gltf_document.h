#pragma once
// glTF/GLB input shared by load_mesh, load_rigged_gltf and load_animated_gltf: one loader
// for untrusted files (docs/security.md) and one reader of accessors, node transforms and
// materials, so that every reader refuses the same bad data with the same message.
#include "autorig/core/types.h"

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace tinygltf {
class Model;
struct Primitive;
} // namespace tinygltf

namespace autorig {

/// Which files besides the input its buffer and image URIs may name.
enum class GltfFileAccess {
    None,        ///< none: the file must be self-contained (GLB or data: URIs)
    InputFolder, ///< files in the input's folder or below it
    Anywhere,    ///< any file (--allow-external-uris)
};

/// Nodes reached from some roots, parents before children.
struct GltfNodes {
    std::vector<int> order;             ///< reached nodes, depth first in the file's child order
    std::vector<Eigen::Matrix4d> world; ///< #nodes world matrices (identity for nodes not reached)
    std::vector<char> reached;          ///< #nodes 1 where reached
};

/// A loaded glTF/GLB. Every read checks indices, types and byte ranges first and throws
/// InputError "PATH: reason" for what it cannot read.
class GltfDocument {
public:
    /// Loads `path`: GLB when it starts with the GLB magic, and a .glb must; JSON otherwise.
    /// Bounded in size and JSON nesting, GLB chunk layout checked, images kept encoded.
    GltfDocument(const std::string& path, GltfFileAccess files);
    ~GltfDocument();
    GltfDocument(const GltfDocument&) = delete;
    GltfDocument& operator=(const GltfDocument&) = delete;

    const tinygltf::Model& model() const { return *model_; }
    const std::string& path() const { return path_; }
    [[noreturn]] void fail(const std::string& why) const;

    /// Element count of accessor `index`.
    std::size_t count(int accessor) const;
    /// The accessor's values, #count by `components` row by row: any glTF component
    /// type, normalized integers mapped to [0, 1] or [-1, 1]; no bufferView means zeros.
    /// Sparse accessors are refused.
    std::vector<double> read(int accessor, int components) const;
    /// MAT4 accessor as #count matrices (glTF stores them column-major).
    std::vector<Eigen::Matrix4d> read_matrices(int accessor) const;
    /// The primitive's vertex indices (unsigned integers, each below `vertices`), or
    /// 0 .. vertices - 1 when it has none.
    std::vector<std::size_t> corners(const tinygltf::Primitive& prim, std::size_t vertices) const;

    /// Node's local matrix: its matrix, else translation * rotation * scale.
    Eigen::Matrix4d local_matrix(int node) const;
    /// The default scene's root nodes (the first scene's without a default); without
    /// scenes, every node that is no node's child.
    std::vector<int> scene_roots() const;
    /// Walks the nodes below `roots` without recursion; a node reached twice (a cycle or
    /// a node shared by two parents) or a missing node is refused.
    GltfNodes walk(const std::vector<int>& roots) const;
    /// #nodes parent of every node (-1 for roots); refuses a child index out of range
    /// and a node listed as a child twice.
    std::vector<int> node_parents() const;

    /// Material `index` with its base colour texture's encoded image. The image is left
    /// out when its type is neither declared nor recognizably PNG or JPEG.
    Material material(int index) const;

private:
    std::string path_;
    std::unique_ptr<tinygltf::Model> model_;
};

} // namespace autorig
