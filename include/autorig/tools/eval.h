#pragma once
// Evaluation against an artist's rig (library side of `autorig eval`).
//
// Reference characters (DIR/NAME.*): NAME.obj (bind-pose mesh), NAME.joints.json
// (artist joints), NAME.weights.json (artist skin weights in OBJ vertex order) and
// NAME.map.json (for each joint of an autorig template, the artist joint that plays that
// role, or null).
//
// Body-part agreement metric (part_metrics):
//  - Parts are the template joints that the map assigns to an artist joint.
//  - Each artist joint belongs to the part of the nearest joint on its path to the root
//    (itself included) that the map names; artist joints above every mapped joint (e.g. a
//    root on the ground below the hips) belong to the part of the shallowest mapped joint.
//  - Each rig joint belongs, by name, to its template joint's part when that joint is
//    mapped; otherwise (a template joint mapped to null, such as a chest the artist did
//    not have, or a name outside the template) to the part of its nearest rig ancestor
//    that is. Tip joints belong to their parent's part.
//  - Per vertex, each rig's weights are summed per part; the dominant part is the argmax
//    (ties: lower part index). A vertex agrees when both dominant parts are the same; a
//    vertex the rig gives no weight never agrees.
//  - agreement = sum of the areas of agreeing vertices / sum of all vertex areas, where a
//    vertex's area is one third of the areas of the triangles around it (NAME.obj's own
//    triangles); vertices without artist weights or without area do not count.
//  - l1 = area-weighted mean over vertices of sum_p |rig_p - artist_p| of the per-part
//    weight distributions (each summing to 1; a rig row without weight counts as all
//    zero), in [0, 2]: 0 when the parts' weights match exactly.
#include "autorig/core/types.h"
#include <string>
#include <utility>
#include <vector>

namespace autorig {

/// An artist-rigged character read from its reference files.
struct Reference {
    std::string name;          ///< NAME
    std::string template_name; ///< "human", "quadruped", ... (map.json "template")
    Mesh mesh;                 ///< NAME.obj: the bind-pose mesh, the artist's vertex order
    Skeleton skeleton;         ///< artist joints, SkeletonSpace::Mesh, parents first (file order)
    Axis up = Axis::PosY;      ///< the mesh's up axis: the folder's manifest.json "items"/NAME/"up", else +Y
    std::vector<Eigen::Matrix4d> bind_matrices; ///< #joints bind-pose world matrices
    Weights weights;                            ///< W  #mesh.V by #skeleton.joints, rows sum to 1
    /// map.json "joints" in file order: template joint name -> artist joint name ("" for null).
    std::vector<std::pair<std::string, std::string>> joint_map;

    /// Artist joint index playing the template joint's role, or -1 (null or absent).
    int artist_joint(const std::string& template_joint) const;
};

/// Reads dir_and_name + ".obj", ".joints.json", ".weights.json", ".map.json", and the up
/// axis from the folder's manifest.json when it has an entry for NAME
/// (a path without the extension, e.g. "DIR/NAME"). Throws InputError naming the file for a missing
/// or malformed file, unknown joint names, or weights whose row count differs from the
/// OBJ's vertex count.
Reference load_reference(const std::string& dir_and_name);

struct PartMetrics {
    double agreement = 0.0; ///< area-weighted fraction of vertices with the same dominant part, [0,1]
    double l1 = 0.0;        ///< area-weighted mean L1 distance of part distributions, [0,2]
    int parts = 0;          ///< number of parts compared
    /// Per part (reference_parts order): the area whose artist-dominant part it is, and
    /// the share of that area where the rig's dominant part is the same.
    std::vector<double> part_area, part_agreement;
};

/// Names of the parts (mapped template joints, map order).
std::vector<std::string> reference_parts(const Reference& reference);

/// Part index (into reference_parts) of each artist joint.
std::vector<int> artist_joint_parts(const Reference& reference);

/// Part index of each joint of a rig skeleton whose joints carry template names.
std::vector<int> rig_joint_parts(const Skeleton& rig, const Reference& reference);

/// The metric documented at the top of this file.
/// rig_weights  #reference.mesh.V by #rig.joints, in the reference OBJ's vertex order.
/// Throws InputError when the row count differs from the reference mesh's vertex count
/// or the column count from the rig's joint count.
PartMetrics part_metrics(const Skeleton& rig, const Weights& rig_weights, const Reference& reference);

/// A template skeleton placed on the reference's artist joints, in mesh space, for
/// evaluating weights on known joints (weights-only mode). Mapped template joints take
/// their artist joint's position. An unmapped one takes the midpoint between its parent
/// and its first mapped child (a chest between spine and head), or, without a mapped
/// child, continues its parent bone by the same length (a hand at the lower arm's end).
/// A tip continues its parent's artist chain (through unmapped artist joints such as tail
/// segments or toes, towards the mean of several children such as finger roots), or the
/// parent bone's direction, up to 95% of the way to the mesh surface.
/// tmpl  a template skeleton (e.g. template_skeleton(reference.template_name)).
Skeleton template_on_reference(const Reference& reference, const Skeleton& tmpl);

/// part_metrics(...).agreement.
double part_agreement(const Skeleton& rig, const Weights& rig_weights, const Reference& reference);

// ---------------------------------------------------------------------------------
// Whole-rig evaluation (autorig eval, docs/eval.md). Distances are divided by the
// reference's height: the extent of NAME.obj along its up axis (Reference::up).

/// Extent of the reference mesh along Reference::up.
double reference_height(const Reference& reference);

/// RigNet's CD-J2J: the mean over the joints of A of the distance to the nearest joint
/// of B, and the same from B to A, averaged. A, B  #A by 3, #B by 3 (both non-empty).
double chamfer_joint_to_joint(const Points& A, const Points& B);

/// Bones of a skeleton for the chamfer metrics: one segment per (parent, child) pair;
/// a skeleton of one joint gives one point segment.
std::vector<std::pair<Vec3, Vec3>> skeleton_segments(const Skeleton& skeleton);

/// RigNet's CD-J2B: the mean over the joints of a of the distance to the nearest bone
/// segment of b, and the same from b to a, averaged (exact point-segment distances;
/// RigNet samples bones every 0.005 units, which differs by at most half a step).
double chamfer_joint_to_bone(const Skeleton& a, const Skeleton& b);

/// RigNet's CD-B2B: the symmetric chamfer distance (as CD-J2J) between points sampled
/// along the bones of a and of b every `step` (both bone ends included).
double chamfer_bone_to_bone(const Skeleton& a, const Skeleton& b, double step);

struct EvalOptions {
    /// "embedded ok" when every mapped joint is within this fraction of the height.
    double embedded_tolerance = 0.10;
};

/// One mapped template joint: the rig joint of that name against its artist joint.
struct JointError {
    std::string joint;        ///< template joint name
    std::string artist_joint; ///< the artist joint map.json assigns to it
    double error = 0.0;       ///< distance / height
};

struct EvalReport {
    std::string reference;                                        ///< NAME
    double height = 0.0;                                          ///< reference height (input units)
    std::vector<JointError> joints;                               ///< mapped joints the rig has, map order
    std::vector<std::string> missing;                             ///< mapped template joints the rig lacks
    double mean_error = 0.0, median_error = 0.0, max_error = 0.0; ///< over `joints` (0 if none)
    std::string max_joint;                                        ///< joint with the largest error
    bool embedded_ok = false;                                     ///< no joint missing and every error <= tolerance
    PartMetrics parts;
    double cd_j2j = 0.0, cd_j2b = 0.0, cd_b2b = 0.0; ///< RigNet metrics / height, all joints of both skeletons
    long long zero_weight_vertices = 0;              ///< rig vertices whose weights sum to 0
    int max_influences = 0;                          ///< most non-zero weights on one vertex
    int rig_joints = 0, artist_joints = 0;
    long long vertices = 0; ///< reference vertices compared
};

/// Evaluates a rig against the reference.
/// rig  skeleton in the reference mesh's space (SkeletonSpace::Mesh), joints named after
///      the template; rig_weights  #reference.mesh.V by #rig.joints (OBJ vertex order).
/// Throws InputError when the weights' shape does not fit (see part_metrics).
EvalReport evaluate_rig(const Skeleton& rig, const Weights& rig_weights, const Reference& reference,
                        const EvalOptions& options = {});

/// For each reference vertex, the index of the rig mesh vertex at the same position:
/// the identity when both meshes have the same positions in the same order (a rig of
/// NAME.obj keeps its vertex order), otherwise a match by position within 1e-5 of the
/// height (a rig of NAME.orig.glb whose primitives come in another order). Positions
/// compare in the rig file's input frame (load_rigged_gltf). Throws InputError naming
/// `rig_path` when some reference vertex has no rig vertex there: not the same mesh.
std::vector<int> match_rig_vertices(const Points& rig_V, const Reference& reference, const std::string& rig_path);

/// A similarity x -> scale * rotation * x + translation taking a rig's input frame to its
/// reference's (an FBX read in metres and +Y up against its OBJ kept in the file's centimetres).
struct ReferenceAlignment {
    double scale = 1.0;
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity(); ///< one of the 24 axis-aligned rotations
    Vec3 translation = Vec3::Zero();
    bool identity = true; ///< the rig is already in the reference's frame
    Vec3 apply(const Vec3& p) const { return scale * (rotation * p) + translation; }
};

/// The alignment under which the most reference vertices (of 256 spread over the mesh) have a
/// rig vertex within 1e-5 of the height: the identity when that already holds for all of
/// them, else the axis rotation and the scale that map the rig mesh's bounding box onto the
/// reference's. rig_V  #rig vertices by 3 in the rig file's input frame.
ReferenceAlignment align_to_reference(const Points& rig_V, const Reference& reference);

/// Moves V (#V by 3) and the skeleton's joints by the alignment.
void apply_alignment(const ReferenceAlignment& a, Points& V, Skeleton& skeleton);

/// The rows of W (#rig vertices by #joints) for the reference vertices, in their order.
Weights weights_for_reference(const Weights& W, const std::vector<int>& rig_vertex_of);

} // namespace autorig
