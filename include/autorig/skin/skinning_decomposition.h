#pragma once
// Skinning decomposition: from an animated mesh (same connectivity in every frame)
// recover rigid bones, sparse skin weights and per-frame bone motion, so that
//   v_i(t) ~= sum_b w_ib (R_b(t) p_i + T_b(t))
// (linear blend skinning with rigid bones; Le & Deng 2012 "Smooth Skinning
// Decomposition with Rigid Bones", initialized by rigid-motion clustering).
#include "autorig/core/progress.h"
#include "autorig/core/rig.h"
#include "autorig/core/types.h"
#include <vector>

namespace autorig {

struct SkinningDecompositionOptions {
    /// Number of bones; 0 = choose automatically: bones are added one at a time
    /// (seeded where the error is largest) until E_RMS <= target_erms or max_bones.
    int bones = 0;
    int max_bones = 64;           ///< upper limit for bones == 0
    double target_erms = 0.5;     ///< E_RMS (see SkinningMetrics) that ends bones == 0
    int max_influences = 4;       ///< K: at most K non-zero weights per vertex, >= 1
    int iterations = 30;          ///< alternations of weight and transform solves
    int transform_passes = 2;     ///< bone transform sweeps per alternation
    double converged_erms = 0.01; ///< stop once E_RMS is below this (indistinguishable from exact)
    double tolerance = 1e-3;      ///< stop when an alternation improves the squared error by less than this fraction
    bool weld = true;             ///< merge rest-coincident vertices that move together (UV seams)
    bool hierarchy = true;        ///< give bones a parent tree (maximum spanning tree of weight overlap)
    int threads = 0;              ///< 0 = all cores; results do not depend on it
    unsigned seed = 1;            ///< reserved for randomized choices (none are random today)
};

/// Error and size measures of a decomposition, over all input vertices and frames.
struct SkinningMetrics {
    double rmse = 0;  ///< sqrt(sum_t,i |v - v'|^2 / (#V #F)), input units
    double e_rms = 0; ///< Kavan et al. 2010: 1000 |A - A'|_F / sqrt(3 #V #F), rest scaled to unit bbox diagonal
    double distortion_percent = 0; ///< 100 |A - A'|_F / |A - Abar|_F, Abar = per-frame centroid
    double compression_ratio = 0;  ///< 3 #V #F / (3 #V + 2 nnz(W) + 7 #B #F) stored numbers
    int bones = 0;
    int max_influences = 0; ///< largest number of non-zero weights of any vertex
    double mean_influences = 0;
    int iterations = 0;
    int welded_vertices = 0; ///< input vertices merged into another before solving
    double init_seconds = 0; ///< welding and clustering
    double seconds = 0;      ///< total
};

struct SkinningDecomposition {
    Points rest;              ///< rest  #V by 3 rest positions (input order)
    Points bone_positions;    ///< #B by 3 joint position of each bone: its weighted rest centroid
    std::vector<int> parents; ///< #B parent bone, -1 for roots; parents come first (or all -1)
    /// [frame][bone] world rigid motion: v = sum_b w_b (rotations * p + translations).
    std::vector<std::vector<Eigen::Matrix3d>> rotations;
    std::vector<std::vector<Vec3>> translations;
    Weights weights; ///< W  #V by #B, rows sum to 1, <= K non-zeros, non-negative
    SkinningMetrics metrics;
};

/// Decomposes an animation.
///  rest    #V by 3 rest pose (e.g. the first frame)
///  F       #F by 3 triangles (used for neighbourhoods and welding; may be empty)
///  frames  #frames poses, each #V by 3, same vertex order as rest
/// Throws InputError when there are no frames, a frame has a different vertex count,
/// or any coordinate is not finite; InputError when options are out of range.
SkinningDecomposition decompose_animation(const Points& rest, const Triangles& F, const std::vector<Points>& frames,
                                          const SkinningDecompositionOptions& options = {},
                                          const Progress* progress = nullptr);

/// Linear blend skinning of rest by per-frame bone motions (as in SkinningDecomposition).
std::vector<Points> skin_frames(const Points& rest, const Weights& W,
                                const std::vector<std::vector<Eigen::Matrix3d>>& rotations,
                                const std::vector<std::vector<Vec3>>& translations, int threads = 0);

/// The metrics of SkinningMetrics (error part) for a reconstruction of frames.
/// rest gives the E_RMS normalization (its bounding-box diagonal).
SkinningMetrics animation_error(const Points& rest, const std::vector<Points>& frames,
                                const std::vector<Points>& reconstruction);

/// A Rig for gltf_export: joints "bone0".. at the bone positions (bind rotations identity),
/// the decomposition's weights, and one clip "animation" with a key per frame at t = k / fps.
/// mesh: the rest mesh (its V replaced by d.rest). Frame is identity (data is taken as given).
Rig decomposition_to_rig(const SkinningDecomposition& d, const Mesh& mesh, double fps = 30.0);

} // namespace autorig
