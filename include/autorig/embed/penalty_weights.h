#pragma once
// The weights of the embedding's nine penalty terms and of refinement, as `autorig learn`
// writes them and `--penalty-weights FILE` reads them (format in docs/learning.md).
#include "autorig/embed/embedding.h"
#include "autorig/embed/refinement.h"

#include <string>

namespace autorig {

/// Weights read from a penalty-weights file (`--penalty-weights FILE`).
struct PenaltyWeights {
    PenaltyVector penalty = EmbeddingOptions{}.weights; ///< the nine discrete-penalty weights
    bool has_refinement = false;                        ///< the file also sets the four refinement weights
    double surface = RefinementOptions{}.surface_weight;
    double length = RefinementOptions{}.length_weight;
    double angle = RefinementOptions{}.angle_weight;
    double symmetry = RefinementOptions{}.symmetry_weight;

    void apply(EmbeddingOptions& options) const { options.weights = penalty; }
    void apply(RefinementOptions& options) const;
};

/// Reads a penalty-weights file (format in docs/learning.md): "weights" is an object with
/// exactly the nine term names (penalty_term_names) or an array of nine numbers; each
/// finite and >= 0, not all zero. An optional "refinement" object sets surface, length,
/// angle and symmetry (finite, >= 0). Other top-level keys (margin, diagnostics) are
/// ignored. Throws InputError naming the file otherwise.
PenaltyWeights load_penalty_weights(const std::string& path);
/// The same from text; `source` names it in messages.
PenaltyWeights parse_penalty_weights(const std::string& json, const std::string& source);

} // namespace autorig
