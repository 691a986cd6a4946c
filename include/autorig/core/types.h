#pragma once
// Core data types shared by every stage. Matrix shapes are written as in libigl:
// `V  #V by 3` means one row per vertex.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SparseCore>
#include <string>
#include <vector>

namespace autorig {

using Vec3 = Eigen::Vector3d;
/// Row-major so that one row (one point) is contiguous, as in files and glTF buffers.
using Points = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using Triangles = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;
using TexCoords = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;

/// A material as read from glTF/OBJ, enough to write it back (PBR metallic-roughness).
struct Material {
    std::string name;
    Eigen::Vector4d base_color{1.0, 1.0, 1.0, 1.0}; // linear RGBA factor
    double metallic = 0.0;
    double roughness = 1.0;
    bool double_sided = false;
    std::vector<unsigned char> base_color_image; // encoded image bytes (PNG/JPEG), empty if none
    std::string base_color_mime;                 // "image/png" or "image/jpeg"
};

/// One joint of a skeleton. Joints are stored parents first: parent < own index,
/// the root at index 0 with parent -1.
struct Joint {
    std::string name;
    int parent = -1; ///< index of the parent joint, -1 for the root
    Vec3 position{0, 0, 0};
    int symmetric = -1; ///< index of the mirror-image joint (left/right), -1 if none
    bool foot = false;  ///< should touch the ground (lowest part of the character)
    bool fat = false;   ///< sits in a thick part of the body (large medial sphere)
    bool tip = false;   ///< end of a chain: owns no skin weights
};

enum class SkeletonSpace {
    Template, ///< only directions and proportions matter; +Y up, facing +Z, character's left at +X
    Mesh      ///< positions in the mesh's own units and frame
};

struct Skeleton {
    std::string name;
    std::vector<Joint> joints;
    SkeletonSpace space = SkeletonSpace::Template;

    /// Index of the joint with that name, or -1.
    int find(const std::string& joint_name) const;
    /// Indices of the children of joint j, in increasing order.
    std::vector<int> children(int j) const;
};

/// What a reader learnt about the file beyond its triangles, for `autorig info` and notes.
struct SourceInfo {
    std::string format;             ///< "FBX", "COLLADA", "glTF", "OBJ", ...; empty if not set
    double to_metres = 0.0;         ///< metres per file unit, applied to V; 0 when the file states no unit
    std::string up;                 ///< the up axis the file states ("+Y", "+Z"), turned to +Y; empty if none
    std::vector<std::string> notes; ///< what was converted or left out, one sentence each
    /// The file's own skeleton where it has one (FBX, COLLADA, X, MD5, ... and glTF skins):
    /// joints where they sit with the mesh as read, in V's units and frame (SkeletonSpace::Mesh),
    /// parents first; joints that carry no skin weight are tips. Empty otherwise. `--joints input`.
    Skeleton skeleton;
};

/// A triangle mesh in the user's units, frame and vertex order.
struct Mesh {
    Points V;                      ///< V  #V by 3 vertex positions
    Triangles F;                   ///< F  #F by 3 vertex indices, counter-clockwise seen from outside
    Points N;                      ///< N  #V by 3 vertex normals, or 0 rows when the file had none
    TexCoords UV;                  ///< UV #V by 2 texture coordinates, or 0 rows
    Eigen::VectorXi face_material; ///< #F material index per face into `materials`, or size 0
    std::vector<Material> materials;
    std::string source; ///< path the mesh was read from, for messages
    SourceInfo info;    ///< what the reader learnt about the file
};

/// Signed coordinate axes, for `--up` and `--forward`.
enum class Axis { PosX, NegX, PosY, NegY, PosZ, NegZ };

/// Unit vector of an axis.
Vec3 axis_vector(Axis a);
/// Parses "x", "+x", "-x", "y", ... (case-insensitive); throws InputError otherwise.
Axis parse_axis(const std::string& s);
/// "+x", "-y", ...
std::string to_string(Axis a);

/// Skin weights: W  #V by #joints, rows sum to 1, at most K non-zeros per row.
/// Columns follow Skeleton::joints; tip joints have empty columns.
using Weights = Eigen::SparseMatrix<double, Eigen::RowMajor>;

/// One animation clip: the local transform of every joint node per frame, in the
/// output space (input units, +Y up, +Z forward), relative to the parent joint.
struct AnimationClip {
    std::string name;
    std::vector<double> times;                              ///< #frames seconds, strictly increasing
    std::vector<std::vector<Eigen::Quaterniond>> rotations; ///< [frame][joint] local rotation
    std::vector<std::vector<Vec3>> translations;            ///< [frame][joint] local translation
};

} // namespace autorig
