#pragma once
// Template proportions from the shape: the levels where a biped's legs join (the
// crotch) and where its neck is narrowest, read off horizontal slices of the inside
// of the mesh, and the template's joint heights remapped piecewise-linearly so that
// its hips and head sit at those levels. Big-headed, short-bodied figures otherwise
// squeeze the whole human template, whose heights are an adult's.
#include "autorig/core/types.h"
#include "autorig/field/distance_field.h"

#include <string>

namespace autorig {

struct ShapeProportionsOptions {
    int levels = 120; ///< horizontal slices over the height
    int grid = 100;   ///< slice cells across the height (at most 256 across the widest side)
    /// A component of a slice smaller than this share of the largest one at its level is
    /// ignored (buttons, fingers, loose bits of a prop).
    double min_piece = 0.05;
    /// The neck must be at most this share of the smaller of the widest slices above it
    /// (the head) and below it (the torso); a shallower narrowing is no neck.
    double max_neck_ratio = 0.75;
    /// Four-legged templates are spaced along z to the measured spacing of their legs, by a
    /// factor within these bounds (a factor beyond them is more likely a misread gap).
    double min_stretch = 0.5, max_stretch = 3.0;
    /// A spacing up to this factor over the template's is read as the template's own: the
    /// legs' centres are measured low down, where a stride (legs swung 20° at their roots)
    /// moves them apart by about as much.
    double min_lengthening = 1.25;
    /// As EmbeddingOptions::template_scale: the share of the character's height the template
    /// is drawn at, which relates template lengths to the mesh's.
    double template_scale = 0.75;
};

/// What was measured, as fractions of the height from the lowest point (0) to the top (1).
struct ShapeProportions {
    bool crotch_found = false;
    double crotch = 0.0; ///< lowest level where the two legs' slices have merged
    bool neck_found = false;
    double neck = 0.0; ///< narrowest slice of the body between the torso and the head
    /// Four-legged templates: the centres along z (unit box) of the front and the hind
    /// legs, over the levels of their knees and hocks.
    bool legs_found = false;
    double hind_z = 0.0, front_z = 0.0;
    double stretch = 1.0; ///< the factor the four-legged template was spaced by along z
    bool applied = false; ///< the template was changed
    std::string note;     ///< why a level was not used, for the log
};

/// One line for the log: the levels measured and what was done with them, or why nothing
/// was (ShapeProportions::note).
std::string describe(const ShapeProportions& measured);

/// The template with its joint heights remapped to the measured levels, or unchanged
/// when the template is not a biped with hips, upper legs and a head (by the human
/// template's joint names), or when nothing was measured with confidence. Four-legged
/// templates (hips, chest, Front/Hind legs) are spaced along z about their hind legs so
/// that their legs stand as far apart as the measured ones (embed_and_refine then puts the
/// hips over the hind legs), or returned unchanged when no legs stand apart.
/// field: the mesh's distance field (unit box); bounds: the mesh's box in the unit box.
Skeleton fit_template_to_shape(const Skeleton& templ, const DistanceField& field, const Eigen::AlignedBox3d& bounds,
                               const ShapeProportionsOptions& options = {}, ShapeProportions* measured = nullptr);

} // namespace autorig
